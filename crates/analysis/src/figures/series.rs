//! Figure 1: assortativity, spectral gap and modularity of the force network against
//! step, three stacked panels, one line per run label.

use std::collections::BTreeMap;

use plotters::coord::Shift;
use plotters::prelude::*;
use shared::Table as _;
use shared::tables::DescriptorsTable;

use super::style::{Draw, FAMILY, OrText, Plot, Range, fmt_num};
use super::{FigureSet, RunData};
use crate::error::Result;

/// Line colours for run labels (the first run is blue).
pub(super) const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(230, 115, 0),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(120, 120, 120),
];

/// One run's series: steps and (value, spread) per panel.
struct Series {
    run: String,
    steps: Vec<f64>,
    panels: [Vec<(f64, f64)>; 3],
}

struct Figure1 {
    series: Vec<Series>,
    dt: Option<f64>,
}

/// (axis label, note drawn inside the panel).
const PANELS: [(&str, &str); 3] = [
    ("assortativity r", "degree assortativity (unweighted)"),
    ("spectral gap λ₂", "λ₂ of the normalised Laplacian (unweighted)"),
    ("modularity Q", "Louvain, force-weighted; band: ± sd over seeds"),
];

fn collect(d: &DescriptorsTable) -> Vec<Series> {
    let mut by_run: BTreeMap<&str, Vec<usize>> = BTreeMap::new();
    for (r, run) in d.run.iter().enumerate() {
        by_run.entry(run).or_default().push(r);
    }
    // The ground truth first, then the other runs in name order.
    let mut runs: Vec<(&str, Vec<usize>)> = by_run.into_iter().collect();
    runs.sort_by_key(|(run, _)| (*run != crate::stage::RUN_LABEL, run.to_string()));
    runs.into_iter()
        .map(|(run, mut rows)| {
            rows.sort_by_key(|&r| d.step[r]);
            Series {
                run: run.to_string(),
                steps: rows.iter().map(|&r| d.step[r] as f64).collect(),
                panels: [
                    rows.iter().map(|&r| (d.assortativity[r], 0.0)).collect(),
                    rows.iter().map(|&r| (d.spectral_gap[r], 0.0)).collect(),
                    rows.iter().map(|&r| (d.modularity[r], d.modularity_std[r])).collect(),
                ],
            }
        })
        .collect()
}

/// Pieces of a series between undefined (NaN) values.
fn runs_of_finite(x: &[f64], y: &[(f64, f64)]) -> Vec<Vec<(f64, f64, f64)>> {
    let mut out = vec![Vec::new()];
    for (xi, &(v, s)) in x.iter().zip(y) {
        if v.is_finite() {
            out.last_mut().expect("non-empty").push((*xi, v, if s.is_finite() { s } else { 0.0 }));
        } else if !out.last().expect("non-empty").is_empty() {
            out.push(Vec::new());
        }
    }
    out.retain(|p| !p.is_empty());
    out
}

impl Plot for Figure1 {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Draw
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE).or_text()?;
        let root = root.titled("Force-network descriptors over time", (FAMILY, 26)).or_text()?;
        let xs = Range::of(self.series.iter().flat_map(|s| s.steps.iter().copied()));
        let panels = root.split_evenly((3, 1));
        for (p, area) in panels.iter().enumerate() {
            let yr = Range::of(self.series.iter().flat_map(|s| {
                s.panels[p].iter().flat_map(|&(v, e)| {
                    let e = if e.is_finite() { e.max(0.0) } else { 0.0 };
                    [v - e, v + e]
                })
            }));
            let last = p == PANELS.len() - 1;
            let mut chart = ChartBuilder::on(area)
                .margin(10)
                .margin_right(30)
                .x_label_area_size(if last { 60 } else { 35 })
                .y_label_area_size(90)
                .build_cartesian_2d(xs.padded(0.02), yr.padded(0.1))
                .or_text()?;
            let dt = self.dt;
            let xdesc = match dt {
                Some(dt) => format!("step (time t = step × dt, dt = {})", fmt_num(dt)),
                None => "step".into(),
            };
            let mut mesh = chart.configure_mesh();
            mesh.x_labels(8)
                .y_labels(5)
                .x_label_formatter(&|v| format!("{v:.0}"))
                .y_label_formatter(&|v| fmt_num(*v))
                .y_desc(PANELS[p].0)
                .label_style((FAMILY, 16))
                .axis_desc_style((FAMILY, 17))
                .light_line_style(WHITE.mix(0.0));
            if last {
                mesh.x_desc(xdesc);
            }
            mesh.draw().or_text()?;
            for (k, s) in self.series.iter().enumerate() {
                let colour = PALETTE[k % PALETTE.len()];
                for piece in runs_of_finite(&s.steps, &s.panels[p]) {
                    if piece.iter().any(|&(_, _, e)| e > 0.0) {
                        let mut band: Vec<(f64, f64)> = piece.iter().map(|&(x, v, e)| (x, v + e)).collect();
                        band.extend(piece.iter().rev().map(|&(x, v, e)| (x, v - e)));
                        chart.draw_series(std::iter::once(Polygon::new(band, colour.mix(0.2).filled()))).or_text()?;
                    }
                    let line = chart
                        .draw_series(LineSeries::new(piece.iter().map(|&(x, v, _)| (x, v)), colour.stroke_width(2)))
                        .or_text()?;
                    if p == 0 {
                        line.label(s.run.clone())
                            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(3)));
                    }
                    chart
                        .draw_series(piece.iter().map(|&(x, v, _)| Circle::new((x, v), 3, colour.filled())))
                        .or_text()?;
                }
            }
            if p == 0 {
                chart
                    .configure_series_labels()
                    .position(SeriesLabelPosition::UpperRight)
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK.mix(0.4))
                    .label_font((FAMILY, 15))
                    .draw()
                    .or_text()?;
            }
            area.draw(&Text::new(PANELS[p].1, (110, 16), (FAMILY, 14).into_font().color(&BLACK.mix(0.7)))).or_text()?;
        }
        Ok(())
    }
}

/// Draws Figure 1, or records why not.
pub(super) fn figure1(run: &RunData, set: &mut FigureSet) -> Result<()> {
    let Some(d) = &run.descriptors else {
        set.omit("fig1_descriptors", "no `descriptors` table in the run directory (the analysis stage did not run)");
        return Ok(());
    };
    if d.is_empty() {
        set.omit("fig1_descriptors", "the `descriptors` table has no rows");
        return Ok(());
    }
    let fig = Figure1 { series: collect(d), dt: run.scene.as_ref().map(|s| s.time.dt) };
    let runs: Vec<&str> = fig.series.iter().map(|s| s.run.as_str()).collect();
    let caption = format!(
        "Degree assortativity, spectral gap of the normalised Laplacian and force-weighted Louvain modularity \
         (mean over seeds, band ± sd) of the force network at every recorded step; runs: {}.",
        runs.join(", ")
    );
    set.add("fig1_descriptors", "Figure 1: network descriptors over time", caption, (1100, 1050), &fig)
}
