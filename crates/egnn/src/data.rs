//! The data pipeline: snapshots on the CPU, the train/validation/test split, the scaling
//! fitted on the training split, and batches of snapshots as graph tensors.
//!
//! A [`Snapshot`] is one recorded step: per-particle state and labels (index = particle
//! id), the undirected pairs i < j of the interaction graph in the order of the `edges`
//! table (so pair k of a snapshot is edge id k of that step, the id the `persistence`
//! table refers to), their minimum-image separation r_ij = r_i − r_j, and the pair-force
//! labels f_ij (force on i from j).
//!
//! A [`GraphBatch`] is the disjoint union of several snapshots as tensors: node indices are
//! offset per snapshot; each pair k becomes two directed edges, k (receiver i, sender j)
//! and P + k (receiver j, sender i), so the two halves of every edge tensor are the two
//! directions of the same pairs. Edge features are the invariants of model.md §5, one row
//! per directed edge (receiver r, sender s, n = (r_r − r_s)/|r_r − r_s|):
//!
//! | column | feature |
//! |---|---|
//! | 0 | r² |
//! | 1 | 1/r² (a function of r², so the steep steric core needs no deep fit) |
//! | 2 | c_r = e_r·n |
//! | 3 | c_s = e_s·n |
//! | 4 | e_r·e_s |
//!
//! each standardised with the mean and standard deviation over the training split's
//! directed edges ([`Scaling`]). Force outputs are scaled by one number per kind (the RMS
//! label component on the training split), never per axis, so scaling keeps equivariance.

use std::collections::{BTreeMap, HashMap};
use std::ops::Range;
use std::path::{Path, PathBuf};

use burn::prelude::*;
use serde::{Deserialize, Serialize};
use shared::scene::SplitBy;
use shared::tables::{EdgesTable, PairsTable, ParticlesTable};

use crate::error::{Error, Result};

/// Number of edge features (see the module docs).
pub const EDGE_FEATURES: usize = 5;

/// One recorded step on the CPU (see the module docs). Vectors indexed by particle id.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// Recorded step.
    pub step: u64,
    /// Positions in [0, L) (only for the consumer's use: the model sees `r_ij`).
    pub positions: Vec<[f64; 2]>,
    /// Orientation angles θ_i.
    pub theta: Vec<f64>,
    /// Undirected pairs (i, j), i < j, in edge-table order.
    pub pairs: Vec<[u32; 2]>,
    /// Minimum-image r_i − r_j per pair.
    pub r_ij: Vec<[f64; 2]>,
    /// Pair-force labels f_ij (on i), when known.
    pub pair_force: Option<Vec<[f64; 2]>>,
    /// Per-particle force labels F_i, when known.
    pub force: Option<Vec<[f64; 2]>>,
    /// Velocities (vx, vy), when recorded (for physics losses downstream).
    pub velocity: Option<Vec<[f64; 2]>>,
    /// Noise-free drift velocities F_i/γ_t + u(r_i) (drift_x, drift_y), when recorded:
    /// the deterministic part of `velocity`.
    pub drift: Option<Vec<[f64; 2]>>,
    /// Fluid velocities (ux, uy) at the particles, when recorded.
    pub fluid_velocity: Option<Vec<[f64; 2]>>,
    /// Viscous stress (σxx, σxy) at the particles, when recorded.
    pub stress: Option<Vec<[f64; 2]>>,
}

impl Snapshot {
    /// Number of particles.
    pub fn num_particles(&self) -> usize {
        self.theta.len()
    }

    /// A snapshot from positions and angles in a periodic square box of side `side`, with
    /// every pair closer than `cutoff` (minimum image) as an edge, by brute force O(N²).
    /// A reference for tests and benchmarks; the `graph` stage builds the real edge lists.
    pub fn from_positions(step: u64, positions: &[[f64; 2]], theta: &[f64], side: f64, cutoff: f64) -> Self {
        let n = positions.len();
        let mut pairs = Vec::new();
        let mut r_ij = Vec::new();
        let c2 = cutoff * cutoff;
        for i in 0..n {
            for j in i + 1..n {
                let d = minimum_image(positions[i], positions[j], side);
                let r2 = d[0] * d[0] + d[1] * d[1];
                if r2 < c2 {
                    pairs.push([i as u32, j as u32]);
                    r_ij.push(d);
                }
            }
        }
        Self {
            step,
            positions: positions.to_vec(),
            theta: theta.to_vec(),
            pairs,
            r_ij,
            pair_force: None,
            force: None,
            velocity: None,
            drift: None,
            fluid_velocity: None,
            stress: None,
        }
    }

    /// The five invariants of the directed edge with receiver `r`, sender `s` and
    /// separation `d` = r_r − r_s (unscaled: r², 1/r², c_r, c_s, e_r·e_s) and the unit
    /// vector n.
    fn edge_invariants(&self, r: usize, s: usize, d: [f64; 2]) -> ([f64; EDGE_FEATURES], [f64; 2]) {
        edge_invariants(&self.theta, r, s, d)
    }

    /// Checks index ranges, lengths and separations.
    pub fn validate(&self) -> Result<()> {
        let n = self.theta.len();
        let bad = |message: String| Error::BadInput { table: "edges", step: self.step, message };
        if self.positions.len() != n {
            return Err(bad(format!("{} positions for {n} angles", self.positions.len())));
        }
        if self.r_ij.len() != self.pairs.len() {
            return Err(bad(format!("{} separations for {} pairs", self.r_ij.len(), self.pairs.len())));
        }
        for (k, (&[i, j], d)) in self.pairs.iter().zip(&self.r_ij).enumerate() {
            if i >= j || j as usize >= n {
                return Err(bad(format!("pair {k} = ({i}, {j}): need i < j < N = {n}")));
            }
            let r2 = d[0] * d[0] + d[1] * d[1];
            if !(r2.is_finite() && r2 > 0.0) {
                return Err(bad(format!("pair {k} = ({i}, {j}) has |r_ij|² = {r2}")));
            }
        }
        if let Some(f) = &self.pair_force
            && f.len() != self.pairs.len()
        {
            return Err(bad(format!("{} pair labels for {} pairs", f.len(), self.pairs.len())));
        }
        if let Some(f) = &self.force
            && f.len() != n
        {
            return Err(bad(format!("{} force labels for {n} particles", f.len())));
        }
        Ok(())
    }
}

/// The five invariants (unscaled: r², 1/r², c_r, c_s, e_r·e_s) of the directed edge with
/// receiver `r`, sender `s` and separation `d` = r_r − r_s, and the unit vector n, for
/// orientation angles `theta`.
pub(crate) fn edge_invariants(theta: &[f64], r: usize, s: usize, d: [f64; 2]) -> ([f64; EDGE_FEATURES], [f64; 2]) {
    let r2 = d[0] * d[0] + d[1] * d[1];
    let inv = 1.0 / r2.sqrt();
    let n = [d[0] * inv, d[1] * inv];
    let (sr, cr) = theta[r].sin_cos();
    let (ss, cs) = theta[s].sin_cos();
    let c_r = cr * n[0] + sr * n[1];
    let c_s = cs * n[0] + ss * n[1];
    // e_r·e_s = cos(θ_r − θ_s), computed from the components so that it is symmetric.
    let ee = cr * cs + sr * ss;
    ([r2, 1.0 / r2, c_r, c_s, ee], n)
}

/// Minimum-image a − b in a periodic square box of side `side`.
pub fn minimum_image(a: [f64; 2], b: [f64; 2], side: f64) -> [f64; 2] {
    let mut d = [a[0] - b[0], a[1] - b[1]];
    for c in &mut d {
        *c -= side * (*c / side).round();
    }
    d
}

/// Snapshots read from a run directory, ordered by step.
#[derive(Debug, Clone, Default)]
pub struct Dataset {
    /// The snapshots, by increasing step.
    pub snapshots: Vec<Snapshot>,
    /// Pair-table rows with no matching edge (they cannot be predicted) and the largest
    /// force magnitude among them.
    pub unmatched_pairs: (usize, f64),
}

impl Dataset {
    /// Reads `particles`, `pairs` and `edges` from `dir` (see [`Dataset::from_tables`]).
    pub fn load(dir: &Path) -> Result<Self> {
        use shared::stage::table_path;
        let particles = shared::io::read_table::<ParticlesTable>(&table_path(dir, "particles"))?;
        let pairs = shared::io::read_table::<PairsTable>(&table_path(dir, "pairs"))?;
        let edges = shared::io::read_table::<EdgesTable>(&table_path(dir, "edges"))?;
        Self::from_tables(&particles, &pairs, &edges)
    }

    /// Joins the tables into snapshots: one per step of `particles`; pairs are the edges
    /// of that step in table order, labelled by the matching `pairs` row (an edge with no
    /// pair row has zero force: the pair law is zero there). Per-particle labels are
    /// `f_x, f_y` (null → no label for the whole snapshot).
    pub fn from_tables(particles: &ParticlesTable, pairs: &PairsTable, edges: &EdgesTable) -> Result<Self> {
        let mut by_step: BTreeMap<u64, Vec<usize>> = BTreeMap::new();
        for (row, &step) in particles.step.iter().enumerate() {
            by_step.entry(step).or_default().push(row);
        }
        let mut edges_by_step: BTreeMap<u64, Vec<usize>> = BTreeMap::new();
        for (row, &step) in edges.step.iter().enumerate() {
            edges_by_step.entry(step).or_default().push(row);
        }
        let mut labels: HashMap<(u64, u32, u32), [f64; 2]> = HashMap::with_capacity(pairs.step.len());
        for r in 0..pairs.step.len() {
            labels.insert((pairs.step[r], pairs.i[r], pairs.j[r]), [pairs.fx[r], pairs.fy[r]]);
        }
        let mut matched = 0usize;
        let mut snapshots = Vec::with_capacity(by_step.len());
        for (&step, rows) in &by_step {
            let n = rows.len();
            let mut theta = vec![f64::NAN; n];
            let mut positions = vec![[f64::NAN; 2]; n];
            let mut force = vec![[f64::NAN; 2]; n];
            let mut velocity = vec![[f64::NAN; 2]; n];
            let mut drift = vec![[f64::NAN; 2]; n];
            let mut fluid = vec![[f64::NAN; 2]; n];
            let mut stress = vec![[f64::NAN; 2]; n];
            let mut seen = vec![false; n];
            for &row in rows {
                let id = particles.id[row] as usize;
                if id >= n || seen[id] {
                    return Err(Error::BadInput {
                        table: "particles",
                        step,
                        message: format!("id {id} repeated or out of range for {n} particles (ids must be 0..N)"),
                    });
                }
                seen[id] = true;
                theta[id] = particles.theta[row];
                positions[id] = [particles.x[row], particles.y[row]];
                force[id] = [particles.f_x[row], particles.f_y[row]];
                velocity[id] = [particles.vx[row], particles.vy[row]];
                drift[id] = [particles.drift_x[row], particles.drift_y[row]];
                fluid[id] = [particles.ux[row], particles.uy[row]];
                stress[id] = [particles.sxx[row], particles.sxy[row]];
            }
            let known = |v: &Vec<[f64; 2]>| v.iter().all(|x| x[0].is_finite() && x[1].is_finite());
            let erows = edges_by_step.get(&step).map(Vec::as_slice).unwrap_or(&[]);
            let mut spairs = Vec::with_capacity(erows.len());
            let mut r_ij = Vec::with_capacity(erows.len());
            let mut pair_force = Vec::with_capacity(erows.len());
            for &e in erows {
                let (i, j) = (edges.i[e], edges.j[e]);
                spairs.push([i, j]);
                r_ij.push([edges.dx[e], edges.dy[e]]);
                match labels.get(&(step, i, j)) {
                    Some(&f) => {
                        matched += 1;
                        pair_force.push(f);
                    }
                    None => pair_force.push([0.0, 0.0]),
                }
            }
            let snapshot = Snapshot {
                step,
                positions,
                theta,
                pairs: spairs,
                r_ij,
                pair_force: Some(pair_force),
                force: known(&force).then_some(force),
                velocity: known(&velocity).then_some(velocity),
                drift: known(&drift).then_some(drift),
                fluid_velocity: known(&fluid).then_some(fluid),
                stress: known(&stress).then_some(stress),
            };
            snapshot.validate()?;
            if snapshot.theta.iter().any(|t| !t.is_finite()) {
                return Err(Error::BadInput { table: "particles", step, message: "non-finite theta".into() });
            }
            snapshots.push(snapshot);
        }
        let mut unmatched = (pairs.step.len() - matched, 0.0f64);
        if unmatched.0 > 0 {
            let edge_keys: std::collections::HashSet<(u64, u32, u32)> =
                (0..edges.step.len()).map(|e| (edges.step[e], edges.i[e], edges.j[e])).collect();
            for r in 0..pairs.step.len() {
                if !edge_keys.contains(&(pairs.step[r], pairs.i[r], pairs.j[r])) {
                    unmatched.1 = unmatched.1.max(pairs.fx[r].hypot(pairs.fy[r]));
                }
            }
        }
        Ok(Self { snapshots, unmatched_pairs: unmatched })
    }
}

/// Indices into a snapshot list for the three sets.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Split {
    /// Training snapshots.
    pub train: Vec<usize>,
    /// Validation snapshots (may be empty).
    pub validation: Vec<usize>,
    /// Test snapshots.
    pub test: Vec<usize>,
}

impl Split {
    /// Consecutive blocks of `count` snapshots ordered by step: the first
    /// round(train_fraction·count) for training (at least 1), the next
    /// round(validation_fraction·count) for validation, the rest (at least 1) for testing.
    pub fn by_step(count: usize, train_fraction: f64, validation_fraction: f64) -> Result<Self> {
        let needed = if validation_fraction > 0.0 { 3 } else { 2 };
        if count < needed {
            return Err(Error::Split { split_by: "step", available: count, needed });
        }
        let n_train = ((train_fraction * count as f64).round() as usize).clamp(1, count - (needed - 1));
        let max_val = count - n_train - 1;
        let mut n_val = ((validation_fraction * count as f64).round() as usize).min(max_val);
        if validation_fraction > 0.0 {
            n_val = n_val.max(1);
        }
        Ok(Self {
            train: (0..n_train).collect(),
            validation: (n_train..n_train + n_val).collect(),
            test: (n_train + n_val..count).collect(),
        })
    }

    /// The split the scene asks for over the `count` snapshots of one simulation. Only
    /// `split_by = "step"` applies to one simulation; `seed` needs one per set, which
    /// [`SplitData::load`] reads, and is refused here.
    pub fn from_scene(scene: &shared::Scene, count: usize) -> Result<Self> {
        let l = &scene.learning;
        match l.split_by {
            SplitBy::Step => Self::by_step(count, l.train_fraction, l.validation_fraction),
            SplitBy::Seed => Err(Error::Unsupported {
                split_by: "seed",
                message: "one simulation cannot be split by seed: load the run directory with \
                          `egnn::SplitData::load` (the pipeline, `egnn train` and `pinn train` do), \
                          or use split_by = \"step\""
                    .into(),
            }),
        }
    }
}

/// The snapshots of one simulation inside a [`SplitData`].
#[derive(Debug, Clone, PartialEq)]
pub struct RunSlice {
    /// Its run directory (where its prediction tables belong).
    pub dir: PathBuf,
    /// The set it holds (`"train"`, `"validation"`, `"test"`), or `"all"` for a step split.
    pub set: &'static str,
    /// Its snapshots' indices in [`SplitData::data`].
    pub snapshots: Range<usize>,
}

/// Everything a learning stage trains and evaluates on: the snapshots, the split the
/// scene asks for, and which simulation (run directory) each snapshot came from.
#[derive(Debug, Clone)]
pub struct SplitData {
    /// The snapshots of every simulation, run after run (each by increasing step).
    pub data: Dataset,
    /// Indices into `data.snapshots`.
    pub split: Split,
    /// One entry per simulation: the run directory itself first.
    pub runs: Vec<RunSlice>,
}

impl SplitData {
    /// `split_by = "step"`: the snapshots of `dir`, split by [`Split::from_scene`].
    /// `split_by = "seed"`: the snapshots of `dir` are the training set and each
    /// simulation of [`shared::stage::seed_runs`] (`dir/seeds/<seed>`) one held-out set;
    /// a missing one is an error naming its directory and seed.
    pub fn load(scene: &shared::Scene, dir: &Path) -> Result<Self> {
        let own = Dataset::load(dir)?;
        let count = own.snapshots.len();
        if scene.learning.split_by == SplitBy::Step {
            let split = Split::from_scene(scene, count)?;
            let runs = vec![RunSlice { dir: dir.to_path_buf(), set: "all", snapshots: 0..count }];
            return Ok(Self { data: own, split, runs });
        }
        if count == 0 {
            return Err(Error::Split { split_by: "seed", available: 0, needed: 1 });
        }
        let mut data = own;
        let mut split = Split { train: (0..count).collect(), validation: vec![], test: vec![] };
        let mut runs = vec![RunSlice { dir: dir.to_path_buf(), set: "train", snapshots: 0..count }];
        for run in shared::stage::seed_runs(scene, dir)? {
            let missing = |e: Error| Error::Unsupported {
                split_by: "seed",
                message: format!(
                    "the {} set is the simulation of seed {} in {}, which cannot be read ({e}); \
                     `cargo xtask pipeline` simulates it, or run the simulate and graph stages \
                     there with seed = {}",
                    run.set,
                    run.seed,
                    run.dir.display(),
                    run.seed
                ),
            };
            let held_out = Dataset::load(&run.dir).map_err(&missing)?;
            if held_out.snapshots.is_empty() {
                return Err(missing(Error::Split { split_by: "seed", available: 0, needed: 1 }));
            }
            let start = data.snapshots.len();
            let range = start..start + held_out.snapshots.len();
            match run.set {
                "validation" => split.validation.extend(range.clone()),
                _ => split.test.extend(range.clone()),
            }
            data.unmatched_pairs.0 += held_out.unmatched_pairs.0;
            data.unmatched_pairs.1 = data.unmatched_pairs.1.max(held_out.unmatched_pairs.1);
            data.snapshots.extend(held_out.snapshots);
            runs.push(RunSlice { dir: run.dir, set: run.set, snapshots: range });
        }
        Ok(Self { data, split, runs })
    }
}

/// Input and output scaling, fitted on the training split only.
///
/// Serialised with every number as a decimal string (Rust's shortest round-trip form),
/// because serde_json's default float parser is not correctly rounded and a checkpoint must
/// reload the scaling to the bit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scaling {
    /// Mean of each edge feature over the training split's directed edges.
    #[serde(with = "exact::array")]
    pub feature_mean: [f64; EDGE_FEATURES],
    /// Standard deviation of each edge feature (1 where it is zero).
    #[serde(with = "exact::array")]
    pub feature_std: [f64; EDGE_FEATURES],
    /// RMS pair-force label component (1 when there are none): the unit of f̂_ij.
    #[serde(with = "exact")]
    pub pair_scale: f64,
    /// RMS per-particle force label component (1 when there are none): the unit of the
    /// propulsion term and of the per-particle loss.
    #[serde(with = "exact")]
    pub force_scale: f64,
    /// Mean number of neighbours per particle; messages are summed then divided by it.
    #[serde(with = "exact")]
    pub mean_degree: f64,
}

/// f64 as exact decimal strings in serde (serde_json's default parser is not correctly
/// rounded, so plain JSON numbers do not reload to the bit).
pub(crate) mod exact {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&v.to_string())
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        let text = String::deserialize(d)?;
        text.parse().map_err(serde::de::Error::custom)
    }

    pub mod array {
        use super::super::EDGE_FEATURES;
        use serde::{Deserialize, Deserializer, Serializer};

        pub fn serialize<S: Serializer>(v: &[f64; EDGE_FEATURES], s: S) -> Result<S::Ok, S::Error> {
            s.collect_seq(v.iter().map(|x| x.to_string()))
        }

        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; EDGE_FEATURES], D::Error> {
            let texts = Vec::<String>::deserialize(d)?;
            let values: Vec<f64> =
                texts.iter().map(|t| t.parse()).collect::<Result<_, _>>().map_err(serde::de::Error::custom)?;
            values.try_into().map_err(|v: Vec<f64>| serde::de::Error::invalid_length(v.len(), &"5 numbers"))
        }
    }
}

impl Scaling {
    /// Fits the scaling on `snapshots` (the training split). Sums in f64 in order.
    pub fn fit<'a>(snapshots: impl IntoIterator<Item = &'a Snapshot>) -> Self {
        let mut sum = [0.0; EDGE_FEATURES];
        let mut sum2 = [0.0; EDGE_FEATURES];
        let (mut edges, mut nodes) = (0usize, 0usize);
        let (mut pair2, mut pairs) = (0.0, 0usize);
        let (mut force2, mut forces) = (0.0, 0usize);
        for s in snapshots {
            nodes += s.num_particles();
            for (&[i, j], &d) in s.pairs.iter().zip(&s.r_ij) {
                for (r, snd, dd) in [(i, j, d), (j, i, [-d[0], -d[1]])] {
                    let (f, _) = s.edge_invariants(r as usize, snd as usize, dd);
                    for c in 0..EDGE_FEATURES {
                        sum[c] += f[c];
                        sum2[c] += f[c] * f[c];
                    }
                    edges += 1;
                }
            }
            if let Some(pf) = &s.pair_force {
                for f in pf {
                    pair2 += f[0] * f[0] + f[1] * f[1];
                    pairs += 2;
                }
            }
            if let Some(ff) = &s.force {
                for f in ff {
                    force2 += f[0] * f[0] + f[1] * f[1];
                    forces += 2;
                }
            }
        }
        let mut feature_mean = [0.0; EDGE_FEATURES];
        let mut feature_std = [1.0; EDGE_FEATURES];
        if edges > 0 {
            for c in 0..EDGE_FEATURES {
                let m = sum[c] / edges as f64;
                let var = (sum2[c] / edges as f64 - m * m).max(0.0);
                feature_mean[c] = m;
                if var > 1e-24 {
                    feature_std[c] = var.sqrt();
                }
            }
        }
        let rms = |s2: f64, k: usize| if k > 0 && s2 > 0.0 { (s2 / k as f64).sqrt() } else { 1.0 };
        Self {
            feature_mean,
            feature_std,
            pair_scale: rms(pair2, pairs),
            force_scale: rms(force2, forces),
            mean_degree: if nodes > 0 && edges > 0 { edges as f64 / nodes as f64 } else { 1.0 },
        }
    }
}

/// Several snapshots as one disjoint graph of tensors (see the module docs).
///
/// # Shapes
/// N nodes (all snapshots), P pairs, E = 2P directed edges, F = [`EDGE_FEATURES`].
#[derive(Debug, Clone)]
pub struct GraphBatch {
    /// Steps of the snapshots, in batch order.
    pub steps: Vec<u64>,
    /// First node of each snapshot, plus N at the end.
    pub node_offsets: Vec<usize>,
    /// First pair of each snapshot, plus P at the end.
    pub pair_offsets: Vec<usize>,
    /// Receiver node of each directed edge, `[E]`.
    pub receivers: Tensor<1, Int>,
    /// Sender node of each directed edge, `[E]`.
    pub senders: Tensor<1, Int>,
    /// Standardised invariants, `[E, F]`.
    pub edge_features: Tensor<2>,
    /// Unit vector from sender to receiver, `[E, 2]` (rows P..2P are minus rows 0..P).
    pub edge_unit: Tensor<2>,
    /// Orientations e_i, `[N, 2]`.
    pub orientation: Tensor<2>,
    /// Pair-force labels f_ij for rows 0..P, `[P, 2]`, when every snapshot has them.
    pub pair_target: Option<Tensor<2>>,
    /// Per-particle force labels, `[N, 2]`, when every snapshot has them.
    pub force_target: Option<Tensor<2>>,
    /// The scaling the features were standardised with.
    pub scaling: Scaling,
    /// For a tile of a larger batch ([`crate::tile`]): the rows its loss is taken on and
    /// the untiled batch's sizes it is divided by. `None` for a whole batch.
    pub interior: Option<Interior>,
}

/// The interior of a tile's batch ([`crate::tile`]): the node and pair rows whose outputs
/// equal the untiled batch's, on which the loss is taken, and the untiled batch's node and
/// pair counts that loss is divided by (so the tiles' losses sum to the untiled loss).
#[derive(Debug, Clone)]
pub struct Interior {
    /// Interior node rows, `[num_nodes]`.
    pub nodes: Tensor<1, Int>,
    /// Interior pair rows, `[num_pairs]`.
    pub pairs: Tensor<1, Int>,
    /// Number of interior nodes.
    pub num_nodes: usize,
    /// Number of interior pairs.
    pub num_pairs: usize,
    /// N of the untiled batch.
    pub batch_nodes: usize,
    /// P of the untiled batch.
    pub batch_pairs: usize,
}

impl GraphBatch {
    /// This batch as a tile with the given interior.
    pub fn with_interior(mut self, interior: Interior) -> Self {
        self.interior = Some(interior);
        self
    }

    /// Number of nodes N.
    pub fn num_nodes(&self) -> usize {
        *self.node_offsets.last().unwrap_or(&0)
    }

    /// Number of pairs P (half the directed edges).
    pub fn num_pairs(&self) -> usize {
        *self.pair_offsets.last().unwrap_or(&0)
    }

    /// Builds the batch of `snapshots` on `device` with the given scaling.
    pub fn new(snapshots: &[&Snapshot], scaling: &Scaling, device: &Device) -> Self {
        let n: usize = snapshots.iter().map(|s| s.num_particles()).sum();
        let p: usize = snapshots.iter().map(|s| s.pairs.len()).sum();
        let e = 2 * p;
        let mut recv = vec![0i64; e];
        let mut send = vec![0i64; e];
        let mut feat = vec![0f32; e * EDGE_FEATURES];
        let mut unit = vec![0f32; e * 2];
        let mut orient = Vec::with_capacity(2 * n);
        let has_pairs = snapshots.iter().all(|s| s.pair_force.is_some());
        let has_force = snapshots.iter().all(|s| s.force.is_some());
        let mut pair_t = Vec::with_capacity(if has_pairs { 2 * p } else { 0 });
        let mut force_t = Vec::with_capacity(if has_force { 2 * n } else { 0 });
        let (mut node_offsets, mut pair_offsets) = (vec![0], vec![0]);
        let (mut n0, mut k0) = (0usize, 0usize);
        for s in snapshots {
            for &t in &s.theta {
                let (sn, cs) = t.sin_cos();
                orient.push(cs as f32);
                orient.push(sn as f32);
            }
            for (k, (&[i, j], &d)) in s.pairs.iter().zip(&s.r_ij).enumerate() {
                for (half, (r, snd, dd)) in [(i, j, d), (j, i, [-d[0], -d[1]])].into_iter().enumerate() {
                    let row = half * p + k0 + k;
                    let (f, u) = s.edge_invariants(r as usize, snd as usize, dd);
                    recv[row] = (n0 + r as usize) as i64;
                    send[row] = (n0 + snd as usize) as i64;
                    for c in 0..EDGE_FEATURES {
                        feat[row * EDGE_FEATURES + c] =
                            ((f[c] - scaling.feature_mean[c]) / scaling.feature_std[c]) as f32;
                    }
                    if half == 0 {
                        unit[row * 2] = u[0] as f32;
                        unit[row * 2 + 1] = u[1] as f32;
                    }
                }
            }
            if has_pairs {
                for f in s.pair_force.as_ref().into_iter().flatten() {
                    pair_t.extend([f[0] as f32, f[1] as f32]);
                }
            }
            if has_force {
                for f in s.force.as_ref().into_iter().flatten() {
                    force_t.extend([f[0] as f32, f[1] as f32]);
                }
            }
            n0 += s.num_particles();
            k0 += s.pairs.len();
            node_offsets.push(n0);
            pair_offsets.push(k0);
        }
        // The reverse direction is the exact negation of the forward unit vector, so the two
        // directed forces of a pair are exact negatives (Newton's third law to the bit).
        for row in 0..p {
            unit[(p + row) * 2] = -unit[row * 2];
            unit[(p + row) * 2 + 1] = -unit[row * 2 + 1];
        }
        let f2 =
            |v: Vec<f32>, rows: usize, cols: usize| Tensor::<2>::from_data(TensorData::new(v, [rows, cols]), device);
        let i1 = |v: Vec<i64>| Tensor::<1, Int>::from_data(TensorData::new(v, [e]), device);
        Self {
            steps: snapshots.iter().map(|s| s.step).collect(),
            node_offsets,
            pair_offsets,
            receivers: i1(recv),
            senders: i1(send),
            edge_features: f2(feat, e, EDGE_FEATURES),
            edge_unit: f2(unit, e, 2),
            orientation: f2(orient, n, 2),
            pair_target: has_pairs.then(|| f2(pair_t, p, 2)),
            force_target: has_force.then(|| f2(force_t, n, 2)),
            scaling: scaling.clone(),
            interior: None,
        }
    }
}
