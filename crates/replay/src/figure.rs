//! A PNG of one instant (plotters): the network, every vehicle where it is, coloured as on the
//! page, the waiting requests, and a header with the clock and the side panel's counts.

use crate::blob::{project, roads};
use crate::read::Run;
use crate::state::{counts, Index, VehicleAt};
use crate::ReplayError;
use plotters::prelude::*;
use ridepool_network::Seconds;
use std::path::Path;

/// The page's colours (`replay.js` uses the same).
pub mod palette {
    /// Background.
    pub const BACKGROUND: (u8, u8, u8) = (250, 250, 247);
    /// Roads.
    pub const ROAD: (u8, u8, u8) = (203, 205, 210);
    /// Idle vehicles.
    pub const IDLE: (u8, u8, u8) = (160, 166, 176);
    /// Moving, nobody on board (to a pickup).
    pub const EMPTY: (u8, u8, u8) = (52, 120, 198);
    /// Rebalancing.
    pub const REBALANCING: (u8, u8, u8) = (142, 68, 173);
    /// Occupancy 1 .. capacity, from light to full.
    pub const LOAD: [(u8, u8, u8); 4] =
        [(255, 196, 0), (245, 130, 32), (222, 60, 40), (150, 20, 45)];
    /// Waiting requests: just arrived … about to be rejected.
    pub const WAIT: [(u8, u8, u8); 3] = [(40, 170, 90), (240, 170, 20), (215, 40, 40)];
}

/// The colour of a vehicle with `load` of `capacity` seats.
pub fn vehicle_colour(v: &VehicleAt, capacity: u8) -> RGBColor {
    let c = if v.rebalancing {
        palette::REBALANCING
    } else if v.load == 0 && !v.moving {
        palette::IDLE
    } else if v.load == 0 {
        palette::EMPTY
    } else {
        let n = palette::LOAD.len();
        let i = ((v.load as usize * n).div_ceil(capacity.max(1) as usize)).clamp(1, n) - 1;
        palette::LOAD[i]
    };
    RGBColor(c.0, c.1, c.2)
}

fn mix(a: (u8, u8, u8), b: (u8, u8, u8), f: f64) -> RGBColor {
    let m = |x: u8, y: u8| (x as f64 + (y as f64 - x as f64) * f).round() as u8;
    RGBColor(m(a.0, b.0), m(a.1, b.1), m(a.2, b.2))
}

/// The colour of a request that has waited `frac` of Ω.
pub fn wait_colour(frac: f64) -> RGBColor {
    let f = frac.clamp(0.0, 1.0);
    if f < 0.5 {
        mix(palette::WAIT[0], palette::WAIT[1], f * 2.0)
    } else {
        mix(palette::WAIT[1], palette::WAIT[2], (f - 0.5) * 2.0)
    }
}

/// `HH:MM:SS`.
pub fn clock(t: Seconds) -> String {
    let s = t.millis().div_euclid(1000);
    format!("{:02}:{:02}:{:02}", s / 3600, (s % 3600) / 60, s % 60)
}

/// Writes the PNG of `run` at `t`, `width` pixels wide.
pub fn write_png(run: &Run, t: Seconds, width: u32, out: &Path) -> Result<(), ReplayError> {
    let oerr = |e: String| ReplayError::Output {
        path: out.to_path_buf(),
        problem: e,
    };
    if !ridepool_experiment::plot::fonts_ready() {
        return Err(oerr(
            "no font found (install fonts-dejavu-core or set RIDEPOOL_FONT)".into(),
        ));
    }
    let (x, y) = project(run);
    let (x0, x1) = x
        .iter()
        .fold((f32::MAX, f32::MIN), |a, &v| (a.0.min(v), a.1.max(v)));
    let (y0, y1) = y
        .iter()
        .fold((f32::MAX, f32::MIN), |a, &v| (a.0.min(v), a.1.max(v)));
    let index = Index::new(run);
    let fleet = index.fleet_at(run, t);
    let c = counts(run, &fleet, t);
    let cap = run.traj.capacity;
    // Text scales with the width; the legend wraps.
    let k = (width as f64 / 1600.0).clamp(0.75, 1.5);
    let (title_px, text_px) = (26.0 * k, 17.0 * k);
    let lines = header_lines(run, &c, fleet.len(), t);
    let header = (24.0 + title_px + 2.0 * (text_px + 8.0)).ceil() as u32;
    let legend = legend_rows(&legend_items(cap), text_px, width as f64 - 32.0);
    let legend_h = (legend.len() as f64 * (text_px + 10.0) + 10.0).ceil() as u32;
    let margin = 16.0f64;
    let span_x = (x1 - x0).max(1.0) as f64;
    let span_y = (y1 - y0).max(1.0) as f64;
    let scale = (width as f64 - 2.0 * margin) / span_x;
    let height = header + (span_y * scale + 2.0 * margin).ceil() as u32 + legend_h;
    let px = |n: usize| -> (f64, f64) {
        (
            margin + (x[n] - x0) as f64 * scale,
            header as f64 + margin + (y1 - y[n]) as f64 * scale,
        )
    };
    let root = BitMapBackend::new(out, (width, height)).into_drawing_area();
    let bg = palette::BACKGROUND;
    root.fill(&RGBColor(bg.0, bg.1, bg.2))
        .map_err(|e| oerr(e.to_string()))?;
    let road = RGBColor(palette::ROAD.0, palette::ROAD.1, palette::ROAD.2);
    let lw = if scale > 0.1 { 2 } else { 1 };
    for (a, b) in roads(&run.net) {
        let (pa, pb) = (px(a.idx()), px(b.idx()));
        root.draw(&PathElement::new(
            vec![(pa.0 as i32, pa.1 as i32), (pb.0 as i32, pb.1 as i32)],
            road.stroke_width(lw),
        ))
        .map_err(|e| oerr(e.to_string()))?;
    }
    let omega = (run.summary.max_wait_s * 1000.0).max(1.0);
    for r in &run.requests {
        let by = |x: Option<Seconds>| x.is_some_and(|x| x <= t);
        if r.time <= t && !r.declined && !by(r.pickup) && !by(r.rejected) {
            let (qx, qy) = px(r.origin.idx());
            let col = wait_colour((t - r.time).millis() as f64 / omega);
            root.draw(&Rectangle::new(
                [
                    (qx as i32 - 3, qy as i32 - 3),
                    (qx as i32 + 3, qy as i32 + 3),
                ],
                col.filled(),
            ))
            .map_err(|e| oerr(e.to_string()))?;
        }
    }
    // Idle vehicles first, so that busy ones are drawn on top.
    let mut order: Vec<usize> = (0..fleet.len()).collect();
    order.sort_by_key(|&i| !fleet[i].idle());
    for i in order {
        let v = &fleet[i];
        let (ax, ay) = px(v.from.idx());
        let (bx, by) = px(v.to.idx());
        let (vx, vy) = (ax + (bx - ax) * v.frac, ay + (by - ay) * v.frac);
        let col = vehicle_colour(v, cap);
        let r = if v.idle() { 3 } else { 4 };
        root.draw(&Circle::new((vx as i32, vy as i32), r, col.filled()))
            .map_err(|e| oerr(e.to_string()))?;
        if v.rebalancing {
            root.draw(&Circle::new(
                (vx as i32, vy as i32),
                r + 2,
                col.stroke_width(1),
            ))
            .map_err(|e| oerr(e.to_string()))?;
        }
    }
    let font = |s: f64| ("sans-serif", s).into_font().color(&RGBColor(30, 30, 30));
    let mut y = 12.0;
    for (i, line) in lines.into_iter().enumerate() {
        let size = if i == 0 { title_px } else { text_px };
        root.draw(&Text::new(line, (16, y as i32), font(size)))
            .map_err(|e| oerr(e.to_string()))?;
        y += size + if i == 0 { 12.0 } else { 8.0 };
    }
    let mut ly = (height - legend_h) as f64 + 6.0;
    for row in legend {
        for (lx, col, label) in row {
            let r = (text_px * 0.35) as i32;
            let cy = (ly + text_px * 0.55) as i32;
            root.draw(&Circle::new((16 + lx as i32 + r, cy), r, col.filled()))
                .map_err(|e| oerr(e.to_string()))?;
            root.draw(&Text::new(
                label,
                (16 + lx as i32 + 2 * r + 6, ly as i32),
                font(text_px),
            ))
            .map_err(|e| oerr(e.to_string()))?;
        }
        ly += text_px + 10.0;
    }
    root.present().map_err(|e| oerr(e.to_string()))?;
    Ok(())
}

fn idle_like() -> VehicleAt {
    VehicleAt {
        from: ridepool_network::NodeId(0),
        to: ridepool_network::NodeId(0),
        frac: 0.0,
        moving: false,
        rebalancing: false,
        load: 0,
    }
}

/// The clock and setting, then the side panel's counts in two lines.
fn header_lines(run: &Run, c: &crate::state::Counts, fleet: usize, t: Seconds) -> Vec<String> {
    let s = &run.summary;
    let epoch = run.epochs.iter().rev().find(|e| e.time <= t);
    vec![
        format!(
            "{}   {} vehicles × {} seats, {}, Ω/Δ {:.0}/{:.0} s",
            clock(t),
            s.vehicles,
            s.capacity,
            s.method,
            s.max_wait_s,
            s.max_delay_s
        ),
        format!(
            "requests: served {}, waiting {}, rejected {}{}",
            c.served,
            c.waiting,
            c.rejected,
            epoch.map_or(String::new(), |e| format!(
                "   ·   last epoch: pool {}, dispatch {:.3} s",
                e.pool, e.epoch_s
            ))
        ),
        format!(
            "vehicles: in service {}, rebalancing {}, idle {}   ·   on board {} ({:.2} per vehicle)",
            c.in_service,
            c.rebalancing,
            c.idle,
            c.onboard,
            c.onboard as f64 / fleet.max(1) as f64
        ),
    ]
}

/// The legend's entries: vehicle states, each occupancy colour with the loads it stands
/// for (one load each at capacity 4), rebalancing, waiting requests.
fn legend_items(cap: u8) -> Vec<(RGBColor, String)> {
    let rgb = |c: (u8, u8, u8)| RGBColor(c.0, c.1, c.2);
    let mut items: Vec<(RGBColor, String)> = vec![
        (rgb(palette::IDLE), "idle".into()),
        (rgb(palette::EMPTY), "to pickup".into()),
    ];
    for &c in palette::LOAD.iter() {
        let loads: Vec<u32> = (1..=cap as u32)
            .filter(|&k| {
                let probe = VehicleAt {
                    load: k,
                    moving: true,
                    ..idle_like()
                };
                vehicle_colour(&probe, cap) == rgb(c)
            })
            .collect();
        let label = match (loads.first(), loads.last()) {
            (Some(a), Some(b)) if a == b => format!("{a} on board"),
            (Some(a), Some(b)) => format!("{a}-{b} on board"),
            _ => continue,
        };
        items.push((rgb(c), label));
    }
    items.extend([
        (rgb(palette::REBALANCING), "rebalancing".into()),
        (wait_colour(0.0), "waiting (new)".into()),
        (wait_colour(1.0), "waiting (Ω)".into()),
    ]);
    items
}

/// Legend entries placed in rows no wider than `width`: (x offset, colour, label).
fn legend_rows(
    items: &[(RGBColor, String)],
    text_px: f64,
    width: f64,
) -> Vec<Vec<(f64, RGBColor, String)>> {
    let font = ("sans-serif", text_px).into_font();
    let mut rows: Vec<Vec<(f64, RGBColor, String)>> = vec![Vec::new()];
    let mut x = 0.0;
    for (col, label) in items {
        let text_w = font
            .box_size(label)
            .map_or(label.chars().count() as f64 * text_px * 0.6, |b| b.0 as f64);
        let w = text_px * 0.7 + 6.0 + text_w + 18.0;
        if x > 0.0 && x + w > width {
            rows.push(Vec::new());
            x = 0.0;
        }
        if let Some(r) = rows.last_mut() {
            r.push((x, *col, label.clone()));
        }
        x += w;
    }
    rows
}
