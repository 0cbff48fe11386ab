//! The O(N²) reference: every pair i < j, tested with the same displacement and the
//! same criterion (r² < r_c²) as the fast searches. Output sorted by (i, j).

use crate::pairs::{Pair, PairList};
use crate::periodic::Periodic;

/// Fills `out` with every pair i < j of wrapped positions closer than `cutoff`.
pub(crate) fn collect(periodic: &Periodic, cutoff: f64, x: &[f64], y: &[f64], out: &mut PairList) {
    let cutoff2 = cutoff * cutoff;
    let seg = &mut out.reset(1)[0];
    for i in 0..x.len() {
        for j in i + 1..x.len() {
            let dx = periodic.min_image_near(x[i] - x[j]);
            let dy = periodic.min_image_near(y[i] - y[j]);
            let r2 = dx * dx + dy * dy;
            if r2 < cutoff2 {
                seg.push(Pair { i: i as u32, j: j as u32, dx, dy, r2 });
            }
        }
    }
}
