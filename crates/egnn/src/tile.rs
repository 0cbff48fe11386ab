//! Spatial tiles: a batch of snapshots whose graph exceeds `learning.max_edges_per_batch`
//! directed edges is trained tile by tile, so the memory of one step follows that limit
//! rather than the number of particles.
//!
//! The periodic square box of side L is cut into t × t cells of side c = L/t. A tile holds
//! the particles whose periodic (minimum-image, per axis) distance to its cell is at most
//! the halo h = `force.cutoff` × `learning.layers`, and every pair among them, with the
//! snapshot's stored minimum-image r_ij (the network sees only r_ij and θ). Every edge is
//! shorter than the cutoff, so `layers` rounds of message passing reach at most h from a
//! particle of the cell: the outputs on the cell's particles (its *interior*) and on the
//! pairs whose first particle i (i < j) lies in the cell equal the untiled ones. Every
//! particle and every pair is interior to exactly one tile.
//!
//! The loss of a tile is taken on its interior rows and divided by the untiled batch's
//! element counts ([`crate::data::Interior`], [`crate::train::interior_data_loss`]), so the
//! tiles' losses sum to the untiled loss and their summed gradients equal the untiled
//! gradients up to summation order. [`plan`] picks t: the smallest number of tiles per
//! side whose largest tile (summed over the batch's snapshots, halo included) fits the
//! limit, estimated from the mean density and then counted. A layout whose cell plus two
//! halos exceeds L (a particle would reach itself across the box) is refused.

use burn::prelude::*;
use serde::{Deserialize, Serialize};

use crate::data::{GraphBatch, Interior, Scaling, Snapshot};
use crate::error::{Error, Result};

/// Most tiles per side [`plan`] tries (one `u64` bit mask per axis and particle).
pub const MAX_TILES_PER_SIDE: usize = 64;

/// What tiling needs from the scene: the edge limit, the box side and the neighbour cutoff
/// (the halo is the cutoff times the number of message-passing layers).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Tiling {
    /// `learning.max_edges_per_batch`: most directed edges one training step builds its
    /// graph over.
    pub max_edges_per_batch: usize,
    /// `box.side`: side L of the periodic square box.
    #[serde(with = "crate::data::exact")]
    pub side: f64,
    /// `force.cutoff`: every edge of the graph is shorter.
    #[serde(with = "crate::data::exact")]
    pub cutoff: f64,
}

impl Tiling {
    /// The tiling of a scene: `learning.max_edges_per_batch`, `box.side`, `force.cutoff`.
    pub fn of(scene: &shared::Scene) -> Self {
        Self {
            max_edges_per_batch: scene.learning.max_edges_per_batch,
            side: scene.domain.side,
            cutoff: scene.force.cutoff,
        }
    }

    /// The halo of a network with `layers` message-passing layers: cutoff × layers.
    pub fn halo(&self, layers: usize) -> f64 {
        self.cutoff * layers as f64
    }
}

/// One tile of a snapshot (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Tile {
    /// The particles of the tile, re-indexed 0..n in increasing original id, their pairs
    /// (still i < j, in the snapshot's order) and every label carried over.
    pub snapshot: Snapshot,
    /// Per tile particle: whether it lies in the tile's cell.
    pub interior_nodes: Vec<bool>,
    /// Per tile pair: whether its first particle lies in the cell.
    pub interior_pairs: Vec<bool>,
    /// Per tile particle: its id in the snapshot.
    pub ids: Vec<u32>,
    /// Per tile pair: its index in the snapshot's pairs.
    pub pair_ids: Vec<u32>,
}

/// t × t cells of a periodic box with a halo.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layout {
    /// Tiles per side t.
    pub per_side: usize,
    /// Box side L.
    pub side: f64,
    /// Halo width h.
    pub halo: f64,
}

/// Per-particle cell memberships of one snapshot under a [`Layout`].
#[derive(Debug, Clone)]
struct Masks {
    /// Bit a: within the halo of column a of cells.
    x: Vec<u64>,
    /// Bit b: within the halo of row b.
    y: Vec<u64>,
    /// The tile (a + t·b) whose cell holds the particle.
    interior: Vec<u32>,
}

impl Layout {
    /// Side of a cell, L/t.
    pub fn cell(&self) -> f64 {
        self.side / self.per_side as f64
    }

    /// Number of tiles t².
    pub fn tiles(&self) -> usize {
        self.per_side * self.per_side
    }

    /// Whether a cell plus two halos fits in the box (else a tile would wrap onto itself).
    pub fn fits_box(&self) -> bool {
        self.cell() + 2.0 * self.halo <= self.side
    }

    /// The cells along one axis within the halo of coordinate `x`, as a bit mask, and the
    /// cell that holds `x`.
    fn axis(&self, x: f64) -> (u64, usize) {
        let (l, c, t) = (self.side, self.cell(), self.per_side);
        let x = x.rem_euclid(l);
        let own = ((x / c) as usize).min(t - 1);
        let mut mask = 1u64 << own;
        for a in 0..t {
            let u = (x - a as f64 * c).rem_euclid(l);
            let d = if u <= c { 0.0 } else { (u - c).min(l - u) };
            if d <= self.halo {
                mask |= 1 << a;
            }
        }
        (mask, own)
    }

    fn masks(&self, snapshot: &Snapshot) -> Masks {
        let n = snapshot.num_particles();
        let (mut x, mut y, mut interior) = (Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n));
        for p in &snapshot.positions {
            let (mx, a) = self.axis(p[0]);
            let (my, b) = self.axis(p[1]);
            x.push(mx);
            y.push(my);
            interior.push((a + self.per_side * b) as u32);
        }
        Masks { x, y, interior }
    }

    /// Directed edges of each tile (index a + t·b), summed over `snapshots`.
    pub fn directed_edges(&self, snapshots: &[&Snapshot]) -> Vec<usize> {
        let t = self.per_side;
        let mut counts = vec![0usize; t * t];
        for s in snapshots {
            let m = self.masks(s);
            for &[i, j] in &s.pairs {
                let (i, j) = (i as usize, j as usize);
                let (mx, my) = (m.x[i] & m.x[j], m.y[i] & m.y[j]);
                let mut bx = mx;
                while bx != 0 {
                    let a = bx.trailing_zeros() as usize;
                    bx &= bx - 1;
                    let mut by = my;
                    while by != 0 {
                        let b = by.trailing_zeros() as usize;
                        by &= by - 1;
                        counts[a + t * b] += 2;
                    }
                }
            }
        }
        counts
    }

    /// The tiles of `snapshot`, in tile order (a + t·b, a the column).
    pub fn cut(&self, snapshot: &Snapshot) -> Vec<Tile> {
        let m = self.masks(snapshot);
        (0..self.tiles()).map(|k| self.tile_with(snapshot, &m, k)).collect()
    }

    /// Tile `index` (a + t·b) of `snapshot`.
    pub fn tile(&self, snapshot: &Snapshot, index: usize) -> Tile {
        self.tile_with(snapshot, &self.masks(snapshot), index)
    }

    fn tile_with(&self, s: &Snapshot, m: &Masks, index: usize) -> Tile {
        let t = self.per_side;
        let (a, b) = (index % t, index / t);
        let n = s.num_particles();
        let mut local = vec![u32::MAX; n];
        let mut ids = Vec::new();
        for p in 0..n {
            if m.x[p] >> a & 1 == 1 && m.y[p] >> b & 1 == 1 {
                local[p] = ids.len() as u32;
                ids.push(p as u32);
            }
        }
        let mut pair_ids = Vec::new();
        let mut pairs = Vec::new();
        let mut r_ij = Vec::new();
        for (k, (&[i, j], &d)) in s.pairs.iter().zip(&s.r_ij).enumerate() {
            let (li, lj) = (local[i as usize], local[j as usize]);
            if li != u32::MAX && lj != u32::MAX {
                pair_ids.push(k as u32);
                pairs.push([li, lj]);
                r_ij.push(d);
            }
        }
        let nodes = |v: &Option<Vec<[f64; 2]>>| v.as_ref().map(|v| ids.iter().map(|&p| v[p as usize]).collect());
        let snapshot = Snapshot {
            step: s.step,
            positions: ids.iter().map(|&p| s.positions[p as usize]).collect(),
            theta: ids.iter().map(|&p| s.theta[p as usize]).collect(),
            pairs,
            r_ij,
            pair_force: s.pair_force.as_ref().map(|f| pair_ids.iter().map(|&k| f[k as usize]).collect()),
            force: nodes(&s.force),
            velocity: nodes(&s.velocity),
            drift: nodes(&s.drift),
            fluid_velocity: nodes(&s.fluid_velocity),
            stress: nodes(&s.stress),
        };
        let inside = |p: u32| m.interior[p as usize] as usize == index;
        Tile {
            interior_nodes: ids.iter().map(|&p| inside(p)).collect(),
            interior_pairs: pair_ids.iter().map(|&k| inside(s.pairs[k as usize][0])).collect(),
            snapshot,
            ids,
            pair_ids,
        }
    }

    /// The tiles of a batch, one step's graph each: for every tile index with at least
    /// one interior particle, that tile of each of `snapshots` (in batch order).
    pub fn batch_tiles<'a>(&'a self, snapshots: &'a [&'a Snapshot]) -> impl Iterator<Item = Vec<Tile>> + 'a {
        let masks: Vec<Masks> = snapshots.iter().map(|s| self.masks(s)).collect();
        (0..self.tiles()).filter_map(move |k| {
            let tiles: Vec<Tile> = snapshots.iter().zip(&masks).map(|(s, m)| self.tile_with(s, m, k)).collect();
            tiles.iter().any(|t| t.interior_nodes.contains(&true)).then_some(tiles)
        })
    }

    /// The graph batches of [`Self::batch_tiles`], each with its [`Interior`].
    pub fn graph_batches<'a>(
        &'a self,
        snapshots: &'a [&'a Snapshot],
        scaling: &'a Scaling,
        device: &'a Device,
    ) -> impl Iterator<Item = GraphBatch> + 'a {
        let whole = batch_sizes(snapshots);
        self.batch_tiles(snapshots).map(move |tiles| {
            let refs: Vec<&Snapshot> = tiles.iter().map(|t| &t.snapshot).collect();
            GraphBatch::new(&refs, scaling, device).with_interior(interior(&tiles, whole, device))
        })
    }
}

/// Nodes and pairs of a batch of snapshots (N, P).
pub fn batch_sizes(snapshots: &[&Snapshot]) -> (usize, usize) {
    (snapshots.iter().map(|s| s.num_particles()).sum(), snapshots.iter().map(|s| s.pairs.len()).sum())
}

/// The interior rows of a batch built from `tiles` (one per snapshot, in batch order) and
/// `whole`, the (N, P) of the untiled batch its loss is normalised by.
pub fn interior(tiles: &[Tile], whole: (usize, usize), device: &Device) -> Interior {
    let (mut nodes, mut pairs) = (Vec::new(), Vec::new());
    let (mut n0, mut k0) = (0i64, 0i64);
    for t in tiles {
        nodes.extend(t.interior_nodes.iter().enumerate().filter(|x| *x.1).map(|(i, _)| n0 + i as i64));
        pairs.extend(t.interior_pairs.iter().enumerate().filter(|x| *x.1).map(|(k, _)| k0 + k as i64));
        n0 += t.interior_nodes.len() as i64;
        k0 += t.interior_pairs.len() as i64;
    }
    let (num_nodes, num_pairs) = (nodes.len(), pairs.len());
    let index = |v: Vec<i64>| {
        let len = v.len();
        Tensor::<1, Int>::from_data(TensorData::new(v, [len]), device)
    };
    Interior {
        nodes: index(nodes),
        pairs: index(pairs),
        num_nodes,
        num_pairs,
        batch_nodes: whole.0,
        batch_pairs: whole.1,
    }
}

/// The layout a batch of `snapshots` trains in under `tiling` with a `layers`-layer
/// network: `None` when its directed edges fit the limit (no tiling), else the smallest
/// number of tiles per side whose largest tile fits, first estimated from the mean
/// density and then counted. Refused (an error naming `learning.max_edges_per_batch`)
/// when a fitting layout's cell plus two halos would exceed the box side, when no layout
/// up to [`MAX_TILES_PER_SIDE`] fits, or when an edge is not shorter than the cutoff
/// (the halo would not cover the network's reach).
pub fn plan(snapshots: &[&Snapshot], tiling: Option<&Tiling>, layers: usize) -> Result<Option<Layout>> {
    let Some(tiling) = tiling else { return Ok(None) };
    let limit = tiling.max_edges_per_batch;
    let total: usize = snapshots.iter().map(|s| 2 * s.pairs.len()).sum();
    if total <= limit {
        return Ok(None);
    }
    let key = "learning.max_edges_per_batch";
    let (side, halo) = (tiling.side, tiling.halo(layers));
    let c2 = tiling.cutoff * tiling.cutoff;
    for s in snapshots {
        if let Some((k, d)) = s.r_ij.iter().enumerate().find(|(_, d)| d[0] * d[0] + d[1] * d[1] >= c2) {
            let [i, j] = s.pairs[k];
            return Err(Error::config(
                "force.cutoff",
                tiling.cutoff,
                format!(
                    "pair ({i}, {j}) of step {} is {} apart; tiles (learning.max_edges_per_batch = {limit}) need every \
                     edge shorter than the cutoff",
                    s.step,
                    d[0].hypot(d[1])
                ),
            ));
        }
    }
    let untiled = || format!("raise it to at least {total} to train this batch whole");
    // Mean density: a tile of side c + 2h holds about (c + 2h)²/L² of the edges.
    let span = side * (limit as f64 / total as f64).sqrt();
    let first = if span > 2.0 * halo { (side / (span - 2.0 * halo)).ceil() as usize } else { MAX_TILES_PER_SIDE };
    let mut smallest = None;
    for per_side in first.clamp(2, MAX_TILES_PER_SIDE)..=MAX_TILES_PER_SIDE {
        let layout = Layout { per_side, side, halo };
        if !layout.fits_box() {
            continue;
        }
        let largest = layout.directed_edges(snapshots).into_iter().max().unwrap_or(0);
        if largest <= limit {
            return Ok(Some(layout));
        }
        smallest = Some((layout, largest));
    }
    Err(match smallest {
        None => Error::config(
            key,
            limit,
            format!(
                "the batch's {total} directed edges need tiles, but a tile's cell plus two halos of {halo} \
                 (force.cutoff × learning.layers) exceeds the box side {side}, so a particle would appear twice; {}",
                untiled()
            ),
        ),
        Some((layout, largest)) => Error::config(
            key,
            limit,
            format!(
                "the batch's {total} directed edges need tiles, but even {t}×{t} tiles (cell {c}, halo {halo} = \
                 force.cutoff × learning.layers) hold up to {largest}; raise it to at least {largest}",
                t = layout.per_side,
                c = layout.cell()
            ),
        ),
    })
}

/// The tiles of one snapshot under `max_edges` directed edges per tile, a box of side
/// `side` and a halo of `cutoff` × `layers` ([`plan`] on that snapshot alone); one tile,
/// the whole snapshot, when it fits.
pub fn layout(side: f64, cutoff: f64, layers: usize, max_edges: usize, snapshot: &Snapshot) -> Result<Vec<Tile>> {
    let tiling = Tiling { max_edges_per_batch: max_edges, side, cutoff };
    let layout =
        plan(&[snapshot], Some(&tiling), layers)?.unwrap_or(Layout { per_side: 1, side, halo: tiling.halo(layers) });
    Ok(layout.cut(snapshot))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn snapshot(n: usize, side: f64, cutoff: f64, seed: u64) -> Snapshot {
        let mut rng = shared::rng::SplitMix64::new(seed);
        let pos: Vec<[f64; 2]> = (0..n).map(|_| [rng.uniform() * side, rng.uniform() * side]).collect();
        let theta: Vec<f64> = (0..n).map(|_| rng.uniform() * 6.0).collect();
        let mut s = Snapshot::from_positions(0, &pos, &theta, side, cutoff);
        s.pair_force = Some((0..s.pairs.len()).map(|k| [k as f64, -(k as f64)]).collect());
        s.force = Some((0..n).map(|i| [i as f64, 0.5]).collect());
        s
    }

    #[test]
    fn every_particle_and_pair_is_interior_to_exactly_one_tile() {
        let s = snapshot(400, 40.0, 2.0, 7);
        for per_side in [1, 2, 3, 5] {
            let layout = Layout { per_side, side: 40.0, halo: 4.0 };
            let tiles = layout.cut(&s);
            let mut node_hits = vec![0; s.num_particles()];
            let mut pair_hits = vec![0; s.pairs.len()];
            for t in &tiles {
                assert_eq!(t.snapshot.num_particles(), t.ids.len());
                assert_eq!(t.snapshot.pairs.len(), t.pair_ids.len());
                t.snapshot.validate().unwrap();
                for (k, &[i, j]) in t.snapshot.pairs.iter().enumerate() {
                    let orig = t.pair_ids[k] as usize;
                    assert_eq!([t.ids[i as usize], t.ids[j as usize]], s.pairs[orig]);
                    assert_eq!(t.snapshot.r_ij[k], s.r_ij[orig]);
                    assert_eq!(t.snapshot.pair_force.as_ref().unwrap()[k], s.pair_force.as_ref().unwrap()[orig]);
                    if t.interior_pairs[k] {
                        assert!(t.interior_nodes[i as usize]);
                        pair_hits[orig] += 1;
                    }
                }
                for (p, &id) in t.ids.iter().enumerate() {
                    assert_eq!(t.snapshot.force.as_ref().unwrap()[p], s.force.as_ref().unwrap()[id as usize]);
                    if t.interior_nodes[p] {
                        node_hits[id as usize] += 1;
                    }
                }
            }
            assert!(node_hits.iter().all(|&h| h == 1), "t = {per_side}");
            assert!(pair_hits.iter().all(|&h| h == 1), "t = {per_side}");
            let counts = layout.directed_edges(&[&s]);
            for (k, t) in tiles.iter().enumerate() {
                assert_eq!(counts[k], 2 * t.snapshot.pairs.len());
            }
        }
    }

    #[test]
    fn the_halo_holds_every_particle_within_reach_of_the_cell() {
        let s = snapshot(300, 30.0, 2.0, 3);
        let layout = Layout { per_side: 3, side: 30.0, halo: 4.0 };
        for t in layout.cut(&s) {
            let inside: Vec<usize> =
                t.ids.iter().zip(&t.interior_nodes).filter(|x| *x.1).map(|x| *x.0 as usize).collect();
            for p in 0..s.num_particles() {
                let near = inside.iter().any(|&q| {
                    let d = crate::data::minimum_image(s.positions[p], s.positions[q], 30.0);
                    d[0].hypot(d[1]) < 4.0
                });
                if near {
                    assert!(t.ids.contains(&(p as u32)), "particle {p} within the halo is missing");
                }
            }
        }
    }

    #[test]
    fn plan_picks_the_smallest_fitting_layout_and_refuses_wrapping_tiles() {
        let s = snapshot(400, 40.0, 2.0, 11);
        let e = 2 * s.pairs.len();
        let tiling = Tiling { max_edges_per_batch: e, side: 40.0, cutoff: 2.0 };
        assert_eq!(plan(&[&s], Some(&tiling), 2).unwrap(), None);
        assert_eq!(plan(&[&s], None, 2).unwrap(), None);
        let tiling = Tiling { max_edges_per_batch: e * 6 / 10, ..tiling };
        let layout = plan(&[&s], Some(&tiling), 2).unwrap().unwrap();
        assert!(layout.directed_edges(&[&s]).into_iter().max().unwrap() <= tiling.max_edges_per_batch);
        let smaller = Layout { per_side: layout.per_side - 1, ..layout };
        assert!(
            smaller.per_side == 1
                || !smaller.fits_box()
                || smaller.directed_edges(&[&s]).into_iter().max().unwrap() > tiling.max_edges_per_batch
        );
        let err = plan(&[&s], Some(&tiling), 10).unwrap_err().to_string();
        assert!(err.contains("learning.max_edges_per_batch") && err.contains("appear twice"), "{err}");
        assert!(!err.contains('\n'));
        let whole = layout_tiles_of(&s, e);
        assert_eq!(whole.len(), 1);
        assert_eq!(whole[0].snapshot, s);
    }

    fn layout_tiles_of(s: &Snapshot, max: usize) -> Vec<Tile> {
        layout(40.0, 2.0, 2, max, s).unwrap()
    }
}
