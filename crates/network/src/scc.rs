//! Strongly connected components (iterative Tarjan, no recursion) over a CSR graph.

/// Labels every node with its component (`0..count`) and returns `(labels, count)`.
pub fn tarjan(first_out: &[u32], head: &[u32]) -> (Vec<u32>, u32) {
    let n = first_out.len() - 1;
    const UNSEEN: u32 = u32::MAX;
    let mut index = vec![UNSEEN; n];
    let mut low = vec![0u32; n];
    let mut on_stack = vec![false; n];
    let mut comp = vec![UNSEEN; n];
    let mut stack: Vec<u32> = Vec::new();
    // Call stack of (node, next edge position).
    let mut calls: Vec<(u32, u32)> = Vec::new();
    let mut next_index = 0u32;
    let mut count = 0u32;
    for root in 0..n as u32 {
        if index[root as usize] != UNSEEN {
            continue;
        }
        calls.push((root, first_out[root as usize]));
        index[root as usize] = next_index;
        low[root as usize] = next_index;
        next_index += 1;
        stack.push(root);
        on_stack[root as usize] = true;
        while let Some(&mut (v, ref mut pos)) = calls.last_mut() {
            let end = first_out[v as usize + 1];
            if *pos < end {
                let w = head[*pos as usize];
                *pos += 1;
                if index[w as usize] == UNSEEN {
                    index[w as usize] = next_index;
                    low[w as usize] = next_index;
                    next_index += 1;
                    stack.push(w);
                    on_stack[w as usize] = true;
                    calls.push((w, first_out[w as usize]));
                } else if on_stack[w as usize] {
                    low[v as usize] = low[v as usize].min(index[w as usize]);
                }
            } else {
                calls.pop();
                if let Some(&(parent, _)) = calls.last() {
                    low[parent as usize] = low[parent as usize].min(low[v as usize]);
                }
                if low[v as usize] == index[v as usize] {
                    while let Some(w) = stack.pop() {
                        on_stack[w as usize] = false;
                        comp[w as usize] = count;
                        if w == v {
                            break;
                        }
                    }
                    count += 1;
                }
            }
        }
    }
    (comp, count)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn csr(n: usize, edges: &[(u32, u32)]) -> (Vec<u32>, Vec<u32>) {
        let mut fo = vec![0u32; n + 1];
        for &(a, _) in edges {
            fo[a as usize + 1] += 1;
        }
        for i in 0..n {
            fo[i + 1] += fo[i];
        }
        let mut pos = fo.clone();
        let mut head = vec![0; edges.len()];
        for &(a, b) in edges {
            head[pos[a as usize] as usize] = b;
            pos[a as usize] += 1;
        }
        (fo, head)
    }

    #[test]
    fn two_cycles_and_a_bridge() {
        // 0<->1, 2->3->4->2, 1->2 (one-way bridge), 5 isolated
        let (fo, h) = csr(6, &[(0, 1), (1, 0), (2, 3), (3, 4), (4, 2), (1, 2)]);
        let (c, k) = tarjan(&fo, &h);
        assert_eq!(k, 3);
        assert_eq!(c[0], c[1]);
        assert_eq!(c[2], c[3]);
        assert_eq!(c[3], c[4]);
        assert_ne!(c[0], c[2]);
        assert_ne!(c[5], c[0]);
        assert_ne!(c[5], c[2]);
    }

    #[test]
    fn long_path_no_stack_overflow() {
        let n = 200_000u32;
        let edges: Vec<_> = (0..n - 1).map(|i| (i, i + 1)).chain([(n - 1, 0)]).collect();
        let (fo, h) = csr(n as usize, &edges);
        let (_, k) = tarjan(&fo, &h);
        assert_eq!(k, 1);
    }
}
