//! The stability chart: a 3 × 3 grid (flows × operators) of runs in the plane
//! (log10(τ − ½), lattice Mach), green where the run survived, red where the guard
//! stopped it. Text uses DejaVu Sans (Bitstream Vera licence, `assets/`), embedded
//! so that the chart renders the same on every machine.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::{Error, Result};
use crate::stability::StabilityRow;

const FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
const FAMILY: &str = "sans-serif";

fn register() -> std::result::Result<(), String> {
    static ONCE: std::sync::OnceLock<std::result::Result<(), String>> = std::sync::OnceLock::new();
    ONCE.get_or_init(|| {
        plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).map_err(|_| "invalid embedded font".to_string())
    })
    .clone()
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, rows: &[StabilityRow]) -> std::result::Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let root = root.titled("D2Q9 stability: green survived, red diverged", (FAMILY, 22)).map_err(e)?;
    let mut ops: Vec<&str> = rows.iter().map(|r| r.operator).collect();
    ops.dedup();
    let mut flows: Vec<&str> = rows.iter().map(|r| r.flow).collect();
    flows.sort();
    flows.dedup();
    let xmin = rows.iter().map(|r| (r.tau - 0.5).log10()).fold(0.0, f64::min) - 0.3;
    let ymax = rows.iter().map(|r| r.mach).fold(0.0, f64::max) + 0.05;
    let panels = root.split_evenly((flows.len().max(1), ops.len().max(1)));
    for (fi, flow) in flows.iter().enumerate() {
        for (oi, op) in ops.iter().enumerate() {
            let area = &panels[fi * ops.len() + oi];
            let mut chart = ChartBuilder::on(area)
                .caption(format!("{op}, {flow}"), (FAMILY, 16))
                .margin(6)
                .x_label_area_size(32)
                .y_label_area_size(40)
                .build_cartesian_2d(xmin..0.0, 0.0..ymax)
                .map_err(e)?;
            chart
                .configure_mesh()
                .x_desc("log10(tau - 1/2)")
                .y_desc("Mach")
                .label_style((FAMILY, 12))
                .draw()
                .map_err(e)?;
            let pts = rows.iter().filter(|r| r.operator == *op && r.flow == *flow);
            chart
                .draw_series(pts.map(|r| {
                    let style = if r.stable() { GREEN.mix(0.8).filled() } else { RED.mix(0.8).filled() };
                    Circle::new(((r.tau - 0.5).log10(), r.mach), 4, style)
                }))
                .map_err(e)?;
        }
    }
    root.present().map_err(e)?;
    Ok(())
}

/// Writes `stability.svg` and `stability.png` into `dir`.
pub fn stability_chart(rows: &[StabilityRow], dir: &Path) -> Result<Vec<PathBuf>> {
    let svg = dir.join("stability.svg");
    let png = dir.join("stability.png");
    fn fail(p: &Path) -> impl Fn(String) -> Error + '_ {
        move |m| Error::Output { path: p.to_path_buf(), message: m }
    }
    register().map_err(fail(&svg))?;
    std::fs::create_dir_all(dir).map_err(|e| Error::Output { path: dir.to_path_buf(), message: e.to_string() })?;
    // Draw under temporary names (keeping the extension, which picks the image format),
    // then rename, so an interrupted run never leaves a half-drawn chart.
    let (svg_tmp, png_tmp) = (dir.join(".stability.tmp.svg"), dir.join(".stability.tmp.png"));
    draw(SVGBackend::new(&svg_tmp, (1200, 1000)).into_drawing_area(), rows).map_err(fail(&svg))?;
    draw(BitMapBackend::new(&png_tmp, (1200, 1000)).into_drawing_area(), rows).map_err(fail(&png))?;
    for (tmp, dest) in [(&svg_tmp, &svg), (&png_tmp, &png)] {
        std::fs::rename(tmp, dest).map_err(|e| Error::Output { path: dest.clone(), message: e.to_string() })?;
    }
    Ok(vec![svg, png])
}
