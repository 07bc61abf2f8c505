//! Line charts (plotters): each figure is a grid of panels, written as SVG and PNG.
//!
//! Text needs a font: DejaVu Sans is looked up in the usual Debian places (package
//! `fonts-dejavu-core`, installed by `scripts/install-deps.sh`) or at `$RIDEPOOL_FONT`. Without
//! one no figure is drawn and the caller is told so.

use crate::error::ReportError;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

const FONT_PATHS: [&str; 3] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
];

/// Registers a sans-serif font once; `false` if none was found.
pub fn fonts_ready() -> bool {
    static READY: OnceLock<bool> = OnceLock::new();
    *READY.get_or_init(|| {
        let env = std::env::var("RIDEPOOL_FONT").ok();
        let paths = env.iter().map(String::as_str).chain(FONT_PATHS);
        for p in paths {
            if let Ok(bytes) = std::fs::read(p) {
                let leaked: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                if register_font("sans-serif", FontStyle::Normal, leaked).is_ok() {
                    return true;
                }
            }
        }
        false
    })
}

/// One named series of points.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Points, in x order.
    pub points: Vec<(f64, f64)>,
}

/// One panel of a figure.
#[derive(Clone, Debug)]
pub struct Panel {
    /// Panel title.
    pub title: String,
    /// X axis label.
    pub x_label: String,
    /// Y axis label.
    pub y_label: String,
    /// X values are hours of the day, labelled as clock times (`07:30`).
    pub clock: bool,
    /// Series.
    pub series: Vec<Series>,
}

fn colour(i: usize) -> RGBColor {
    const C: [RGBColor; 6] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
    ];
    C[i % C.len()]
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    panels: &[Panel],
    cols: usize,
    key: Option<&[String]>,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: &dyn std::fmt::Display| x.to_string();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let root = root.titled(title, ("sans-serif", 22)).map_err(|x| e(&x))?;
    // A shared key: one line of coloured samples under the title instead of a legend in
    // every panel (which would cover the data).
    let root = match key {
        Some(labels) => {
            let (band, rest) = root.split_vertically(28);
            let mut x = 12i32;
            for (i, label) in labels.iter().enumerate() {
                let c = colour(i);
                band.draw(&PathElement::new(
                    vec![(x, 14), (x + 22, 14)],
                    c.stroke_width(3),
                ))
                .map_err(|x| e(&x))?;
                band.draw(&Text::new(label.clone(), (x + 28, 7), ("sans-serif", 14)))
                    .map_err(|x| e(&x))?;
                x += 40 + 8 * label.chars().count() as i32;
            }
            rest
        }
        None => root,
    };
    let rows = panels.len().div_ceil(cols.max(1));
    let areas = root.split_evenly((rows.max(1), cols.max(1)));
    for (panel, area) in panels.iter().zip(areas) {
        let pts = panel
            .series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|p| p.0.is_finite() && p.1.is_finite());
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for &(x, y) in pts {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
        if !x0.is_finite() {
            continue;
        }
        if x1 <= x0 {
            x1 = x0 + 1.0;
        }
        let pad = ((y1 - y0).abs() * 0.08).max(1e-9);
        let (y0, y1) = (
            if y0 >= 0.0 {
                (y0 - pad).max(0.0)
            } else {
                y0 - pad
            },
            y1 + pad,
        );
        let mut chart = ChartBuilder::on(&area)
            .caption(&panel.title, ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(36)
            .y_label_area_size(56)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|x| e(&x))?;
        chart
            .configure_mesh()
            .x_desc(panel.x_label.as_str())
            .y_desc(panel.y_label.as_str())
            .label_style(("sans-serif", 12))
            .x_label_formatter(&|x| {
                if panel.clock {
                    let m = (x * 60.0).round() as i64;
                    format!("{:02}:{:02}", m.div_euclid(60), m.rem_euclid(60))
                } else if x.abs() >= 100.0 {
                    format!("{x:.0}")
                } else {
                    format!("{x:.2}")
                }
            })
            .draw()
            .map_err(|x| e(&x))?;
        for (i, s) in panel.series.iter().enumerate() {
            let c = colour(i);
            let pts: Vec<(f64, f64)> = s
                .points
                .iter()
                .copied()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .collect();
            // Dense series (per-epoch) in thin lines: thick joins of near-vertical segments
            // overshoot the plot area.
            let width = if pts.len() > 200 { 1 } else { 2 };
            chart
                .draw_series(LineSeries::new(pts.clone(), c.stroke_width(width)))
                .map_err(|x| e(&x))?
                .label(s.label.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(2))
                });
            if pts.len() <= 40 {
                chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 3, c.filled())))
                    .map_err(|x| e(&x))?;
            }
        }
        if panel.series.len() > 1 && key.is_none() {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 12))
                .draw()
                .map_err(|x| e(&x))?;
        }
    }
    root.present().map_err(|x| e(&x))
}

/// Writes `stem.svg` and `stem.png`; returns the files written.
pub fn figure(
    stem: &Path,
    title: &str,
    panels: &[Panel],
    cols: usize,
) -> Result<Vec<PathBuf>, ReportError> {
    figure_keyed(stem, title, panels, cols, None)
}

/// [`figure`] with one key for all panels under the title (series `i` of every panel is
/// `key[i]`) instead of a legend per panel.
pub fn figure_keyed(
    stem: &Path,
    title: &str,
    panels: &[Panel],
    cols: usize,
    key: Option<&[String]>,
) -> Result<Vec<PathBuf>, ReportError> {
    let fail = |problem: String| ReportError::Figure {
        path: stem.into(),
        problem,
    };
    if !fonts_ready() {
        return Err(fail(
            "no font found (install fonts-dejavu-core or set RIDEPOOL_FONT): figures skipped"
                .into(),
        ));
    }
    let rows = panels.len().div_ceil(cols.max(1)).max(1) as u32;
    let size = (
        480 * cols.max(1) as u32,
        360 * rows + 40 + if key.is_some() { 28 } else { 0 },
    );
    let svg = stem.with_extension("svg");
    let png = stem.with_extension("png");
    draw(
        SVGBackend::new(&svg, size).into_drawing_area(),
        title,
        panels,
        cols,
        key,
    )
    .map_err(fail)?;
    draw(
        BitMapBackend::new(&png, size).into_drawing_area(),
        title,
        panels,
        cols,
        key,
    )
    .map_err(fail)?;
    Ok(vec![svg, png])
}
