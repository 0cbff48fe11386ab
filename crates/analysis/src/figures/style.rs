//! Drawing helpers shared by every figure: the embedded font, colour maps, colour bars,
//! arrows, segment clipping and the atomic PNG + SVG writer.
//!
//! Text uses DejaVu Sans, a proportional sans (Bitstream Vera licence), the file the lbm
//! crate ships in `crates/lbm/assets/`, embedded so a figure renders the same on every
//! machine.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::{Error, Result};

const FONT: &[u8] = include_bytes!("../../../lbm/assets/DejaVuSans.ttf");
/// Font family name every figure uses (registered to the embedded font).
pub const FAMILY: &str = "sans-serif";

/// Result of a drawing routine: plotters' errors as text.
pub type Draw = std::result::Result<(), String>;

/// Turns plotters' drawing errors into text.
pub trait OrText<T> {
    /// The error as its message.
    fn or_text(self) -> std::result::Result<T, String>;
}

impl<T, E: std::error::Error + Send + Sync> OrText<T> for std::result::Result<T, DrawingAreaErrorKind<E>> {
    fn or_text(self) -> std::result::Result<T, String> {
        self.map_err(|e| e.to_string())
    }
}

fn register() -> std::result::Result<(), String> {
    static ONCE: std::sync::OnceLock<std::result::Result<(), String>> = std::sync::OnceLock::new();
    ONCE.get_or_init(|| {
        plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).map_err(|_| "invalid embedded font".to_string())
    })
    .clone()
}

/// A figure that can draw itself on any plotters backend.
pub trait Plot {
    /// Draws the whole figure on `root` (already sized).
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Draw
    where
        DB::ErrorType: 'static;
}

/// Writes `<dir>/<stem>.png` and `<dir>/<stem>.svg` of `size` pixels, each drawn under a
/// temporary name and renamed, so an interrupted run never leaves a half-drawn figure.
pub fn save(plot: &impl Plot, dir: &Path, stem: &str, size: (u32, u32)) -> Result<(PathBuf, PathBuf)> {
    let png = dir.join(format!("{stem}.png"));
    let svg = dir.join(format!("{stem}.svg"));
    let fail = |p: &Path, m: String| Error::Output { path: p.to_path_buf(), message: m };
    register().map_err(|m| fail(&png, m))?;
    std::fs::create_dir_all(dir).map_err(|e| fail(dir, e.to_string()))?;
    let (png_tmp, svg_tmp) = (dir.join(format!(".{stem}.tmp.png")), dir.join(format!(".{stem}.tmp.svg")));
    {
        let root = BitMapBackend::new(&png_tmp, size).into_drawing_area();
        root.fill(&WHITE).or_text().map_err(|m| fail(&png, m))?;
        plot.draw(&root.margin(10, 4, 4, 4)).map_err(|m| fail(&png, m))?;
        root.present().or_text().map_err(|m| fail(&png, m))?;
    }
    {
        let root = SVGBackend::new(&svg_tmp, size).into_drawing_area();
        root.fill(&WHITE).or_text().map_err(|m| fail(&svg, m))?;
        plot.draw(&root.margin(10, 4, 4, 4)).map_err(|m| fail(&svg, m))?;
        root.present().or_text().map_err(|m| fail(&svg, m))?;
    }
    for (tmp, dest) in [(&png_tmp, &png), (&svg_tmp, &svg)] {
        std::fs::rename(tmp, dest).map_err(|e| fail(dest, e.to_string()))?;
    }
    Ok((png, svg))
}

/// A colour map: piecewise-linear between anchor colours at evenly spaced positions.
#[derive(Debug, Clone, Copy)]
pub struct ColourMap(&'static [(u8, u8, u8)]);

/// Perceptually uniform sequential map (anchors read off matplotlib's viridis).
pub const VIRIDIS: ColourMap = ColourMap(&[
    (68, 1, 84),
    (71, 44, 122),
    (59, 82, 139),
    (44, 113, 142),
    (33, 145, 140),
    (39, 173, 129),
    (92, 200, 99),
    (170, 220, 50),
    (253, 231, 37),
]);

/// Diverging blue–white–red map for signed quantities (curvature).
pub const DIVERGING: ColourMap =
    ColourMap(&[(33, 102, 172), (103, 169, 207), (247, 247, 247), (239, 138, 98), (178, 24, 43)]);

impl ColourMap {
    /// The colour at `t` in [0, 1] (clamped; NaN maps to grey).
    pub fn at(&self, t: f64) -> RGBColor {
        if t.is_nan() {
            return RGBColor(160, 160, 160);
        }
        let a = self.0;
        let x = t.clamp(0.0, 1.0) * (a.len() - 1) as f64;
        let k = (x.floor() as usize).min(a.len() - 2);
        let f = x - k as f64;
        let mix = |p: u8, q: u8| (p as f64 + f * (q as f64 - p as f64)).round() as u8;
        RGBColor(mix(a[k].0, a[k + 1].0), mix(a[k].1, a[k + 1].1), mix(a[k].2, a[k + 1].2))
    }

    /// The colour at `t`, blended towards white by `fade` (0 = full colour), for
    /// backgrounds that dark marks are drawn on.
    pub fn faded(&self, t: f64, fade: f64) -> RGBColor {
        let c = self.at(t);
        let m = |v: u8| (v as f64 + fade * (255.0 - v as f64)).round() as u8;
        RGBColor(m(c.0), m(c.1), m(c.2))
    }
}

/// A value range for a colour map; degenerate ranges are widened so `norm` stays finite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl Range {
    /// The range of the finite values (`[0, 1]` if there are none), widened if flat.
    pub fn of(values: impl IntoIterator<Item = f64>) -> Self {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for v in values.into_iter().filter(|v| v.is_finite()) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
        if !lo.is_finite() {
            return Self { lo: 0.0, hi: 1.0 };
        }
        Self::new(lo, hi)
    }

    /// `[lo, hi]`, widened by 1e-9 (relative) each way when flat.
    pub fn new(lo: f64, hi: f64) -> Self {
        if hi > lo {
            Self { lo, hi }
        } else {
            let pad = 1e-9 * lo.abs().max(1.0);
            Self { lo: lo - pad, hi: hi + pad }
        }
    }

    /// Symmetric about zero: `[-m, m]` with m the largest |value|.
    pub fn symmetric(values: impl IntoIterator<Item = f64>) -> Self {
        let r = Self::of(values);
        let m = r.lo.abs().max(r.hi.abs());
        Self::new(-m, m)
    }

    /// Position of `v` in the range, in [0, 1] (clamped).
    pub fn norm(&self, v: f64) -> f64 {
        ((v - self.lo) / (self.hi - self.lo)).clamp(0.0, 1.0)
    }

    /// The range padded by `frac` of its width on both sides (for axes).
    pub fn padded(&self, frac: f64) -> std::ops::Range<f64> {
        let w = self.hi - self.lo;
        (self.lo - frac * w)..(self.hi + frac * w)
    }
}

/// Draws a vertical colour bar for `map` over `range` into `area`, with its ticks and
/// `label` on the right of the bar (so a bar's label never sits beside another bar).
/// `fade` is the same blend towards white the plot used.
pub fn colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    map: ColourMap,
    fade: f64,
    range: Range,
    label: &str,
) -> Draw
where
    DB::ErrorType: 'static,
{
    let mut chart = ChartBuilder::on(area)
        .margin_top(30)
        .margin_bottom(60)
        .margin_left(4)
        .margin_right(8)
        .right_y_label_area_size(82)
        .build_cartesian_2d(0.0..1.0, range.lo..range.hi)
        .or_text()?
        .set_secondary_coord(0.0..1.0, range.lo..range.hi);
    chart
        .configure_secondary_axes()
        .y_labels(6)
        .y_label_formatter(&|v| fmt_num(*v))
        .y_desc(label)
        .label_style((FAMILY, 15))
        .axis_desc_style((FAMILY, 16))
        .draw()
        .or_text()?;
    let n = 100;
    chart
        .draw_series((0..n).map(|k| {
            let (a, b) = (k as f64 / n as f64, (k + 1) as f64 / n as f64);
            let (ya, yb) = (range.lo + a * (range.hi - range.lo), range.lo + b * (range.hi - range.lo));
            Rectangle::new([(0.0, ya), (1.0, yb)], map.faded(0.5 * (a + b), fade).filled())
        }))
        .or_text()?;
    Ok(())
}

/// A compact number for tick labels and tables: 3 significant digits, scientific
/// notation outside [1e-3, 1e4).
pub fn fmt_num(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    if !v.is_finite() {
        return "–".into();
    }
    let a = v.abs();
    if !(1e-3..1e4).contains(&a) {
        return format!("{v:.2e}");
    }
    let digits = (2 - a.log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s }
}

/// Clips the segment `a`–`b` to the box `[0, side]²` (Liang–Barsky); `None` if it lies
/// outside.
pub fn clip(a: (f64, f64), b: (f64, f64), side: f64) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [(-dx, a.0), (dx, side - a.0), (-dy, a.1), (dy, side - a.1)] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    (t0 <= t1).then_some(((a.0 + t0 * dx, a.1 + t0 * dy), (a.0 + t1 * dx, a.1 + t1 * dy)))
}

/// The pieces of the periodic segment from `a` along the minimum-image vector `d`,
/// clipped to the box: one piece when it stays inside, two when it crosses a wall
/// (the part leaving `a` and the part arriving at the other end's true position).
pub fn periodic_segment(a: (f64, f64), d: (f64, f64), side: f64) -> Vec<((f64, f64), (f64, f64))> {
    let b = (a.0 + d.0, a.1 + d.1);
    let inside = |p: (f64, f64)| (0.0..=side).contains(&p.0) && (0.0..=side).contains(&p.1);
    if inside(b) {
        return vec![(a, b)];
    }
    let wrap = |v: f64| v.rem_euclid(side);
    let b_true = (wrap(b.0), wrap(b.1));
    let a_image = (b_true.0 - d.0, b_true.1 - d.1);
    clip(a, b, side).into_iter().chain(clip(a_image, b_true, side)).collect()
}

/// An arrow from `tail` along `v` (data units) with a head of `head` × its length.
pub fn arrow_path(tail: (f64, f64), v: (f64, f64), head: f64) -> [Vec<(f64, f64)>; 2] {
    let tip = (tail.0 + v.0, tail.1 + v.1);
    // Barbs at ±26° from the shaft.
    let (c, s) = (0.45f64.cos(), 0.45f64.sin());
    let back = (-v.0 * head, -v.1 * head);
    let rot = |x: f64, y: f64, sign: f64| (x * c - sign * y * s, sign * x * s + y * c);
    let l = rot(back.0, back.1, 1.0);
    let r = rot(back.0, back.1, -1.0);
    [vec![tail, tip], vec![(tip.0 + l.0, tip.1 + l.1), tip, (tip.0 + r.0, tip.1 + r.1)]]
}

/// Minimum-image difference `b - a` in a periodic box of `side`.
pub fn min_image(a: (f64, f64), b: (f64, f64), side: f64) -> (f64, f64) {
    let w = |d: f64| d - side * (d / side).round();
    (w(b.0 - a.0), w(b.1 - a.1))
}

/// An italic-free text style of `size` px in the figure font.
pub fn font(size: u32) -> TextStyle<'static> {
    (FAMILY, size).into_font().into()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viridis_ends_and_clamping() {
        assert_eq!(VIRIDIS.at(0.0), RGBColor(68, 1, 84));
        assert_eq!(VIRIDIS.at(1.0), RGBColor(253, 231, 37));
        assert_eq!(VIRIDIS.at(2.0), VIRIDIS.at(1.0));
        assert_eq!(VIRIDIS.faded(1.0, 1.0), RGBColor(255, 255, 255));
    }

    #[test]
    fn clipping_a_segment_that_leaves_the_box() {
        let ((x0, y0), (x1, y1)) = clip((9.0, 5.0), (11.0, 5.0), 10.0).unwrap();
        assert_eq!((x0, y0, x1, y1), (9.0, 5.0, 10.0, 5.0));
        assert!(clip((11.0, 5.0), (12.0, 5.0), 10.0).is_none());
    }

    #[test]
    fn a_segment_across_the_wall_is_drawn_in_two_pieces() {
        // From x = 9.5 to the neighbour at x = 0.5 (minimum image +1).
        let pieces = periodic_segment((9.5, 5.0), (1.0, 0.0), 10.0);
        assert_eq!(pieces.len(), 2);
        assert_eq!(pieces[0], ((9.5, 5.0), (10.0, 5.0)));
        assert_eq!(pieces[1], ((0.0, 5.0), (0.5, 5.0)));
        assert_eq!(min_image((9.5, 5.0), (0.5, 5.0), 10.0), (1.0, 0.0));
    }

    #[test]
    fn compact_numbers() {
        assert_eq!(fmt_num(0.123456), "0.123");
        assert_eq!(fmt_num(12.0), "12");
        assert_eq!(fmt_num(1.5e-5), "1.50e-5");
        assert_eq!(fmt_num(-2.5), "-2.5");
    }
}
