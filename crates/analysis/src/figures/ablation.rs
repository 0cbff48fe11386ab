//! Ablation figures from `ablation/metrics.parquet` (one row per finished run, split
//! `test`): metric bars per condition (mean ± sample sd over seeds, every seed a dot),
//! and the λ_topo sweep of condition `full`.
//!
//! Which rows a bar uses: for `full`, the rows at the scene's `learning.lambda_topo` (the
//! λ of the main model; the other λ values are in the sweep figure); for every other
//! condition, one bar per λ it was run at, labelled with that λ when there are several.

use std::collections::BTreeMap;

use plotters::coord::Shift;
use plotters::prelude::*;
use shared::tables::MetricsTable;

use super::series::PALETTE;
use super::style::{Draw, FAMILY, OrText, Plot, Range, fmt_num};
use super::{FigureSet, RunData};
use crate::error::Result;

/// Condition label of the full model (EGNN + PINN + PH term).
pub const FULL: &str = "full";

/// Bar order: the full model, then conditions (i)–(v) of model.md §8 as the ablation
/// labels them; any other label follows in name order.
const ORDER: [&str; 6] = [FULL, "egnn", "refine", "l1", "l0", "modularity"];

/// The metrics shown, with their axis labels.
const METRICS: [(&str, &str); 6] = [
    ("rmse", "RMSE (force units)"),
    ("mae", "MAE (force units)"),
    ("r2", "R² (per-particle forces)"),
    ("h0_dominant_lifetime", "dominant H0 lifetime"),
    ("h1_mean_lifetime", "mean H1 lifetime"),
    ("spectral_gap", "spectral gap λ₂"),
];

fn column<'a>(t: &'a MetricsTable, name: &str) -> &'a [f64] {
    match name {
        "rmse" => &t.rmse,
        "mae" => &t.mae,
        "r2" => &t.r2,
        "h0_dominant_lifetime" => &t.h0_dominant_lifetime,
        "h1_mean_lifetime" => &t.h1_mean_lifetime,
        "spectral_gap" => &t.spectral_gap,
        _ => unreachable!("METRICS names only known columns"),
    }
}

/// Mean and sample standard deviation (0 for one value) of the finite values.
fn mean_sd(v: &[f64]) -> Option<(f64, f64)> {
    let v: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 { v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0) } else { 0.0 };
    Some((m, var.sqrt()))
}

/// An error whisker from `a` to `b` with end caps of half-size `cap` (data units).
fn whisker(a: (f64, f64), b: (f64, f64), cap: (f64, f64)) -> [Vec<(f64, f64)>; 3] {
    // `cap` is the caps' half-extent across the whisker: (dx, dy) for a vertical or
    // horizontal whisker respectively.
    let end = |p: (f64, f64)| {
        if cap.0 > 0.0 {
            vec![(p.0 - cap.0, p.1), (p.0 + cap.0, p.1)]
        } else {
            vec![(p.0, p.1 - cap.1), (p.0, p.1 + cap.1)]
        }
    };
    [vec![a, b], end(a), end(b)]
}

/// Offset of seed `q` of `m` across its bar, so that seeds with equal values stay
/// visible: evenly over ±0.15 (in bar units).
fn spread(q: usize, m: usize) -> f64 {
    if m > 1 { -0.15 + 0.3 * q as f64 / (m - 1) as f64 } else { 0.0 }
}

/// One bar: a label and the row indices of its seeds.
struct Group {
    label: String,
    rows: Vec<usize>,
}

fn bar_groups(t: &MetricsTable, lambda_full: f64) -> Vec<Group> {
    let test: Vec<usize> = (0..t.run.len()).filter(|&r| t.split[r] == "test").collect();
    let mut by: BTreeMap<(usize, String), BTreeMap<u64, Vec<usize>>> = BTreeMap::new();
    for &r in &test {
        let full = t.condition[r] == FULL;
        if full && (t.lambda[r] - lambda_full).abs() > 1e-12 {
            continue;
        }
        let rank = ORDER.iter().position(|c| *c == t.condition[r]).unwrap_or(ORDER.len());
        by.entry((rank, t.condition[r].clone())).or_default().entry(t.lambda[r].to_bits()).or_default().push(r);
    }
    let mut out = Vec::new();
    for ((_, condition), lambdas) in by {
        let several = lambdas.len() > 1;
        let mut lambdas: Vec<(f64, Vec<usize>)> = lambdas.into_iter().map(|(b, r)| (f64::from_bits(b), r)).collect();
        lambdas.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (lambda, rows) in lambdas {
            // λ is λ_topo for the full model and the penalty's strength for (iii)–(v).
            let label = if condition == FULL {
                format!("{condition} λ={}", fmt_num(lambda))
            } else if several {
                format!("{condition} {}", fmt_num(lambda))
            } else {
                condition.clone()
            };
            out.push(Group { label, rows });
        }
    }
    out
}

struct Bars<'a> {
    t: &'a MetricsTable,
    groups: Vec<Group>,
}

impl Plot for Bars<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Draw
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE).or_text()?;
        let root = root.titled("Ablation (test split): mean ± sd over seeds, dots = seeds", (FAMILY, 24)).or_text()?;
        let panels = root.split_evenly((2, 3));
        let n = self.groups.len();
        let label_w = 12 + 9 * self.groups.iter().map(|g| g.label.chars().count()).max().unwrap_or(4) as u32;
        for (area, (name, desc)) in panels.iter().zip(METRICS) {
            let col = column(self.t, name);
            let stats: Vec<Option<(f64, f64)>> =
                self.groups.iter().map(|g| mean_sd(&g.rows.iter().map(|&r| col[r]).collect::<Vec<_>>())).collect();
            let mut values: Vec<f64> = self.groups.iter().flat_map(|g| g.rows.iter().map(|&r| col[r])).collect();
            values.extend(stats.iter().flatten().flat_map(|&(m, s)| [m - s, m + s]));
            values.push(0.0);
            let xr = Range::of(values);
            let mut chart = ChartBuilder::on(area)
                .margin(10)
                .margin_right(20)
                .x_label_area_size(50)
                .y_label_area_size(label_w)
                .build_cartesian_2d(xr.padded(0.05), -0.5..n as f64 - 0.5)
                .or_text()?;
            let groups = &self.groups;
            chart
                .configure_mesh()
                .disable_y_mesh()
                .x_labels(5)
                .y_labels(n.max(1))
                .x_label_formatter(&|v| fmt_num(*v))
                .y_label_formatter(&|v| {
                    let k = v.round();
                    if (v - k).abs() < 1e-6 && k >= 0.0 && (k as usize) < n {
                        groups.get(n - 1 - k as usize).map_or(String::new(), |g| g.label.clone())
                    } else {
                        String::new()
                    }
                })
                .x_desc(desc)
                .label_style((FAMILY, 14))
                .axis_desc_style((FAMILY, 15))
                .light_line_style(WHITE.mix(0.0))
                .draw()
                .or_text()?;
            if stats.iter().all(Option::is_none) {
                area.draw(&Text::new("no values", (label_w as i32 + 40, 40), (FAMILY, 16))).or_text()?;
                continue;
            }
            for (k, (g, st)) in self.groups.iter().zip(&stats).enumerate() {
                // The first group (the full model) at the top.
                let y = (n - 1 - k) as f64;
                let colour = PALETTE[k % PALETTE.len()];
                if let Some((m, s)) = *st {
                    chart
                        .draw_series(std::iter::once(Rectangle::new(
                            [(0.0, y - 0.35), (m, y + 0.35)],
                            colour.mix(0.45).filled(),
                        )))
                        .or_text()?;
                    for path in whisker((m - s, y), (m + s, y), (0.0, 0.1)) {
                        chart.draw_series(std::iter::once(PathElement::new(path, BLACK.stroke_width(2)))).or_text()?;
                    }
                }
                chart
                    .draw_series(
                        g.rows
                            .iter()
                            .enumerate()
                            .filter(|(_, r)| col[**r].is_finite())
                            .map(|(q, &r)| Circle::new((col[r], y + spread(q, g.rows.len())), 3, BLACK.filled())),
                    )
                    .or_text()?;
            }
        }
        Ok(())
    }
}

struct Sweep<'a> {
    t: &'a MetricsTable,
    /// (λ, rows) ascending in λ.
    lambdas: Vec<(f64, Vec<usize>)>,
}

impl Plot for Sweep<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Draw
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE).or_text()?;
        let root =
            root.titled("λ_topo sweep of the full model (test split): mean ± sd over seeds", (FAMILY, 24)).or_text()?;
        let panels = root.split_evenly((2, 3));
        let n = self.lambdas.len();
        let lambdas = &self.lambdas;
        for (area, (name, desc)) in panels.iter().zip(METRICS) {
            let col = column(self.t, name);
            let stats: Vec<Option<(f64, f64)>> =
                lambdas.iter().map(|(_, rows)| mean_sd(&rows.iter().map(|&r| col[r]).collect::<Vec<_>>())).collect();
            let mut values: Vec<f64> = lambdas.iter().flat_map(|(_, rows)| rows.iter().map(|&r| col[r])).collect();
            values.extend(stats.iter().flatten().flat_map(|&(m, s)| [m - s, m + s]));
            let yr = Range::of(values);
            let mut chart = ChartBuilder::on(area)
                .margin(10)
                .margin_right(20)
                .x_label_area_size(50)
                .y_label_area_size(75)
                .build_cartesian_2d(-0.5..n as f64 - 0.5, yr.padded(0.1))
                .or_text()?;
            chart
                .configure_mesh()
                .disable_x_mesh()
                .x_labels(n.max(1))
                .y_labels(5)
                .x_label_formatter(&|v| {
                    let k = v.round();
                    if (v - k).abs() < 1e-6 && k >= 0.0 {
                        lambdas.get(k as usize).map_or(String::new(), |l| fmt_num(l.0))
                    } else {
                        String::new()
                    }
                })
                .y_label_formatter(&|v| fmt_num(*v))
                .x_desc("λ_topo")
                .y_desc(desc)
                .label_style((FAMILY, 14))
                .axis_desc_style((FAMILY, 15))
                .light_line_style(WHITE.mix(0.0))
                .draw()
                .or_text()?;
            let line: Vec<(f64, f64)> =
                stats.iter().enumerate().filter_map(|(k, s)| s.map(|(m, _)| (k as f64, m))).collect();
            if line.is_empty() {
                area.draw(&Text::new("no values", (120, 40), (FAMILY, 16))).or_text()?;
                continue;
            }
            chart.draw_series(LineSeries::new(line.iter().copied(), PALETTE[0].stroke_width(2))).or_text()?;
            for (k, st) in stats.iter().enumerate() {
                if let Some((m, s)) = *st {
                    chart.draw_series(std::iter::once(Circle::new((k as f64, m), 6, PALETTE[0].filled()))).or_text()?;
                    for path in whisker((k as f64, m - s), (k as f64, m + s), (0.12, 0.0)) {
                        chart
                            .draw_series(std::iter::once(PathElement::new(path, PALETTE[0].stroke_width(2))))
                            .or_text()?;
                    }
                }
                chart
                    .draw_series(lambdas[k].1.iter().enumerate().filter(|(_, r)| col[**r].is_finite()).map(
                        |(q, &r)| {
                            Circle::new((k as f64 + spread(q, lambdas[k].1.len()), col[r]), 3, BLACK.mix(0.7).filled())
                        },
                    ))
                    .or_text()?;
            }
        }
        Ok(())
    }
}

/// Draws the ablation figures, or records why not.
pub(super) fn figures(run: &RunData, set: &mut FigureSet) -> Result<()> {
    let Some(t) = &run.ablation else {
        let why = "no `ablation/metrics.parquet` in the run directory (run `cargo xtask ablation`)";
        set.omit("ablation_bars", why);
        set.omit("ablation_lambda", why);
        return Ok(());
    };
    // With `"auto"` the bar of `full` is its λ = 0.05 rows (the study's λ).
    let lambda_full = run.scene.as_ref().map_or(0.05, |s| s.learning.lambda_topo.fixed().unwrap_or(0.05));
    let groups = bar_groups(t, lambda_full);
    let runs = groups.iter().map(|g| g.rows.len()).sum::<usize>();
    if groups.is_empty() {
        set.omit("ablation_bars", "`ablation/metrics.parquet` has no test-split rows");
    } else {
        let labels: Vec<&str> = groups.iter().map(|g| g.label.as_str()).collect();
        let caption = format!(
            "Test-split metrics per condition ({} bars, {runs} runs): bar = mean, whisker = ± sample sd over \
             seeds, dots = seeds. The full model is shown at λ_topo = {} (the scene's value). Bars: {}.",
            groups.len(),
            fmt_num(lambda_full),
            labels.join("; ")
        );
        let height = 160 + 2 * (60 + 34 * groups.len() as u32).max(300);
        set.add("ablation_bars", "Ablation: metrics per condition", caption, (1700, height), &Bars { t, groups })?;
    }
    let mut sweep: BTreeMap<u64, Vec<usize>> = BTreeMap::new();
    for r in (0..t.run.len()).filter(|&r| t.split[r] == "test" && t.condition[r] == FULL) {
        sweep.entry(t.lambda[r].to_bits()).or_default().push(r);
    }
    let mut lambdas: Vec<(f64, Vec<usize>)> = sweep.into_iter().map(|(b, r)| (f64::from_bits(b), r)).collect();
    lambdas.sort_by(|a, b| a.0.total_cmp(&b.0));
    if lambdas.len() < 2 {
        set.omit(
            "ablation_lambda",
            format!("condition `{FULL}` has test rows at {} λ value(s); a sweep needs two", lambdas.len()),
        );
        return Ok(());
    }
    let caption = format!(
        "Test-split metrics of the full model against λ_topo ∈ {{{}}} (evenly spaced categories, not to scale): \
         mean ± sample sd over seeds, dots = seeds.",
        lambdas.iter().map(|l| fmt_num(l.0)).collect::<Vec<_>>().join(", ")
    );
    set.add("ablation_lambda", "Ablation: the λ_topo sweep", caption, (1500, 900), &Sweep { t, lambdas })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_and_sample_sd() {
        let (m, s) = mean_sd(&[1.0, 2.0, 3.0, f64::NAN]).unwrap();
        assert_eq!(m, 2.0);
        assert!((s - 1.0).abs() < 1e-12);
        assert_eq!(mean_sd(&[f64::NAN]), None);
    }
}
