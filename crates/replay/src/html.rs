//! The HTML page: `viewer/replay.html` with the style, the script, the run's metadata (JSON)
//! and its data ([`crate::blob`], gzip, base64) inlined, so the one file is the whole replay.

use crate::blob;
use crate::read::Run;
use base64::Engine as _;
use ridepool_network::Seconds;
use serde_json::json;

const TEMPLATE: &str = include_str!("../viewer/replay.html");
const STYLE: &str = include_str!("../viewer/replay.css");
const SCRIPT: &str = include_str!("../viewer/replay.js");

/// What the page was made of, for the command's report.
#[derive(Clone, Copy, Debug)]
pub struct PageStats {
    /// Uncompressed data, bytes.
    pub data_bytes: usize,
    /// Compressed data, bytes.
    pub gzip_bytes: usize,
    /// The whole page, bytes.
    pub page_bytes: usize,
    /// Legs included.
    pub legs: usize,
}

/// JSON safe inside `<script>`: no `<` (so no `</script>`), no U+2028/9.
fn script_safe(v: &serde_json::Value) -> String {
    v.to_string()
        .replace('<', "\\u003c")
        .replace('\u{2028}', "\\u2028")
        .replace('\u{2029}', "\\u2029")
}

/// The page for `run`, legs restricted to `[from, to]`.
pub fn page(run: &Run, from: Seconds, to: Seconds) -> (String, PageStats) {
    let b = blob::encode(run, from, to);
    let gz = b.gzip();
    let data = base64::engine::general_purpose::STANDARD.encode(&gz);
    let s = &run.summary;
    let window = run.scenario.window.clone();
    let title = format!(
        "ridepool replay: {} vehicles × {} seats, {}, {} ({})",
        s.vehicles,
        s.capacity,
        s.method,
        window,
        run.dir
            .file_name()
            .map(|n| n.to_string_lossy().to_string())
            .unwrap_or_default()
    );
    let legs = b
        .arrays
        .iter()
        .find(|a| a.name == "legMeta")
        .map_or(0, |a| a.len);
    let meta = json!({
        "title": title,
        "network": run.scenario.network,
        "nodes": run.net.num_nodes(),
        "vehicles": s.vehicles,
        "capacity": s.capacity,
        "method": s.method,
        "maxWaitMs": (s.max_wait_s * 1000.0).round() as i64,
        "maxDelayMs": (s.max_delay_s * 1000.0).round() as i64,
        "fromMs": from.millis(),
        "toMs": to.millis(),
        "requests": s.n_requests,
        "serviceRate": s.service_rate,
        "meanWaitS": s.mean_wait_s,
        "arrays": b.arrays,
    });
    let html = TEMPLATE
        .replace("{{TITLE}}", &title.replace('<', "&lt;"))
        .replace("{{STYLE}}", STYLE)
        .replace("{{META}}", &script_safe(&meta))
        .replace("{{SCRIPT}}", SCRIPT)
        .replace("{{DATA}}", &data);
    let stats = PageStats {
        data_bytes: b.bytes.len(),
        gzip_bytes: gz.len(),
        page_bytes: html.len(),
        legs,
    };
    (html, stats)
}
