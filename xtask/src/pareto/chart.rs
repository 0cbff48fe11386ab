//! Charts of `cargo xtask pareto`: one speed–accuracy chart per (family, error) with the
//! front marked on both cost axes, and the steric stability map. PNG and SVG; text in
//! DejaVu Sans, the font file the lbm crate ships (`crates/lbm/assets`, Bitstream Vera
//! licence), embedded so the charts render the same everywhere.

use std::path::{Path, PathBuf};

use anyhow::{Result, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;

use super::{ParetoPoint, StericRow};

const FONT: &[u8] = include_bytes!("../../../crates/lbm/assets/DejaVuSans.ttf");
const FAMILY: &str = "sans-serif";

fn register() -> Result<()> {
    static ONCE: std::sync::OnceLock<std::result::Result<(), String>> = std::sync::OnceLock::new();
    ONCE.get_or_init(|| {
        plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).map_err(|_| "invalid embedded font".to_string())
    })
    .clone()
    .map_err(|e| anyhow!(e))
}

/// Log-axis range covering `values` (finite, > 0) with some margin.
fn log_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        return (0.1, 10.0);
    }
    let (lo, hi) = if hi / lo < 10.0 { (lo / 2.0, hi * 2.0) } else { (lo / 1.5, hi * 1.5) };
    (lo, hi)
}

/// A log-axis tick label: two significant digits, plain between 0.01 and 1000 (so ticks
/// inside one decade stay distinct and short), scientific outside.
fn tick(v: f64) -> String {
    let a = v.abs();
    if (1e-2..1e3).contains(&a) {
        let digits = (1 - a.log10().floor() as i32).max(0) as usize;
        format!("{v:.digits$}")
    } else {
        format!("{v:.1e}")
    }
}

fn draw_pareto<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, pts: &[ParetoPoint], title: &str) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let root = root.titled(title, (FAMILY, 18)).map_err(e)?;
    let panels = root.split_evenly((1, 2));
    let ok: Vec<&ParetoPoint> = pts.iter().filter(|p| p.error.is_finite() && p.error > 0.0).collect();
    // The error axis spans whole decades, so it always carries labelled decade ticks (a
    // log axis inside one decade gets none from plotters).
    let (ylo, yhi) = log_range(ok.iter().map(|p| p.error));
    let (ylo, yhi) = (10f64.powf(ylo.log10().floor()), 10f64.powf(yhi.log10().ceil()));
    let ops_name = pts.first().map_or("operations", |p| p.cost_ops_name.as_str());
    let error_name = pts.first().map_or("error", |p| p.error_name.as_str());
    for (k, panel) in panels.iter().enumerate() {
        let cost = |p: &ParetoPoint| if k == 0 { p.cost_seconds } else { p.cost_ops };
        let on_front = |p: &ParetoPoint| if k == 0 { p.front_seconds } else { p.front_ops };
        let (xlo, xhi) = log_range(ok.iter().map(|p| cost(p)));
        let mut chart = ChartBuilder::on(panel)
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d((xlo..xhi).log_scale(), (ylo..yhi).log_scale())
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc(if k == 0 { "wall time on this machine (s)" } else { ops_name })
            .y_desc(error_name)
            .x_labels(6)
            .y_labels(8)
            .x_label_formatter(&|v| tick(*v))
            .y_label_formatter(&|v| tick(*v))
            .label_style((FAMILY, 12))
            .draw()
            .map_err(e)?;
        let mut front: Vec<(f64, f64)> = ok.iter().filter(|p| on_front(p)).map(|p| (cost(p), p.error)).collect();
        front.sort_by(|a, b| a.0.total_cmp(&b.0));
        chart.draw_series(LineSeries::new(front, RED.stroke_width(2))).map_err(e)?;
        chart
            .draw_series(ok.iter().map(|p| {
                let style = if on_front(p) { RED.filled() } else { BLUE.mix(0.7).filled() };
                Circle::new((cost(p), p.error), 5, style)
            }))
            .map_err(e)?;
        chart
            .draw_series(
                ok.iter().map(|p| Text::new(format!(" {}", p.value), (cost(p), p.error), (FAMILY, 11).into_font())),
            )
            .map_err(e)?;
    }
    root.present().map_err(e)?;
    Ok(())
}

fn draw_steric<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, rows: &[StericRow]) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let root = root
        .titled(
            "Particle time step vs steric diameter: green survived, orange run-time guard, red refused up front",
            (FAMILY, 16),
        )
        .map_err(e)?;
    let (xlo, xhi) = log_range(rows.iter().map(|r| r.dt).chain(rows.iter().map(|r| r.suggested_dt)));
    let (alo, ahi) = rows.iter().map(|r| r.diameter).fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
    let pad = 0.1 * (ahi - alo).max(0.1);
    let mut chart = ChartBuilder::on(&root)
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d((xlo..xhi).log_scale(), (alo - pad)..(ahi + pad))
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("time step dt")
        .y_desc("steric diameter a")
        .x_labels(6)
        .x_label_formatter(&|v| tick(*v))
        .label_style((FAMILY, 12))
        .draw()
        .map_err(e)?;
    let mut by_a: Vec<(f64, f64, f64)> = Vec::new();
    for r in rows {
        if !by_a.iter().any(|x| x.0 == r.diameter) {
            by_a.push((r.diameter, r.stable_dt, r.suggested_dt));
        }
    }
    by_a.sort_by(|a, b| a.0.total_cmp(&b.0));
    chart
        .draw_series(LineSeries::new(by_a.iter().map(|x| (x.1, x.0)), BLACK.stroke_width(2)))
        .map_err(e)?
        .label("Euler bound 2 gamma/k*")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    chart
        .draw_series(LineSeries::new(by_a.iter().map(|x| (x.2, x.0)), BLACK.mix(0.5).stroke_width(1)))
        .map_err(e)?
        .label("suggested gamma/(2k*)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.5)));
    let orange = RGBColor(240, 150, 0);
    chart
        .draw_series(rows.iter().map(|r| {
            let c = match r.outcome.as_str() {
                "survived" => GREEN.mix(0.8).filled(),
                "guard" => orange.filled(),
                _ => RED.mix(0.8).filled(),
            };
            Circle::new((r.dt, r.diameter), 6, c)
        }))
        .map_err(e)?;
    chart
        .configure_series_labels()
        .label_font((FAMILY, 12))
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}

/// Draws `draw` into `<dir>/<name>.svg` and `.png` via temporary files, each synced and
/// renamed at the end.
fn both(
    dir: &Path,
    name: &str,
    size: (u32, u32),
    svg: impl FnOnce(DrawingArea<SVGBackend, Shift>) -> Result<(), String>,
    png: impl FnOnce(DrawingArea<BitMapBackend, Shift>) -> Result<(), String>,
) -> Result<Vec<PathBuf>> {
    register()?;
    let (svg_path, png_path) = (dir.join(format!("{name}.svg")), dir.join(format!("{name}.png")));
    let (svg_tmp, png_tmp) = (dir.join(format!(".{name}.tmp.svg")), dir.join(format!(".{name}.tmp.png")));
    svg(SVGBackend::new(&svg_tmp, size).into_drawing_area()).map_err(|m| anyhow!("{}: {m}", svg_path.display()))?;
    png(BitMapBackend::new(&png_tmp, size).into_drawing_area()).map_err(|m| anyhow!("{}: {m}", png_path.display()))?;
    for (tmp, dest) in [(&svg_tmp, &svg_path), (&png_tmp, &png_path)] {
        std::fs::File::open(tmp).and_then(|f| f.sync_all()).map_err(|e| anyhow!("{}: {e}", tmp.display()))?;
        std::fs::rename(tmp, dest).map_err(|e| anyhow!("{}: {e}", dest.display()))?;
    }
    Ok(vec![svg_path, png_path])
}

/// The chart of one (family, error) group: `<name>.png` and `<name>.svg` in `dir`.
pub fn pareto_chart(pts: &[ParetoPoint], family: &str, error: &str, dir: &Path, name: &str) -> Result<Vec<PathBuf>> {
    let title = format!("{family}: {error} (red: Pareto front)");
    both(dir, name, (1400, 600), |a| draw_pareto(a, pts, &title), |a| draw_pareto(a, pts, &title))
}

/// The steric map: `steric_map.png` and `steric_map.svg` in `dir`.
pub fn steric_chart(rows: &[StericRow], dir: &Path) -> Result<Vec<PathBuf>> {
    both(dir, "steric_map", (1000, 700), |a| draw_steric(a, rows), |a| draw_steric(a, rows))
}
