//! A training batch: the EGNN's graph tensors plus what the refinement and the physics
//! loss need (Fourier features, relative drift velocities, the snapshot of each directed
//! edge). A tile of a larger batch ([`egnn::tile`]) is a batch of the tile's sub-snapshots
//! whose graph carries the interior rows ([`PinnBatch::tile`]).

use burn::prelude::*;
use egnn::tile::Tile;
use egnn::{GraphBatch, Scaling, Snapshot};
use serde::{Deserialize, Serialize};

use crate::fourier::FourierMap;

/// Scales of the physics loss, fitted on the training split with the EGNN's [`Scaling`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PhysicsScaling {
    /// RMS component of v_i − u_i over the training split, v_i the recorded noise-free
    /// drift velocity (1 when unknown or zero): the dissipation hinge is divided by it
    /// times the force scale.
    #[serde(with = "crate::exact::scalar")]
    pub relative_velocity: f64,
}

impl PhysicsScaling {
    /// Fits on the training snapshots that record velocities.
    pub fn fit<'a>(train: impl IntoIterator<Item = &'a Snapshot>) -> Self {
        let (mut sq, mut n) = (0.0, 0usize);
        for s in train {
            if let Some(v) = &s.drift {
                for (i, vi) in v.iter().enumerate() {
                    let u = s.fluid_velocity.as_ref().map_or([0.0, 0.0], |u| u[i]);
                    sq += (vi[0] - u[0]).powi(2) + (vi[1] - u[1]).powi(2);
                    n += 2;
                }
            }
        }
        let rms = if n > 0 { (sq / n as f64).sqrt() } else { 0.0 };
        Self { relative_velocity: if rms > 0.0 && rms.is_finite() { rms } else { 1.0 } }
    }
}

/// One batch of snapshots as tensors (see the module docs).
#[derive(Debug, Clone)]
pub struct PinnBatch {
    /// The EGNN's tensors.
    pub graph: GraphBatch,
    /// Fourier features `[N, 2m]` (`None` without a refinement).
    pub features: Option<Tensor<2>>,
    /// v_i − u_i `[N, 2]` (v_i the noise-free drift velocity) when every snapshot records it.
    pub relative_velocity: Option<Tensor<2>>,
    /// Snapshot (0..S) of each directed edge `[E]`, for the per-snapshot momentum sum.
    pub edge_snapshot: Tensor<1, Int>,
    /// Snapshot (0..S) of each node `[N]`.
    pub node_snapshot: Tensor<1, Int>,
    /// Number of snapshots S.
    pub snapshots: usize,
}

impl PinnBatch {
    /// Builds the batch on `device`.
    pub fn new(snapshots: &[&Snapshot], scaling: &Scaling, fourier: Option<&FourierMap>, device: &Device) -> Self {
        let graph = GraphBatch::new(snapshots, scaling, device);
        let n = graph.num_nodes();
        let p = graph.num_pairs();
        let features = fourier.map(|map| {
            let mut v = Vec::with_capacity(n * map.outputs());
            for s in snapshots {
                map.features_into(s, &mut v);
            }
            Tensor::<2>::from_data(TensorData::new(v, [n, map.outputs()]), device)
        });
        let relative_velocity = snapshots.iter().all(|s| s.drift.is_some()).then(|| {
            let mut v = Vec::with_capacity(2 * n);
            for s in snapshots {
                for (i, vi) in s.drift.iter().flatten().enumerate() {
                    let u = s.fluid_velocity.as_ref().map_or([0.0, 0.0], |u| u[i]);
                    v.push((vi[0] - u[0]) as f32);
                    v.push((vi[1] - u[1]) as f32);
                }
            }
            Tensor::<2>::from_data(TensorData::new(v, [n, 2]), device)
        });
        let mut edge_snapshot = vec![0i64; 2 * p];
        for s in 0..snapshots.len() {
            for k in graph.pair_offsets[s]..graph.pair_offsets[s + 1] {
                edge_snapshot[k] = s as i64;
                edge_snapshot[p + k] = s as i64;
            }
        }
        let edge_snapshot = Tensor::<1, Int>::from_data(TensorData::new(edge_snapshot, [2 * p]), device);
        let mut node_snapshot = vec![0i64; n];
        for s in 0..snapshots.len() {
            for k in graph.node_offsets[s]..graph.node_offsets[s + 1] {
                node_snapshot[k] = s as i64;
            }
        }
        let node_snapshot = Tensor::<1, Int>::from_data(TensorData::new(node_snapshot, [n]), device);
        Self { graph, features, relative_velocity, edge_snapshot, node_snapshot, snapshots: snapshots.len() }
    }

    /// The batch of one tile of a larger batch: `tiles` (that tile of each snapshot, in
    /// batch order), its graph carrying the interior rows and `whole`, the (N, P) of the
    /// untiled batch its loss is divided by.
    pub fn tile(
        tiles: &[Tile],
        whole: (usize, usize),
        scaling: &Scaling,
        fourier: Option<&FourierMap>,
        device: &Device,
    ) -> Self {
        let refs: Vec<&Snapshot> = tiles.iter().map(|t| &t.snapshot).collect();
        let mut batch = Self::new(&refs, scaling, fourier, device);
        batch.graph = batch.graph.with_interior(egnn::tile::interior(tiles, whole, device));
        batch
    }
}
