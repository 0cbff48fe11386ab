//! Persistence figures and the per-step summary of Table 3: diagrams and barcodes of the
//! superlevel filtration (birth ≥ death in the threshold p ∈ [0, 1]) and the bar
//! lifetimes l = birth − death against step.
//!
//! The summary follows `topology::summary::summarise` (the numbers the topology stage
//! and the metrics use): the dominant H0 lifetime is the longest finite H0 bar; an
//! essential bar's length is its birth (it dies at p = 0); "above ε" counts bars with
//! l ≥ ε, essential ones included.

use std::collections::BTreeMap;

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use shared::tables::PersistenceTable;

use super::style::{Draw, FAMILY, OrText, Plot, Range, fmt_num};
use super::{FigureSet, RunData, evenly};
use crate::error::Result;

/// A labelled line of (step, value) points.
type Line<'a> = (&'a str, &'a Vec<(f64, f64)>, ShapeStyle);

const H0: RGBColor = RGBColor(31, 119, 180);
const H1: RGBColor = RGBColor(214, 39, 40);

/// One bar.
#[derive(Debug, Clone, Copy)]
struct Bar {
    dim: u32,
    birth: f64,
    death: f64,
    essential: bool,
}

impl Bar {
    fn length(&self) -> f64 {
        self.birth - self.death
    }
}

/// Bars grouped by (run, step).
fn group(t: &PersistenceTable) -> BTreeMap<(String, u64), Vec<Bar>> {
    let mut map: BTreeMap<(String, u64), Vec<Bar>> = BTreeMap::new();
    for r in 0..t.step.len() {
        map.entry((t.run[r].clone(), t.step[r])).or_default().push(Bar {
            dim: t.dim[r],
            birth: t.birth[r],
            death: t.death[r],
            essential: t.essential[r],
        });
    }
    map
}

/// Table 3: one step's persistence summary.
#[derive(Debug, Clone, PartialEq)]
pub struct PersistenceSummary {
    /// Run label.
    pub run: String,
    /// Step.
    pub step: u64,
    /// H0 bars (finite and essential).
    pub h0_bars: usize,
    /// H1 bars.
    pub h1_bars: usize,
    /// Essential H0 bars (connected components).
    pub components: usize,
    /// Longest finite H0 lifetime (`None` without finite H0 bars).
    pub dominant_h0: Option<f64>,
    /// Mean H1 lifetime.
    pub h1_mean: Option<f64>,
    /// Median H1 lifetime (mean of the middle two for an even count).
    pub h1_median: Option<f64>,
    /// H0 bars with l ≥ ε.
    pub h0_above_epsilon: usize,
    /// H1 bars with l ≥ ε.
    pub h1_above_epsilon: usize,
}

/// Table 3 rows, by run then step.
pub fn summarise_persistence(t: &PersistenceTable, epsilon: f64) -> Vec<PersistenceSummary> {
    group(t)
        .into_iter()
        .map(|((run, step), bars)| {
            let h0: Vec<&Bar> = bars.iter().filter(|b| b.dim == 0).collect();
            let mut h1: Vec<f64> = bars.iter().filter(|b| b.dim == 1).map(Bar::length).collect();
            h1.sort_by(f64::total_cmp);
            let n1 = h1.len();
            PersistenceSummary {
                run,
                step,
                h0_bars: h0.len(),
                h1_bars: n1,
                components: h0.iter().filter(|b| b.essential).count(),
                dominant_h0: h0.iter().filter(|b| !b.essential).map(|b| b.length()).reduce(f64::max),
                h1_mean: (n1 > 0).then(|| h1.iter().sum::<f64>() / n1 as f64),
                h1_median: (n1 > 0).then(|| if n1 % 2 == 1 { h1[n1 / 2] } else { 0.5 * (h1[n1 / 2 - 1] + h1[n1 / 2]) }),
                h0_above_epsilon: h0.iter().filter(|b| b.length() >= epsilon).count(),
                h1_above_epsilon: h1.iter().filter(|&&l| l >= epsilon).count(),
            }
        })
        .collect()
}

/// The run label the figures show: `pinn` if present, else `ground_truth`, else the
/// first in name order.
fn chosen_run(groups: &BTreeMap<(String, u64), Vec<Bar>>) -> Option<String> {
    let has = |r: &str| groups.keys().any(|(run, _)| run == r);
    [super::PREDICTED_RUN, crate::stage::RUN_LABEL]
        .into_iter()
        .find(|r| has(r))
        .map(str::to_string)
        .or_else(|| groups.keys().next().map(|(r, _)| r.clone()))
}

fn grid_shape(n: usize, cols: usize) -> (usize, usize) {
    let cols = cols.min(n).max(1);
    (n.div_ceil(cols), cols)
}

/// The chart of one panel of a step grid (f64 axes).
type PanelChart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Some steps of one run, drawn as a grid of panels with `cols` panels to a row.
struct StepGrid {
    run: String,
    steps: Vec<(u64, Vec<Bar>)>,
    cols: usize,
}

impl StepGrid {
    /// (rows, columns) of the grid.
    fn shape(&self) -> (usize, usize) {
        grid_shape(self.steps.len(), self.cols)
    }

    /// The steps shown, for the caption.
    fn shown(&self) -> String {
        let shown: Vec<String> = self.steps.iter().map(|(s, _)| s.to_string()).collect();
        shown.join(", ")
    }

    /// Clears `root`, writes `title` above the grid and returns one area per step.
    fn panels<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        title: &str,
    ) -> std::result::Result<Vec<DrawingArea<DB, Shift>>, String>
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE).or_text()?;
        let root = root.titled(title, (FAMILY, 22)).or_text()?;
        Ok(root.split_evenly(self.shape()))
    }

    /// The chart of one panel, with `caption` above it.
    fn chart<'a, DB: DrawingBackend>(
        area: &'a DrawingArea<DB, Shift>,
        caption: String,
        x: std::ops::Range<f64>,
        y: std::ops::Range<f64>,
    ) -> std::result::Result<PanelChart<'a, DB>, String>
    where
        DB::ErrorType: 'static,
    {
        ChartBuilder::on(area)
            .caption(caption, (FAMILY, 17))
            .margin(8)
            .x_label_area_size(42)
            .y_label_area_size(52)
            .build_cartesian_2d(x, y)
            .or_text()
    }
}

/// Persistence diagrams: one (birth, death) point per bar.
struct Diagrams(StepGrid);

impl Plot for Diagrams {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Draw
    where
        DB::ErrorType: 'static,
    {
        let g = &self.0;
        let title = format!("Persistence diagrams (run {}): ● H0, ▲ H1, hollow = essential (dies at p = 0)", g.run);
        let panels = g.panels(root, &title)?;
        for (area, (step, bars)) in panels.iter().zip(&g.steps) {
            let mut chart = StepGrid::chart(area, format!("step {step}"), -0.02..1.04, -0.02..1.04)?;
            chart
                .configure_mesh()
                .x_labels(6)
                .y_labels(6)
                .x_label_formatter(&|v| fmt_num(*v))
                .y_label_formatter(&|v| fmt_num(*v))
                .x_desc("birth p")
                .y_desc("death p")
                .label_style((FAMILY, 13))
                .axis_desc_style((FAMILY, 14))
                .light_line_style(WHITE.mix(0.0))
                .draw()
                .or_text()?;
            chart.draw_series(LineSeries::new([(0.0, 0.0), (1.0, 1.0)], BLACK.mix(0.4).stroke_width(1))).or_text()?;
            for b in bars {
                let colour = if b.dim == 0 { H0 } else { H1 };
                let style = if b.essential { colour.stroke_width(2) } else { colour.mix(0.6).filled() };
                let at = (b.birth, b.death);
                if b.dim == 0 {
                    chart.draw_series(std::iter::once(Circle::new(at, 4, style))).or_text()?;
                } else {
                    chart.draw_series(std::iter::once(TriangleMarker::new(at, 5, style))).or_text()?;
                }
            }
        }
        Ok(())
    }
}

/// Barcodes: one horizontal bar from death to birth per bar, longest first.
struct Barcodes(StepGrid);

impl Plot for Barcodes {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Draw
    where
        DB::ErrorType: 'static,
    {
        let g = &self.0;
        let title = format!("Barcodes (run {}): blue H0, red H1, longest first; each bar spans [death, birth]", g.run);
        let panels = g.panels(root, &title)?;
        for (area, (step, bars)) in panels.iter().zip(&g.steps) {
            let mut sorted: Vec<&Bar> = bars.iter().collect();
            sorted.sort_by(|a, b| a.dim.cmp(&b.dim).then(b.length().total_cmp(&a.length())));
            let n = sorted.len().max(1) as f64;
            let n0 = sorted.iter().filter(|b| b.dim == 0).count();
            let caption = format!("step {step}: {n0} H0, {} H1 bars", sorted.len() - n0);
            let mut chart = StepGrid::chart(area, caption, 0.0..1.0, 0.0..n)?;
            chart
                .configure_mesh()
                .disable_y_mesh()
                .x_labels(6)
                .y_labels(5)
                .x_label_formatter(&|v| fmt_num(*v))
                .y_label_formatter(&|v| format!("{v:.0}"))
                .x_desc("threshold p")
                .y_desc("bar (rank)")
                .label_style((FAMILY, 13))
                .axis_desc_style((FAMILY, 14))
                .light_line_style(WHITE.mix(0.0))
                .draw()
                .or_text()?;
            // Thick enough to see, never overlapping: at most 4 px, at least 1.
            let px = (area.dim_in_pixel().1 as f64 - 100.0) / n;
            let width = px.clamp(1.0, 4.0) as u32;
            for (k, b) in sorted.iter().enumerate() {
                let colour = if b.dim == 0 { H0 } else { H1 };
                let y = n - k as f64 - 0.5;
                let style = if b.essential { colour.stroke_width(width) } else { colour.mix(0.75).stroke_width(width) };
                chart
                    .draw_series(std::iter::once(PathElement::new(vec![(b.death, y), (b.birth, y)], style)))
                    .or_text()?;
            }
        }
        Ok(())
    }
}

struct Lifetimes {
    run: String,
    steps: Vec<(u64, Vec<Bar>)>,
}

impl Plot for Lifetimes {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Draw
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE).or_text()?;
        let root = root.titled(&format!("Bar lifetimes over time (run {})", self.run), (FAMILY, 24)).or_text()?;
        let xs = Range::of(self.steps.iter().map(|(s, _)| *s as f64));
        let panels = root.split_evenly((2, 1));
        for (dim, area) in panels.iter().enumerate() {
            let colour = if dim == 0 { H0 } else { H1 };
            let points: Vec<(f64, f64)> = self
                .steps
                .iter()
                .flat_map(|(s, bars)| {
                    bars.iter().filter(|b| b.dim == dim as u32 && !b.essential).map(|b| (*s as f64, b.length()))
                })
                .collect();
            // H1 lifetimes are short: the axis ends just above the longest one.
            let top = points.iter().map(|p| p.1).fold(0.0, f64::max);
            let mut chart = ChartBuilder::on(area)
                .margin(10)
                .margin_right(30)
                .x_label_area_size(if dim == 1 { 55 } else { 35 })
                .y_label_area_size(90)
                .build_cartesian_2d(xs.padded(0.03), 0.0..(1.1 * top).clamp(0.05, 1.02))
                .or_text()?;
            let mut mesh = chart.configure_mesh();
            mesh.x_labels(8)
                .y_labels(6)
                .x_label_formatter(&|v| format!("{v:.0}"))
                .y_label_formatter(&|v| fmt_num(*v))
                .y_desc(if dim == 0 { "H0 lifetime l = birth − death" } else { "H1 lifetime l = birth − death" })
                .label_style((FAMILY, 16))
                .axis_desc_style((FAMILY, 16))
                .light_line_style(WHITE.mix(0.0));
            if dim == 1 {
                mesh.x_desc("step");
            }
            mesh.draw().or_text()?;
            chart.draw_series(points.iter().map(|&p| Circle::new(p, 3, colour.mix(0.25).filled()))).or_text()?;
            let per_step = |f: &dyn Fn(&mut Vec<f64>) -> Option<f64>| -> Vec<(f64, f64)> {
                self.steps
                    .iter()
                    .filter_map(|(s, bars)| {
                        let mut l: Vec<f64> =
                            bars.iter().filter(|b| b.dim == dim as u32 && !b.essential).map(Bar::length).collect();
                        f(&mut l).map(|v| (*s as f64, v))
                    })
                    .collect()
            };
            let max = per_step(&|l| l.iter().copied().reduce(f64::max));
            let mean = per_step(&|l| (!l.is_empty()).then(|| l.iter().sum::<f64>() / l.len() as f64));
            let median = per_step(&|l| {
                l.sort_by(f64::total_cmp);
                let n = l.len();
                (n > 0).then(|| if n % 2 == 1 { l[n / 2] } else { 0.5 * (l[n / 2 - 1] + l[n / 2]) })
            });
            let lines: [Line<'_>; 3] = [
                (if dim == 0 { "dominant (longest finite)" } else { "longest" }, &max, colour.stroke_width(3)),
                ("mean", &mean, BLACK.stroke_width(2)),
                ("median", &median, RGBColor(120, 120, 120).stroke_width(2)),
            ];
            for (label, line, style) in lines {
                chart
                    .draw_series(LineSeries::new(line.iter().copied(), style))
                    .or_text()?
                    .label(label)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style));
            }
            chart
                .configure_series_labels()
                .position(if dim == 0 { SeriesLabelPosition::LowerLeft } else { SeriesLabelPosition::UpperRight })
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK.mix(0.4))
                .label_font((FAMILY, 14))
                .draw()
                .or_text()?;
        }
        Ok(())
    }
}

/// Draws the persistence figures, or records why not.
pub(super) fn figures(run: &RunData, set: &mut FigureSet) -> Result<()> {
    let stems = ["persistence_diagrams", "persistence_barcodes", "persistence_lifetimes"];
    let Some(t) = &run.persistence else {
        for s in stems {
            set.omit(s, "no `persistence` table in the run directory (the topology stage did not run)");
        }
        return Ok(());
    };
    let groups = group(t);
    let Some(label) = chosen_run(&groups) else {
        for s in stems {
            set.omit(s, "the `persistence` table has no rows");
        }
        return Ok(());
    };
    let all: Vec<(u64, Vec<Bar>)> =
        groups.into_iter().filter(|((r, _), _)| *r == label).map(|((_, s), b)| (s, b)).collect();
    let index: Vec<usize> = (0..all.len()).collect();
    let pick = |k: usize| -> Vec<(u64, Vec<Bar>)> { evenly(&index, k).into_iter().map(|i| all[i].clone()).collect() };

    let diagrams = Diagrams(StepGrid { run: label.clone(), steps: pick(12), cols: 4 });
    let (rows, cols) = diagrams.0.shape();
    set.add(
        "persistence_diagrams",
        "Persistence diagrams",
        format!(
            "H0 (circles) and H1 (triangles) diagrams of the force network (run {label}), superlevel filtration of \
             the min-max normalised ‖f_ij‖, at steps {} ({} of {} recorded steps). Essential bars are hollow and \
             sit at death 0.",
            diagrams.0.shown(),
            diagrams.0.steps.len(),
            all.len()
        ),
        (340 * cols as u32 + 20, 340 * rows as u32 + 50),
        &diagrams,
    )?;

    let barcodes = Barcodes(StepGrid { run: label.clone(), steps: pick(6), cols: 3 });
    let (rows, cols) = barcodes.0.shape();
    set.add(
        "persistence_barcodes",
        "Persistence barcodes",
        format!(
            "Barcodes (run {label}) at steps {}: each bar spans [death, birth] in the threshold p; H0 above H1, \
             longest first; the essential H0 bar spans [0, 1].",
            barcodes.0.shown()
        ),
        (480 * cols as u32 + 20, 420 * rows as u32 + 50),
        &barcodes,
    )?;

    let lifetimes = Lifetimes { run: label.clone(), steps: all };
    set.add(
        "persistence_lifetimes",
        "Bar lifetimes over time",
        format!(
            "Finite H0 (top) and H1 (bottom) bar lifetimes of run {label} at every recorded step (dots), with the \
             longest, mean and median per step. Essential bars (length = birth) are left out of the dots."
        ),
        (1100, 850),
        &lifetimes,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summary_of_a_hand_made_diagram() {
        let mut t = PersistenceTable::default();
        // One component (essential H0), two finite H0 bars, three H1 bars.
        for (dim, b, d, e) in [
            (0, 1.0, 0.0, true),
            (0, 1.0, 0.6, false),
            (0, 1.0, 0.9, false),
            (1, 0.5, 0.2, false),
            (1, 0.4, 0.39995, false),
            (1, 0.8, 0.0, true),
        ] {
            t.run.push("r".into());
            t.step.push(3);
            t.dim.push(dim);
            t.birth.push(b);
            t.death.push(d);
            t.essential.push(e);
            t.birth_edge.push(-1);
            t.death_edge.push(-1);
        }
        let s = &summarise_persistence(&t, 1e-4)[0];
        assert_eq!((s.h0_bars, s.h1_bars, s.components), (3, 3, 1));
        assert!((s.dominant_h0.unwrap() - 0.4).abs() < 1e-12);
        let h1 = [0.3, 0.4 - 0.39995, 0.8];
        assert!((s.h1_mean.unwrap() - h1.iter().sum::<f64>() / 3.0).abs() < 1e-12);
        assert!((s.h1_median.unwrap() - 0.3).abs() < 1e-12);
        assert_eq!((s.h0_above_epsilon, s.h1_above_epsilon), (3, 2));
    }
}
