//! Periodic neighbour search with kiddo's k-d tree and explicit periodic images.
//!
//! The tree holds every particle plus an image r + (s_x L, s_y L), s ∈ {−1, 0, 1}², of
//! each particle lying within r_c of an edge or corner of the box (the approach of
//! SciPy's cKDTree with `boxsize`, done once at build instead of per query). Since
//! r_c < L/2, at most one image of j lies within r_c of i, so one radius query per
//! particle finds each neighbour exactly once. kiddo's own periodic query mode
//! allocates per query; with images, every query is a plain Cartesian radius query that
//! reuses one scratch stack and visits results without collecting them.
//!
//! The query radius is padded by a few ulps of L and every candidate is re-tested with
//! [`Periodic`]'s exact minimum image and the criterion r² < r_c², so the result equals
//! the brute force bit for bit. Output: sorted by (i, j).

use kiddo::{ImmutableKdTree, SquaredEuclidean};
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::pairs::{Pair, PairList, Segment};
use crate::periodic::Periodic;

/// A k-d tree over the particles and their periodic images.
#[derive(Debug)]
pub(crate) struct KdSearch {
    periodic: Periodic,
    cutoff2: f64,
    /// Squared query radius, padded above the cutoff (see the module docs).
    radius2: f64,
    /// Width of the band next to each edge whose particles get images.
    band: f64,
    points: Vec<[f64; 2]>,
    origin: Vec<u32>,
    tree: Option<ImmutableKdTree<f64, 2>>,
}

impl KdSearch {
    pub(crate) fn new(periodic: Periodic, cutoff: f64, capacity: usize) -> Self {
        let pad = 64.0 * f64::EPSILON * (periodic.side() + cutoff);
        let band = cutoff + pad;
        Self {
            periodic,
            cutoff2: cutoff * cutoff,
            radius2: band * band,
            band,
            points: Vec::with_capacity(capacity + capacity / 4),
            origin: Vec::with_capacity(capacity + capacity / 4),
            tree: None,
        }
    }

    /// Bytes allocated outside the tree (points and image map).
    pub(crate) fn allocated_bytes(&self) -> usize {
        self.points.capacity() * 16 + self.origin.capacity() * 4
    }

    /// Builds the tree over wrapped positions `x`, `y` and their images.
    pub(crate) fn build(&mut self, x: &[f64], y: &[f64], parallel: bool) -> Result<()> {
        let side = self.periodic.side();
        self.points.clear();
        self.origin.clear();
        for (i, (&xi, &yi)) in x.iter().zip(y).enumerate() {
            self.points.push([xi, yi]);
            self.origin.push(i as u32);
        }
        for (i, (&xi, &yi)) in x.iter().zip(y).enumerate() {
            let sx: &[f64] = shifts(xi, side, self.band);
            let sy: &[f64] = shifts(yi, side, self.band);
            for &ox in sx {
                for &oy in sy {
                    if ox != 0.0 || oy != 0.0 {
                        self.points.push([xi + ox * side, yi + oy * side]);
                        self.origin.push(i as u32);
                    }
                }
            }
        }
        self.tree = None;
        if self.points.is_empty() {
            return Ok(());
        }
        let built = if parallel {
            ImmutableKdTree::new_from_slice_parallel(&self.points)
        } else {
            ImmutableKdTree::new_from_slice(&self.points)
        };
        self.tree = Some(built.map_err(|e| Error::KdTree { message: format!("{e:?}") })?);
        Ok(())
    }

    /// Fills `out` with every pair closer than the cutoff, sorted by (i, j).
    pub(crate) fn collect(&self, x: &[f64], y: &[f64], out: &mut PairList, parallel: bool) {
        let count = x.len();
        let chunks = if parallel { (rayon::current_num_threads() * 4).min(count.max(1)) } else { 1 };
        let segments = out.reset(chunks);
        let Some(tree) = &self.tree else { return };
        if chunks == 1 {
            self.scan(tree, x, y, 0..count, &mut segments[0]);
        } else {
            segments.par_iter_mut().enumerate().for_each(|(k, seg)| {
                self.scan(tree, x, y, (k * count / chunks)..((k + 1) * count / chunks), seg);
            });
        }
    }

    fn scan(
        &self,
        tree: &ImmutableKdTree<f64, 2>,
        x: &[f64],
        y: &[f64],
        rows: std::ops::Range<usize>,
        seg: &mut Segment,
    ) {
        let mut scratch = tree.create_scratch::<SquaredEuclidean<f64>>();
        for i in rows {
            let first = seg.as_slice().len();
            let (xi, yi) = (x[i], y[i]);
            tree.query(&[xi, yi])
                .within::<SquaredEuclidean<f64>>(self.radius2)
                .unsorted()
                .without_distances()
                .with_scratch(&mut scratch)
                .visit(|hit| {
                    let j = self.origin[hit.item as usize];
                    if j as usize > i {
                        let dx = self.periodic.min_image_near(xi - x[j as usize]);
                        let dy = self.periodic.min_image_near(yi - y[j as usize]);
                        let r2 = dx * dx + dy * dy;
                        if r2 < self.cutoff2 {
                            seg.push(Pair { i: i as u32, j, dx, dy, r2 });
                        }
                    }
                });
            // Tree order within one i is arbitrary but fixed; sort the few neighbours
            // of i so the output is sorted by (i, j).
            seg.as_mut_slice()[first..].sort_unstable_by_key(|p| p.j);
        }
    }
}

/// The image shifts of one coordinate in [0, L): 0, plus +L near 0 or −L near L.
#[inline]
fn shifts(v: f64, side: f64, band: f64) -> &'static [f64] {
    // The images are pushed as v ± L; which sign is needed depends only on the edge.
    if v < band {
        if v >= side - band { &SHIFT_BOTH } else { &SHIFT_UP }
    } else if v >= side - band {
        &SHIFT_DOWN
    } else {
        &SHIFT_NONE
    }
}

static SHIFT_NONE: [f64; 1] = [0.0];
static SHIFT_UP: [f64; 2] = [0.0, 1.0];
static SHIFT_DOWN: [f64; 2] = [0.0, -1.0];
static SHIFT_BOTH: [f64; 3] = [0.0, 1.0, -1.0];
