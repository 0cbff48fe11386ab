//! E(2) equivariance, permutation equivariance, box-shift invariance and exact
//! antisymmetry of an untrained EGNN on random inputs (model.md §5).

use egnn::data::{GraphBatch, Scaling, Snapshot};
use egnn::synthetic::SplitMix;
use egnn::train::device;
use egnn::{Egnn, EgnnConfig};

const SIDE: f64 = 9.0;
const CUTOFF: f64 = 3.0;

fn random_config(seed: u64, n: usize) -> (Vec<[f64; 2]>, Vec<f64>) {
    let mut rng = SplitMix::new(seed);
    let pos = (0..n).map(|_| [rng.uniform() * SIDE, rng.uniform() * SIDE]).collect();
    let theta = (0..n).map(|_| (rng.uniform() * 2.0 - 1.0) * std::f64::consts::PI).collect();
    (pos, theta)
}

struct Out {
    pair: Vec<[f64; 2]>,
    force: Vec<[f64; 2]>,
    edge: Vec<f32>,
    interaction: Vec<[f64; 2]>,
}

fn rows(t: burn::Tensor<2>) -> Vec<f32> {
    t.into_data().convert::<f32>().try_to_vec::<f32>().unwrap()
}

fn pairs_of(v: Vec<f32>) -> Vec<[f64; 2]> {
    v.chunks_exact(2).map(|c| [c[0] as f64, c[1] as f64]).collect()
}

fn run(model: &Egnn, snap: &Snapshot, scaling: &Scaling) -> Out {
    let batch = GraphBatch::new(&[snap], scaling, &device());
    let o = model.forward(&batch);
    Out {
        pair: pairs_of(rows(o.pair_force)),
        force: pairs_of(rows(o.force)),
        edge: rows(o.edge_force),
        interaction: pairs_of(rows(o.interaction)),
    }
}

fn setup() -> (Egnn, Scaling, Vec<[f64; 2]>, Vec<f64>) {
    let (pos, theta) = random_config(11, 40);
    let scene = shared::Scene::default();
    let mut snap = Snapshot::from_positions(0, &pos, &theta, SIDE, CUTOFF);
    egnn::synthetic::label(&scene, &mut snap);
    let scaling = Scaling::fit([&snap]);
    let d = device();
    d.seed(5);
    let model = EgnnConfig::new().with_width(32).with_layers(3).init(&d);
    (model, scaling, pos, theta)
}

/// max |a − b| / max |b| over all components.
fn rel(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().flat_map(|v| v.iter()).fold(0.0f64, |m, x| m.max(x.abs()));
    let err = a.iter().zip(b).flat_map(|(x, y)| [(x[0] - y[0]).abs(), (x[1] - y[1]).abs()]).fold(0.0, f64::max);
    err / scale
}

fn transform(v: [f64; 2], q: [[f64; 2]; 2]) -> [f64; 2] {
    [q[0][0] * v[0] + q[0][1] * v[1], q[1][0] * v[0] + q[1][1] * v[1]]
}

/// Applies the orthogonal map q (rotation or reflection) about the box centre, wrapping
/// positions back into the box, and maps the orientations with it. Under the minimum image
/// the edge vectors transform as r_ij → q r_ij exactly when the map is a symmetry of the
/// square lattice; for a general angle the graph of a *periodic* box changes, so the
/// general-angle test uses a box much larger than the cloud (no wrapping happens).
fn apply(q: [[f64; 2]; 2], pos: &[[f64; 2]], theta: &[f64], side: f64) -> (Vec<[f64; 2]>, Vec<f64>) {
    let c = side / 2.0;
    let p = pos
        .iter()
        .map(|r| {
            let t = transform([r[0] - c, r[1] - c], q);
            [(t[0] + c).rem_euclid(side), (t[1] + c).rem_euclid(side)]
        })
        .collect();
    let th = theta
        .iter()
        .map(|t| {
            let e = transform([t.cos(), t.sin()], q);
            e[1].atan2(e[0])
        })
        .collect();
    (p, th)
}

#[test]
fn rotations_and_reflections_in_open_space() {
    let (model, scaling, pos, theta) = setup();
    // The same cloud inside a box of side 1000: no pair crosses the boundary, so any
    // rotation maps the graph onto itself.
    let big = 1000.0;
    let off = big / 2.0 - SIDE / 2.0;
    let pos: Vec<[f64; 2]> = pos.iter().map(|r| [r[0] + off, r[1] + off]).collect();
    let base_snap = Snapshot::from_positions(0, &pos, &theta, big, CUTOFF);
    let base = run(&model, &base_snap, &scaling);
    let mut worst: f64 = 0.0;
    for (k, alpha) in [0.3f64, 1.234, 2.9, -2.2].into_iter().enumerate() {
        let (s, c) = alpha.sin_cos();
        let rot = [[c, -s], [s, c]];
        // Reflection across the line at angle alpha/2.
        let refl = [[c, s], [s, -c]];
        for q in [rot, refl] {
            let (p, th) = apply(q, &pos, &theta, big);
            let snap = Snapshot::from_positions(0, &p, &th, big, CUTOFF);
            assert_eq!(snap.pairs, base_snap.pairs, "case {k}: the graph must not change");
            let out = run(&model, &snap, &scaling);
            let expect: Vec<[f64; 2]> = base.force.iter().map(|&f| transform(f, q)).collect();
            let expect_pair: Vec<[f64; 2]> = base.pair.iter().map(|&f| transform(f, q)).collect();
            let e = rel(&out.force, &expect).max(rel(&out.pair, &expect_pair));
            worst = worst.max(e);
            assert!(e < 1e-5, "case {k}: relative error {e}");
        }
    }
    eprintln!("rotation/reflection: worst relative error {worst:.2e}");
}

#[test]
fn lattice_symmetries_of_the_periodic_box() {
    // Quarter turns and axis reflections map the periodic square box onto itself.
    let (model, scaling, pos, theta) = setup();
    let base_snap = Snapshot::from_positions(0, &pos, &theta, SIDE, CUTOFF);
    let base = run(&model, &base_snap, &scaling);
    let mut worst: f64 = 0.0;
    for q in
        [[[0.0, -1.0], [1.0, 0.0]], [[-1.0, 0.0], [0.0, -1.0]], [[1.0, 0.0], [0.0, -1.0]], [[0.0, 1.0], [1.0, 0.0]]]
    {
        let (p, th) = apply(q, &pos, &theta, SIDE);
        let snap = Snapshot::from_positions(0, &p, &th, SIDE, CUTOFF);
        let out = run(&model, &snap, &scaling);
        let expect: Vec<[f64; 2]> = base.force.iter().map(|&f| transform(f, q)).collect();
        let e = rel(&out.force, &expect);
        worst = worst.max(e);
        assert!(e < 1e-5, "map {q:?}: relative error {e}");
    }
    eprintln!("periodic lattice symmetries: worst relative error {worst:.2e}");
}

#[test]
fn translations_and_box_vector_shifts_change_nothing() {
    let (model, scaling, pos, theta) = setup();
    let base_snap = Snapshot::from_positions(0, &pos, &theta, SIDE, CUTOFF);
    let base = run(&model, &base_snap, &scaling);
    let mut worst: f64 = 0.0;
    for t in [[0.37, -2.1], [4.5, 4.5], [-8.9, 0.01]] {
        let p: Vec<[f64; 2]> =
            pos.iter().map(|r| [(r[0] + t[0]).rem_euclid(SIDE), (r[1] + t[1]).rem_euclid(SIDE)]).collect();
        let snap = Snapshot::from_positions(0, &p, &theta, SIDE, CUTOFF);
        let out = run(&model, &snap, &scaling);
        let e = rel(&out.force, &base.force);
        worst = worst.max(e);
        assert!(e < 1e-5, "translation {t:?}: relative error {e}");
    }
    // Move every third particle by a box vector (no wrapping): the minimum image hides it.
    let p: Vec<[f64; 2]> =
        pos.iter().enumerate().map(|(i, r)| if i % 3 == 0 { [r[0] + SIDE, r[1] - 2.0 * SIDE] } else { *r }).collect();
    let snap = Snapshot::from_positions(0, &p, &theta, SIDE, CUTOFF);
    assert_eq!(snap.pairs, base_snap.pairs);
    let out = run(&model, &snap, &scaling);
    let e = rel(&out.force, &base.force).max(rel(&out.pair, &base.pair));
    worst = worst.max(e);
    assert!(e < 1e-5, "box shift: relative error {e}");
    eprintln!("translations / box shifts: worst relative error {worst:.2e}");
}

#[test]
fn node_permutations_permute_the_outputs() {
    let (model, scaling, pos, theta) = setup();
    let n = pos.len();
    let base_snap = Snapshot::from_positions(0, &pos, &theta, SIDE, CUTOFF);
    let base = run(&model, &base_snap, &scaling);
    // perm[new] = old
    let perm = egnn::train::shuffled(&(0..n).collect::<Vec<_>>(), 3, 0);
    let p: Vec<[f64; 2]> = perm.iter().map(|&o| pos[o]).collect();
    let th: Vec<f64> = perm.iter().map(|&o| theta[o]).collect();
    let snap = Snapshot::from_positions(0, &p, &th, SIDE, CUTOFF);
    let out = run(&model, &snap, &scaling);
    let expect: Vec<[f64; 2]> = perm.iter().map(|&o| base.force[o]).collect();
    let e = rel(&out.force, &expect);
    // Pairs: (new i, new j) = (a, b) with a < b is old pair (perm[a], perm[b]), possibly reversed.
    let index: std::collections::HashMap<[u32; 2], usize> =
        base_snap.pairs.iter().enumerate().map(|(k, &p)| (p, k)).collect();
    let mut expect_pair = Vec::new();
    for &[a, b] in &snap.pairs {
        let (oa, ob) = (perm[a as usize] as u32, perm[b as usize] as u32);
        let f = if oa < ob { base.pair[index[&[oa, ob]]] } else { base.pair[index[&[ob, oa]]].map(|x| -x) };
        expect_pair.push(f);
    }
    let e = e.max(rel(&out.pair, &expect_pair));
    assert!(e < 1e-5, "permutation: relative error {e}");
    eprintln!("permutation: relative error {e:.2e}");
}

#[test]
fn pair_forces_are_exactly_antisymmetric_and_sum_to_zero() {
    let (model, scaling, pos, theta) = setup();
    let snap = Snapshot::from_positions(0, &pos, &theta, SIDE, CUTOFF);
    let out = run(&model, &snap, &scaling);
    let p = snap.pairs.len();
    assert!(p > 100);
    for k in 0..p {
        for c in 0..2 {
            assert_eq!(out.edge[(p + k) * 2 + c].to_bits(), (-out.edge[k * 2 + c]).to_bits(), "pair {k}");
        }
    }
    let total = out.interaction.iter().fold([0.0, 0.0], |s, f| [s[0] + f[0], s[1] + f[1]]);
    let scale: f64 = out.pair.iter().map(|f| f[0].abs() + f[1].abs()).sum();
    let e = total[0].abs().max(total[1].abs()) / scale;
    // f32 scatter-adds: round-off of order 1e-7 relative to Σ|f̂|.
    assert!(e < 1e-6, "Σ f̂ = {total:?} (relative {e})");
    eprintln!("Σ_ij f̂_ij relative to Σ|f̂|: {e:.2e}");
}
