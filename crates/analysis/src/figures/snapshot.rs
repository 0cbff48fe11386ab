//! Figures 2a and 2b: the suspension at one recorded step, in the periodic box.
//!
//! 2a has three panels: (a) orientation arrows e_i = (cos θ_i, sin θ_i), length by speed
//! ‖v_i‖, colour by the local polar order |⟨e⟩| over the particle and its graph
//! neighbours; (b) the pair forces f_ij as edges, width and opacity by ‖f_ij‖, nodes
//! sized by speed; (c) the coarse-grained field: Gaussian-kernel averages (periodic,
//! width = the mean spacing L/√N) of the net pair force F_i = Σ_j f_ij as a quiver and
//! its streamlines, over a colour map of the coarse-grained speed.
//!
//! 2b is the interaction graph (every neighbour pair within the cutoff): edges coloured
//! by Ollivier–Ricci curvature, nodes by betweenness and sized by degree (from the
//! analysis tables of run `ground_truth`, when present).
//!
//! Edges that cross a wall are drawn as two pieces, one at each end.

use std::collections::HashMap;

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use super::style::{
    DIVERGING, Draw, FAMILY, OrText, Plot, Range, VIRIDIS, arrow_path, colour_bar, fmt_num, min_image, periodic_segment,
};
use super::{FigureOptions, FigureSet, PREDICTED_RUN, RunData, pick_step};
use crate::error::Result;

/// One step of the suspension, indexed by particle id.
#[derive(Debug, Clone)]
pub(super) struct Snapshot {
    pub side: f64,
    pub step: u64,
    pub pos: Vec<(f64, f64)>,
    pub theta: Vec<f64>,
    pub speed: Vec<f64>,
    /// Pair forces (i, j, f_ij on i).
    pub forces: Vec<(usize, usize, (f64, f64))>,
    /// Neighbour pairs (i, j) within the cutoff.
    pub edges: Vec<(usize, usize)>,
    /// Where the forces came from (for captions).
    pub force_source: String,
}

impl Snapshot {
    fn n(&self) -> usize {
        self.pos.len()
    }

    /// |⟨e⟩| over each particle and its neighbours: 1 = aligned, ~1/√(k+1) for random.
    fn local_order(&self) -> Vec<f64> {
        let mut sum: Vec<(f64, f64)> = self.theta.iter().map(|t| (t.cos(), t.sin())).collect();
        let mut count = vec![1.0f64; self.n()];
        for &(i, j) in &self.edges {
            let (ei, ej) = ((self.theta[i].cos(), self.theta[i].sin()), (self.theta[j].cos(), self.theta[j].sin()));
            sum[i].0 += ej.0;
            sum[i].1 += ej.1;
            sum[j].0 += ei.0;
            sum[j].1 += ei.1;
            count[i] += 1.0;
            count[j] += 1.0;
        }
        sum.iter().zip(&count).map(|(s, c)| s.0.hypot(s.1) / c).collect()
    }

    /// F_i = Σ_j f_ij (f on i, −f on j).
    fn net_force(&self) -> Vec<(f64, f64)> {
        let mut f = vec![(0.0, 0.0); self.n()];
        for &(i, j, (fx, fy)) in &self.forces {
            f[i].0 += fx;
            f[i].1 += fy;
            f[j].0 -= fx;
            f[j].1 -= fy;
        }
        f
    }
}

/// Gaussian-kernel (periodic, truncated at 3σ) averages of speed and net force on an
/// m × m grid of cell centres; returns (speed, fx, fy) per cell, row-major in (iy, ix).
pub(super) fn coarse_grain(s: &Snapshot, m: usize) -> Vec<(f64, f64, f64)> {
    let sigma = s.side / (s.n().max(1) as f64).sqrt();
    let force = s.net_force();
    let h = s.side / m as f64;
    let mut out = Vec::with_capacity(m * m);
    for iy in 0..m {
        for ix in 0..m {
            let c = ((ix as f64 + 0.5) * h, (iy as f64 + 0.5) * h);
            let (mut w, mut sp, mut fx, mut fy) = (0.0, 0.0, 0.0, 0.0);
            for (k, &p) in s.pos.iter().enumerate() {
                let d = min_image(c, p, s.side);
                let r2 = (d.0 * d.0 + d.1 * d.1) / (sigma * sigma);
                if r2 > 9.0 {
                    continue;
                }
                let kw = (-0.5 * r2).exp();
                w += kw;
                if s.speed[k].is_finite() {
                    sp += kw * s.speed[k];
                }
                fx += kw * force[k].0;
                fy += kw * force[k].1;
            }
            out.push(if w > 0.0 { (sp / w, fx / w, fy / w) } else { (0.0, 0.0, 0.0) });
        }
    }
    out
}

/// Bilinear, periodic interpolation of the force part of a coarse-grained grid.
fn sample(grid: &[(f64, f64, f64)], m: usize, side: f64, p: (f64, f64)) -> (f64, f64) {
    let h = side / m as f64;
    let (u, v) = (p.0 / h - 0.5, p.1 / h - 0.5);
    let (i0, j0) = (u.floor(), v.floor());
    let (fu, fv) = (u - i0, v - j0);
    let idx = |i: f64, j: f64| {
        let (i, j) = ((i as i64).rem_euclid(m as i64) as usize, (j as i64).rem_euclid(m as i64) as usize);
        grid[j * m + i]
    };
    let (a, b, c, d) = (idx(i0, j0), idx(i0 + 1.0, j0), idx(i0, j0 + 1.0), idx(i0 + 1.0, j0 + 1.0));
    let lerp = |a: f64, b: f64, c: f64, d: f64| (1.0 - fv) * ((1.0 - fu) * a + fu * b) + fv * ((1.0 - fu) * c + fu * d);
    (lerp(a.1, b.1, c.1, d.1), lerp(a.2, b.2, c.2, d.2))
}

/// Streamlines of the coarse-grained force: from seeds on a regular grid, midpoint steps
/// of length `h` along the unit direction, both ways, wrapping at the walls (a new
/// polyline starts after each wrap). Stops where the field is below 2 % of its maximum.
pub(super) fn streamlines(grid: &[(f64, f64, f64)], m: usize, side: f64, seeds: usize) -> Vec<Vec<(f64, f64)>> {
    let fmax = grid.iter().map(|g| g.1.hypot(g.2)).fold(0.0, f64::max);
    let mut lines = Vec::new();
    if fmax <= 0.0 {
        return lines;
    }
    let h = side / 150.0;
    let steps = 110;
    let dir = |p: (f64, f64), sign: f64| {
        let f = sample(grid, m, side, p);
        let n = f.0.hypot(f.1);
        (n > 0.02 * fmax).then(|| (sign * f.0 / n, sign * f.1 / n))
    };
    for sy in 0..seeds {
        for sx in 0..seeds {
            let seed = ((sx as f64 + 0.5) * side / seeds as f64, (sy as f64 + 0.5) * side / seeds as f64);
            for sign in [1.0, -1.0] {
                let mut p = seed;
                let mut line = vec![p];
                for _ in 0..steps {
                    let Some(d1) = dir(p, sign) else { break };
                    let mid = (p.0 + 0.5 * h * d1.0, p.1 + 0.5 * h * d1.1);
                    let Some(d2) = dir(mid, sign) else { break };
                    let q = (p.0 + h * d2.0, p.1 + h * d2.1);
                    let wrapped = (q.0.rem_euclid(side), q.1.rem_euclid(side));
                    if wrapped != q {
                        line.push(q);
                        lines.push(std::mem::take(&mut line));
                        line.push((wrapped.0 - (q.0 - p.0), wrapped.1 - (q.1 - p.1)));
                    }
                    line.push(wrapped);
                    p = wrapped;
                }
                if line.len() > 1 {
                    lines.push(line);
                }
            }
        }
    }
    lines
}

type BoxChart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A square chart of the box with axes in length units.
fn box_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    side: f64,
    caption: &str,
) -> std::result::Result<BoxChart<'a, DB>, String>
where
    DB::ErrorType: 'static,
{
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (FAMILY, 19))
        .margin(10)
        .margin_left(28)
        .x_label_area_size(50)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..side, 0.0..side)
        .or_text()?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(6)
        .y_labels(6)
        .x_label_formatter(&|v| fmt_num(*v))
        .y_label_formatter(&|v| fmt_num(*v))
        .x_desc("x (length)")
        .y_desc("y (length)")
        .label_style((FAMILY, 15))
        .axis_desc_style((FAMILY, 16))
        .draw()
        .or_text()?;
    Ok(chart)
}

fn draw_pieces<DB: DrawingBackend>(
    chart: &mut BoxChart<'_, DB>,
    a: (f64, f64),
    d: (f64, f64),
    side: f64,
    style: ShapeStyle,
) -> Draw
where
    DB::ErrorType: 'static,
{
    for (p, q) in periodic_segment(a, d, side) {
        chart.draw_series(std::iter::once(PathElement::new(vec![p, q], style))).or_text()?;
    }
    Ok(())
}

/// Width in pixels of a square box chart inside an area of `w × h`.
const PANEL: (u32, u32) = (640, 620);
const KEY_W: u32 = 140;

struct Figure2a<'a> {
    s: &'a Snapshot,
}

impl Plot for Figure2a<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Draw
    where
        DB::ErrorType: 'static,
    {
        let s = self.s;
        root.fill(&WHITE).or_text()?;
        let root = root.titled(&format!("Suspension at step {}", s.step), (FAMILY, 26)).or_text()?;
        let cols = root.split_evenly((1, 3));
        let speed = Range::of(s.speed.iter().copied());
        let spacing = s.side / (s.n().max(1) as f64).sqrt();

        // (a) Orientations.
        let (plot, key) = cols[0].split_horizontally(PANEL.0);
        let order = s.local_order();
        // The data's own range: at mean degree ~28 random orientations give |⟨e⟩| ≈ 0.2,
        // and a fixed [0, 1] scale would paint every arrow the same dark colour.
        let order_range = Range::of(order.iter().copied());
        let mut chart = box_chart(&plot, s.side, "(a) orientation, length ∝ speed")?;
        let scale = 0.8 * spacing / speed.hi.max(1e-12);
        for k in 0..s.n() {
            let sp = if s.speed[k].is_finite() { s.speed[k] } else { speed.hi };
            let len = (sp * scale).max(0.2 * spacing);
            let v = (len * s.theta[k].cos(), len * s.theta[k].sin());
            let tail = (s.pos[k].0 - 0.5 * v.0, s.pos[k].1 - 0.5 * v.1);
            let colour = VIRIDIS.at(order_range.norm(order[k]));
            for path in arrow_path(tail, v, 0.35) {
                chart.draw_series(std::iter::once(PathElement::new(path, colour.stroke_width(2)))).or_text()?;
            }
        }
        colour_bar(&key, VIRIDIS, 0.0, order_range, "local polar order |⟨e⟩|")?;

        // (b) Pair forces.
        let (plot, key) = cols[1].split_horizontally(PANEL.0);
        let mut chart = box_chart(&plot, s.side, &format!("(b) pair forces ({})", s.force_source))?;
        let mags: Vec<f64> = s.forces.iter().map(|f| f.2.0.hypot(f.2.1)).collect();
        let fmax = mags.iter().copied().fold(0.0, f64::max);
        let edge_colour = RGBColor(20, 60, 150);
        let mut order_by_mag: Vec<usize> = (0..mags.len()).collect();
        order_by_mag.sort_by(|&a, &b| mags[a].total_cmp(&mags[b]));
        for &e in &order_by_mag {
            let (i, j, _) = s.forces[e];
            let t = if fmax > 0.0 { mags[e] / fmax } else { 0.0 };
            let d = min_image(s.pos[i], s.pos[j], s.side);
            let style = edge_style(edge_colour, t);
            draw_pieces(&mut chart, s.pos[i], d, s.side, style)?;
        }
        let radius = |sp: f64| if sp.is_finite() { 2.0 + 6.0 * speed.norm(sp) } else { 2.0 };
        chart
            .draw_series((0..s.n()).map(|k| {
                Circle::new(s.pos[k], radius(s.speed[k]).round() as i32, RGBColor(40, 40, 40).mix(0.85).filled())
            }))
            .or_text()?;
        draw_key(&key, fmax, edge_colour, speed)?;

        // (c) Coarse-grained field.
        let (plot, key) = cols[2].split_horizontally(PANEL.0);
        let m = 40;
        let grid = coarse_grain(s, m);
        let sp_range = Range::of(grid.iter().map(|g| g.0));
        let fade = 0.35;
        let gmax = grid.iter().map(|g| g.1.hypot(g.2)).fold(0.0, f64::max);
        let title = format!("(c) coarse-grained F = Σ_j f_ij, max |F| = {}", fmt_num(gmax));
        let mut chart = box_chart(&plot, s.side, &title)?;
        let h = s.side / m as f64;
        chart
            .draw_series(grid.iter().enumerate().map(|(c, g)| {
                let (ix, iy) = ((c % m) as f64, (c / m) as f64);
                Rectangle::new(
                    [(ix * h, iy * h), ((ix + 1.0) * h, (iy + 1.0) * h)],
                    VIRIDIS.faded(sp_range.norm(g.0), fade).filled(),
                )
            }))
            .or_text()?;
        for line in streamlines(&grid, m, s.side, 7) {
            chart
                .draw_series(std::iter::once(PathElement::new(line, RGBColor(255, 255, 255).mix(0.75).stroke_width(1))))
                .or_text()?;
        }
        let stride = 4;
        if gmax > 0.0 {
            let qscale = 0.9 * stride as f64 * h / gmax;
            for iy in (stride / 2..m).step_by(stride) {
                for ix in (stride / 2..m).step_by(stride) {
                    let g = grid[iy * m + ix];
                    let c = ((ix as f64 + 0.5) * h, (iy as f64 + 0.5) * h);
                    let v = (g.1 * qscale, g.2 * qscale);
                    let tail = (c.0 - 0.5 * v.0, c.1 - 0.5 * v.1);
                    for path in arrow_path(tail, v, 0.3) {
                        chart.draw_series(std::iter::once(PathElement::new(path, BLACK.stroke_width(2)))).or_text()?;
                    }
                }
            }
        }
        colour_bar(&key, VIRIDIS, fade, sp_range, "coarse-grained speed (length/time)")?;
        Ok(())
    }
}

/// The line of a pair force at `t` = ‖f_ij‖ / max ‖f‖: 1–4 px wide, opacity 0.06–0.7
/// (dense graphs stay readable: the strong forces stand out, the weak ones fade).
fn edge_style(colour: RGBColor, t: f64) -> ShapeStyle {
    colour.mix(0.06 + 0.64 * t).stroke_width((1.0 + 3.0 * t).round() as u32)
}

/// The key of panel (b): edge widths for three force magnitudes, node sizes for three
/// speeds.
fn draw_key<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, fmax: f64, colour: RGBColor, speed: Range) -> Draw
where
    DB::ErrorType: 'static,
{
    let text = |s: String, x: i32, y: i32| Text::new(s, (x, y), (FAMILY, 15).into_font());
    area.draw(&text("‖f_ij‖".into(), 10, 70)).or_text()?;
    for (k, t) in [1.0, 0.5, 0.1].into_iter().enumerate() {
        let y = 100 + 28 * k as i32;
        let style = edge_style(colour, t);
        area.draw(&PathElement::new(vec![(10, y), (50, y)], style)).or_text()?;
        area.draw(&text(fmt_num(t * fmax), 58, y - 8)).or_text()?;
    }
    area.draw(&text("speed".into(), 10, 210)).or_text()?;
    for (k, t) in [1.0f64, 0.5, 0.0].into_iter().enumerate() {
        let y = 245 + 30 * k as i32;
        let r = (2.0 + 6.0 * t).round() as i32;
        area.draw(&Circle::new((30, y), r, RGBColor(40, 40, 40).mix(0.85).filled())).or_text()?;
        area.draw(&text(fmt_num(speed.lo + t * (speed.hi - speed.lo)), 58, y - 8)).or_text()?;
    }
    Ok(())
}

struct Figure2b<'a> {
    s: &'a Snapshot,
    /// Ollivier–Ricci curvature per edge (same order as `s.edges`), if known.
    ricci: Option<Vec<f64>>,
    /// Betweenness per node, if known.
    betweenness: Option<Vec<f64>>,
}

impl Plot for Figure2b<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Draw
    where
        DB::ErrorType: 'static,
    {
        let s = self.s;
        root.fill(&WHITE).or_text()?;
        let root = root.titled(&format!("Interaction graph at step {}", s.step), (FAMILY, 26)).or_text()?;
        let (plot, keys) = root.split_horizontally(PANEL.0 + 60);
        let (key1, key2) = keys.split_horizontally(KEY_W);
        let mut degree = vec![0usize; s.n()];
        for &(i, j) in &s.edges {
            degree[i] += 1;
            degree[j] += 1;
        }
        let drange = Range::of(degree.iter().map(|&d| d as f64));
        let title = format!(
            "{} nodes, {} edges; node radius ∝ degree ({}–{})",
            s.n(),
            s.edges.len(),
            fmt_num(drange.lo.round()),
            fmt_num(drange.hi.round())
        );
        let mut chart = box_chart(&plot, s.side, &title)?;
        let ricci_range = self.ricci.as_ref().map(|r| Range::symmetric(r.iter().copied()));
        // Dense graphs (mean degree > 10) get thin lines; edges far from zero curvature are
        // opaque and drawn last, so the strongly curved ones stand out of the hairball.
        let width = if s.edges.len() > 5 * s.n() { 1 } else { 2 };
        let mut order: Vec<usize> = (0..s.edges.len()).collect();
        let strength = |e: usize| match (&self.ricci, ricci_range) {
            (Some(r), Some(range)) if r[e].is_finite() => (2.0 * range.norm(r[e]) - 1.0).abs(),
            _ => 0.5,
        };
        order.sort_by(|&a, &b| strength(a).total_cmp(&strength(b)));
        for e in order {
            let (i, j) = s.edges[e];
            let colour = match (&self.ricci, ricci_range) {
                (Some(r), Some(range)) => DIVERGING.at(range.norm(r[e])),
                _ => RGBColor(120, 120, 120),
            };
            let d = min_image(s.pos[i], s.pos[j], s.side);
            let style = colour.mix(0.25 + 0.7 * strength(e)).stroke_width(width);
            draw_pieces(&mut chart, s.pos[i], d, s.side, style)?;
        }
        let brange = self.betweenness.as_ref().map(|b| Range::of(b.iter().copied()));
        chart
            .draw_series((0..s.n()).map(|k| {
                let fill = match (&self.betweenness, brange) {
                    (Some(b), Some(r)) => VIRIDIS.at(r.norm(b[k])),
                    _ => RGBColor(60, 60, 60),
                };
                let r = (4.0 + 6.0 * drange.norm(degree[k] as f64)).round() as i32;
                EmptyElement::at(s.pos[k])
                    + Circle::new((0, 0), r, fill.filled())
                    + Circle::new((0, 0), r, BLACK.stroke_width(1))
            }))
            .or_text()?;
        if let Some(range) = ricci_range {
            colour_bar(&key1, DIVERGING, 0.0, range, "Ollivier–Ricci curvature κ")?;
        }
        if let Some(range) = brange {
            colour_bar(&key2, VIRIDIS, 0.0, range, "betweenness (normalised)")?;
        }
        Ok(())
    }
}

/// Builds the snapshot of `step` from the run's tables; `None` (with the reason) when a
/// table is missing.
fn snapshot(run: &RunData, step: u64) -> std::result::Result<Snapshot, String> {
    let scene = run.scene.as_ref().ok_or("no `scene.toml` in the run directory (the box size is unknown)")?;
    let p = run.particles.as_ref().ok_or("no `particles` table")?;
    let e = run.edges.as_ref().ok_or("no `edges` table (the graph stage did not run)")?;
    let rows: Vec<usize> = (0..p.step.len()).filter(|&r| p.step[r] == step).collect();
    let n = rows.iter().map(|&r| p.id[r] as usize + 1).max().unwrap_or(0);
    let mut pos = vec![(f64::NAN, f64::NAN); n];
    let mut theta = vec![0.0; n];
    let mut speed = vec![f64::NAN; n];
    for &r in &rows {
        let k = p.id[r] as usize;
        pos[k] = (p.x[r], p.y[r]);
        theta[k] = p.theta[r];
        speed[k] = p.vx[r].hypot(p.vy[r]);
    }
    if pos.iter().any(|q| !q.0.is_finite()) {
        return Err(format!("particle ids at step {step} are not exactly 0..{n}"));
    }
    let edges: Vec<(usize, usize)> =
        (0..e.step.len()).filter(|&r| e.step[r] == step).map(|r| (e.i[r] as usize, e.j[r] as usize)).collect();
    let in_range = |i: u32, j: u32| (i as usize) < n && (j as usize) < n;
    let predicted: Vec<(usize, usize, (f64, f64))> = run
        .pair_predictions
        .iter()
        .flat_map(|q| {
            (0..q.step.len())
                .filter(move |&r| q.step[r] == step && q.run[r] == PREDICTED_RUN && in_range(q.i[r], q.j[r]))
                .map(move |r| (q.i[r] as usize, q.j[r] as usize, (q.fx[r], q.fy[r])))
        })
        .collect();
    let (forces, force_source) = if !predicted.is_empty() {
        (predicted, "predicted, run pinn".to_string())
    } else {
        let q = run.pairs.as_ref().ok_or("neither `pair_predictions` (run pinn) nor `pairs` has forces")?;
        let f = (0..q.step.len())
            .filter(|&r| q.step[r] == step && in_range(q.i[r], q.j[r]))
            .map(|r| (q.i[r] as usize, q.j[r] as usize, (q.fx[r], q.fy[r])))
            .collect();
        (f, "ground truth".to_string())
    };
    if edges.iter().any(|&(i, j)| i >= n || j >= n) {
        return Err(format!("the `edges` table names a particle beyond 0..{n} at step {step}"));
    }
    Ok(Snapshot { side: scene.domain.side, step, pos, theta, speed, forces, edges, force_source })
}

/// Draws Figures 2a and 2b at the chosen step, or records why not.
pub(super) fn figure2(run: &RunData, options: &FigureOptions, set: &mut FigureSet) -> Result<()> {
    let steps = run.steps();
    let Some(step) = pick_step(&steps, options.step)? else {
        let why = "no `particles` table with recorded steps";
        set.omit("fig2a_snapshot", why);
        set.omit("fig2b_graph", why);
        return Ok(());
    };
    let s = match snapshot(run, step) {
        Ok(s) => s,
        Err(why) => {
            set.omit("fig2a_snapshot", why.clone());
            set.omit("fig2b_graph", why);
            return Ok(());
        }
    };
    set.step = Some(step);
    let caption = format!(
        "Step {step}, periodic box of side {}. (a) Orientation arrows e_i, length ∝ speed, colour = local polar \
         order |⟨e⟩| over each particle and its graph neighbours. (b) Pair forces f_ij ({}), line width and \
         opacity ∝ ‖f_ij‖, node size ∝ speed (speed = displacement over one step / dt, noise included). (c) Gaussian-kernel coarse-grained net pair force (width = mean \
         spacing {}), as arrows and white streamlines, over the coarse-grained particle speed.",
        fmt_num(s.side),
        s.force_source,
        fmt_num(s.side / (s.n().max(1) as f64).sqrt())
    );
    let width = 3 * (PANEL.0 + KEY_W);
    set.add(
        "fig2a_snapshot",
        "Figure 2a: the suspension at one step",
        caption,
        (width, PANEL.1 + 60),
        &Figure2a { s: &s },
    )?;

    let label = crate::stage::RUN_LABEL;
    let ricci = run.edge_metrics.as_ref().and_then(|m| {
        let map: HashMap<(usize, usize), f64> = (0..m.step.len())
            .filter(|&r| m.step[r] == step && m.run[r] == label)
            .map(|r| ((m.i[r] as usize, m.j[r] as usize), m.ricci[r]))
            .collect();
        let v: Vec<f64> = s.edges.iter().map(|e| map.get(e).copied().unwrap_or(f64::NAN)).collect();
        v.iter().any(|x| x.is_finite()).then_some(v)
    });
    let betweenness = run.node_metrics.as_ref().and_then(|m| {
        let mut v = vec![f64::NAN; s.n()];
        for r in (0..m.step.len()).filter(|&r| m.step[r] == step && m.run[r] == label) {
            if let Some(x) = v.get_mut(m.id[r] as usize) {
                *x = m.betweenness[r];
            }
        }
        v.iter().any(|x| x.is_finite()).then_some(v)
    });
    let mut caption =
        format!("Step {step}: every neighbour pair within the cutoff ({} edges); node radius ∝ degree.", s.edges.len());
    caption += match (&ricci, &betweenness) {
        (Some(_), Some(_)) => {
            " Edge colour: Ollivier–Ricci curvature (opacity ∝ |κ|); node colour: betweenness (run ground_truth)."
        }
        (Some(_), None) => " Edge colour: Ollivier–Ricci curvature (run ground_truth); no node_metrics for this step.",
        (None, Some(_)) => " Node colour: betweenness (run ground_truth); no edge_metrics for this step.",
        (None, None) => " No node_metrics or edge_metrics for this step: uncoloured.",
    };
    let fig = Figure2b { s: &s, ricci, betweenness };
    set.add("fig2b_graph", "Figure 2b: the interaction graph", caption, (PANEL.0 + 60 + 2 * KEY_W, PANEL.1 + 120), &fig)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn snap(pos: Vec<(f64, f64)>, forces: Vec<(usize, usize, (f64, f64))>) -> Snapshot {
        let n = pos.len();
        Snapshot {
            side: 10.0,
            step: 0,
            pos,
            theta: vec![0.0; n],
            speed: vec![1.0; n],
            forces,
            edges: vec![],
            force_source: "test".into(),
        }
    }

    #[test]
    fn coarse_graining_sees_across_the_wall() {
        // 100 particles in a box of side 10 (kernel width 1): one with a net force just
        // left of the right wall, its partner and the rest far away. The cell just right
        // of the left wall, at the same height, must feel it through the boundary.
        let mut pos = vec![(9.9, 5.0), (5.0, 0.0)];
        pos.extend((2..100).map(|_| (5.0, 1.0)));
        let s = snap(pos, vec![(0, 1, (1.0, 0.0))]);
        let g = coarse_grain(&s, 10);
        let (_, fx, fy) = g[5 * 10];
        assert!((fx - 1.0).abs() < 1e-12 && fy.abs() < 1e-12, "{fx} {fy}");
        // A cell beyond every kernel's reach is zero.
        assert_eq!(g[5 * 10 + 5], (0.0, 0.0, 0.0));
    }

    #[test]
    fn a_uniform_field_gives_straight_streamlines() {
        let m = 8;
        let grid = vec![(1.0, 1.0, 0.0); m * m];
        let lines = streamlines(&grid, m, 10.0, 2);
        assert!(!lines.is_empty());
        for l in &lines {
            assert!(l.windows(2).all(|w| (w[0].1 - w[1].1).abs() < 1e-9), "horizontal");
        }
    }

    #[test]
    fn local_order_is_one_for_aligned_neighbours() {
        let mut s = snap(vec![(1.0, 1.0), (2.0, 1.0)], vec![]);
        s.edges = vec![(0, 1)];
        assert!(s.local_order().iter().all(|&o| (o - 1.0).abs() < 1e-12));
        s.theta[1] = std::f64::consts::PI;
        assert!(s.local_order().iter().all(|&o| o.abs() < 1e-12));
    }
}
