//! Both fast searches against the O(N²) brute force, the minimum-image properties, the
//! mean degree against ρπr_c², thread independence and the bad-input behaviour.

use graph::{Error, Method, NeighbourSearch, Pair, Periodic};
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Pairs in one list and not the other (empty when equal), to keep failure output short.
fn diff(a: &[Pair], b: &[Pair]) -> (Vec<Pair>, Vec<Pair>) {
    let only_a = a.iter().filter(|p| !b.contains(p)).take(5).copied().collect();
    let only_b = b.iter().filter(|p| !a.contains(p)).take(5).copied().collect();
    (only_a, only_b)
}

fn pairs(periodic: Periodic, cutoff: f64, xs: &[f64], ys: &[f64], method: Method) -> Vec<Pair> {
    let mut s = NeighbourSearch::new(periodic, cutoff, xs.len(), method).unwrap();
    s.rebuild(xs, ys).unwrap().to_sorted_vec()
}

/// A coordinate: mostly uniform in the box, sometimes on its edges, on a multiple of the
/// cutoff (cell boundaries) or outside the box (to be wrapped).
fn coord(side: f64, cutoff: f64) -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => (0.0..1.0f64).prop_map(move |u| u * side),
        1 => Just(0.0),
        1 => Just(side.next_down()),
        1 => (0usize..8).prop_map(move |k| ((k as f64) * cutoff).min(side.next_down())),
        1 => (-3.0..4.0f64).prop_map(move |u| u * side),
    ]
}

fn system() -> impl Strategy<Value = (f64, f64, Vec<(f64, f64)>)> {
    (2.0..40.0f64, 0.01..0.4999f64, 0usize..250).prop_flat_map(|(side, frac, n)| {
        let cutoff = frac * side;
        let pts = proptest::collection::vec((coord(side, cutoff), coord(side, cutoff)), n);
        (Just(side), Just(cutoff), pts)
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn cells_and_kdtree_equal_brute_force((side, cutoff, pts) in system()) {
        let periodic = Periodic::new(side).unwrap();
        let (xs, ys): (Vec<f64>, Vec<f64>) = pts.into_iter().unzip();
        let brute = pairs(periodic, cutoff, &xs, &ys, Method::Brute);
        for method in [Method::Cells, Method::Kdtree, Method::Auto] {
            let got = pairs(periodic, cutoff, &xs, &ys, method);
            prop_assert!(got == brute, "{:?}: {} vs {} pairs, differing {:?}", method, got.len(), brute.len(), diff(&got, &brute));
        }
        for p in &brute {
            prop_assert!(p.i < p.j && p.r2 < cutoff * cutoff);
        }
    }

    #[test]
    fn cutoff_just_below_half_the_box(side in 2.0..40.0f64, n in 2usize..120, seed in 0u64..1000) {
        let periodic = Periodic::new(side).unwrap();
        let cutoff = (0.5 * side).next_down();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let xs: Vec<f64> = (0..n).map(|_| rng.random::<f64>() * side).collect();
        let ys: Vec<f64> = (0..n).map(|_| rng.random::<f64>() * side).collect();
        let brute = pairs(periodic, cutoff, &xs, &ys, Method::Brute);
        for method in [Method::Cells, Method::Kdtree] {
            let got = pairs(periodic, cutoff, &xs, &ys, method);
            prop_assert!(got == brute, "{:?}: {} vs {} pairs, differing {:?}", method, got.len(), brute.len(), diff(&got, &brute));
        }
    }

    #[test]
    fn minimum_image_is_antisymmetric_and_short(
        side in 0.5..100.0f64,
        a in proptest::array::uniform2(-300.0..300.0f64),
        b in proptest::array::uniform2(-300.0..300.0f64),
        inside in any::<bool>(),
    ) {
        let p = Periodic::new(side).unwrap();
        let (a, b) = if inside { (p.wrap(a), p.wrap(b)) } else { (a, b) };
        let d = p.displacement(a, b);
        let e = p.displacement(b, a);
        prop_assert_eq!(d, [-e[0], -e[1]]);
        for k in 0..2 {
            prop_assert!(d[k].abs() <= 0.5 * side, "{:?} side {}", d, side);
            // d is a − b up to a whole number of box lengths.
            let m = (a[k] - b[k] - d[k]) / side;
            prop_assert!((m - m.round()).abs() < 1e-9, "{}", m);
        }
        let w = p.wrap(a);
        prop_assert!(p.contains(w));
    }

    #[test]
    fn graph_is_symmetric_under_relabelling((side, cutoff, pts) in system()) {
        // Reversing the particle order maps every pair (i, j) to (n−1−j, n−1−i) with the
        // displacement negated: the neighbour relation is symmetric and label-free.
        let periodic = Periodic::new(side).unwrap();
        let n = pts.len();
        let (xs, ys): (Vec<f64>, Vec<f64>) = pts.into_iter().unzip();
        let (rx, ry): (Vec<f64>, Vec<f64>) = (xs.iter().rev().copied().collect(), ys.iter().rev().copied().collect());
        let fwd = pairs(periodic, cutoff, &xs, &ys, Method::Cells);
        let mut back: Vec<Pair> = pairs(periodic, cutoff, &rx, &ry, Method::Cells)
            .into_iter()
            .map(|p| Pair { i: (n - 1) as u32 - p.j, j: (n - 1) as u32 - p.i, dx: -p.dx, dy: -p.dy, r2: p.r2 })
            .collect();
        back.sort_unstable_by_key(Pair::key);
        prop_assert_eq!(&fwd, &back);
        // And the petgraph graph has each pair once, seen from both ends.
        let g = graph::pairs_to_petgraph(n, &fwd);
        prop_assert_eq!(g.edge_count(), fwd.len());
        let degree_sum: usize = g.node_indices().map(|v| g.neighbors(v).count()).sum();
        prop_assert_eq!(degree_sum, 2 * fwd.len());
    }
}

#[test]
fn mean_degree_matches_density_times_area() {
    // Uniform iid positions on the torus: pair indicators are pairwise independent with
    // p = πr_c²/L², so E[2E/N] = (N − 1)p and Var(E) = C(N, 2) p (1 − p) exactly.
    let (n, cutoff) = (3000usize, 3.0);
    let density = 28.0 / (std::f64::consts::PI * cutoff * cutoff);
    let side = (n as f64 / density).sqrt();
    let periodic = Periodic::new(side).unwrap();
    let p = std::f64::consts::PI * cutoff * cutoff / (side * side);
    let m = (n * (n - 1) / 2) as f64;
    let mut search = NeighbourSearch::new(periodic, cutoff, n, Method::Cells).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..5 {
        let xs: Vec<f64> = (0..n).map(|_| rng.random::<f64>() * side).collect();
        let ys: Vec<f64> = (0..n).map(|_| rng.random::<f64>() * side).collect();
        let e = search.rebuild(&xs, &ys).unwrap().len() as f64;
        let z = (e - m * p) / (m * p * (1.0 - p)).sqrt();
        assert!(z.abs() < 5.0, "mean degree {} vs {} (z = {z})", 2.0 * e / n as f64, (n - 1) as f64 * p);
    }
}

#[test]
fn output_does_not_depend_on_the_thread_count() {
    let (n, cutoff) = (20_000usize, 3.0);
    let side = (n as f64 / 0.99).sqrt();
    let periodic = Periodic::new(side).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let xs: Vec<f64> = (0..n).map(|_| rng.random::<f64>() * side).collect();
    let ys: Vec<f64> = (0..n).map(|_| rng.random::<f64>() * side).collect();
    for method in [Method::Cells, Method::Kdtree] {
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let mut s = NeighbourSearch::new(periodic, cutoff, n, method).unwrap();
            pool.install(|| s.rebuild(&xs, &ys).unwrap().to_vec())
        };
        let one = run(1);
        assert_eq!(one, run(2), "{method:?}");
        assert_eq!(one, run(3), "{method:?}");
    }
}

#[test]
fn bad_input_is_an_error_and_leaves_no_pairs() {
    let periodic = Periodic::new(10.0).unwrap();
    assert!(matches!(
        NeighbourSearch::new(periodic, 5.0, 0, Method::Cells),
        Err(Error::CutoffTooLarge { cutoff: 5.0, half: 5.0 })
    ));
    assert!(matches!(NeighbourSearch::new(periodic, f64::NAN, 0, Method::Cells), Err(Error::BadCutoff { .. })));
    let mut s = NeighbourSearch::new(periodic, 3.0, 4, Method::Cells).unwrap();
    assert_eq!(s.rebuild(&[1.0, 2.0], &[1.0, 1.0]).unwrap().len(), 1);
    let e = s.rebuild(&[1.0, 2.0], &[1.0, f64::NAN]).unwrap_err();
    assert!(matches!(e, Error::NonFinitePosition { index: 1, axis: 'y', .. }), "{e}");
    assert!(e.to_string().contains("particle 1"), "{e}");
    assert!(s.pairs().is_empty());
    assert!(matches!(s.rebuild(&[1.0], &[]), Err(Error::LengthMismatch { x: 1, y: 0 })));
    assert!(matches!(s.rebuild_points(&[[f64::INFINITY, 0.0]]), Err(Error::NonFinitePosition { axis: 'x', .. })));
    // No particles: no pairs, no error.
    assert!(s.rebuild(&[], &[]).unwrap().is_empty());
    // Outside the box: wrapped, counted, and the pair is found through the edge.
    let pairs = s.rebuild(&[-0.5, 10.5], &[3.0, 23.0]).unwrap().to_vec();
    assert_eq!(s.wrapped(), 3);
    assert_eq!(pairs.len(), 1);
    assert_eq!((pairs[0].dx, pairs[0].dy), (-1.0, 0.0));
}
