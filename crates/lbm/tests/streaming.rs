//! The in-place (AA pattern) kernel against the two-lattice pull kernel: populations,
//! fields, guard verdicts and checkpoints must agree bit for bit, after odd and even
//! numbers of steps, for every operator and precision, with body and point forces.

use lbm::{Error, Lattice, LatticeConfig, Operator, Real, Streaming, flows};

const OPERATORS: [Operator; 3] = [Operator::Bgk, Operator::Trt { magic: 3.0 / 16.0 }, Operator::Mrt];

fn noisy<T: Real>(op: Operator, n: usize, streaming: Streaming) -> Lattice<T> {
    let cfg = LatticeConfig::new(n, 0.62).with_operator(op).with_streaming(streaming);
    let mut lat = Lattice::<T>::new(cfg).unwrap();
    lat.set_equilibrium(|ix, iy| {
        let (_, ux, uy) = flows::grid_noise(n, 0.03, 11, ix, iy);
        (1.0 + 0.4 * ux - 0.2 * uy, ux, uy)
    });
    lat.set_body_force(2e-5, -1e-5);
    lat
}

/// Point forces that change every step (and are absent on some steps).
fn force_step<T: Real>(lat: &mut Lattice<T>, s: usize) {
    let n = lat.n();
    if s % 3 != 2 {
        lat.add_node_force(s % n, (3 * s + 1) % n, 1e-3 * (s as f64).cos(), -7e-4);
        lat.add_node_force((5 * s + 2) % n, n - 1, -4e-4, 2e-3 * (s as f64).sin());
        lat.add_node_force(0, 0, 3e-4, 3e-4);
    }
}

fn compare<T: Real>(op: Operator) {
    // A non-power-of-two size exercises the kernels' edge columns and row wrapping.
    let n = 13;
    let mut a = noisy::<T>(op, n, Streaming::InPlace);
    let mut b = noisy::<T>(op, n, Streaming::TwoLattice);
    for s in 0..9 {
        force_step(&mut a, s);
        force_step(&mut b, s);
        a.step_once().unwrap();
        b.step_once().unwrap();
        let (sa, sb) = (a.snapshot(), b.snapshot());
        let differ = sa.populations.iter().zip(&sb.populations).filter(|(x, y)| x.to_f64() != y.to_f64()).count();
        assert_eq!(differ, 0, "{} {}: step {}: {differ} populations differ", op.name(), T::NAME, s + 1);
        assert!(sa == sb, "{} {}: step {}: snapshots differ", op.name(), T::NAME, s + 1);
        // Fields read through either layout (odd steps leave the in-place state swapped).
        assert!(a.fields() == b.fields(), "{} {}: step {}: fields differ", op.name(), T::NAME, s + 1);
        assert_eq!(a.totals(), b.totals());
        for (ix, iy) in [(0, 0), (n - 1, 3), (6, n - 1)] {
            assert_eq!(a.node_populations(ix, iy), b.node_populations(ix, iy));
            assert_eq!(a.node_velocity(ix, iy), b.node_velocity(ix, iy));
        }
        assert_eq!(a.negative_populations(), b.negative_populations());
        assert_eq!(a.max_speed(), b.max_speed());
    }
}

#[test]
fn in_place_matches_two_lattice_bit_for_bit() {
    for op in OPERATORS {
        compare::<f64>(op);
        compare::<f32>(op);
    }
}

/// A body force accelerates the fluid until the guard's Mach limit: both kernels stop at
/// the same step and node and keep the same last good state. Early steps take the
/// look-ahead bound, the last ones the exact check.
#[test]
fn guard_verdicts_and_rollback_agree() {
    for op in OPERATORS {
        let run = |streaming: Streaming| {
            let mut lat = noisy::<f64>(op, 10, streaming);
            lat.set_body_force(4e-3, 1e-3);
            let err = lat.run(10_000).unwrap_err();
            (err, lat.step(), lat.snapshot())
        };
        let (ea, sa, pa) = run(Streaming::InPlace);
        let (eb, sb, pb) = run(Streaming::TwoLattice);
        assert!(matches!(ea, Error::Unstable { .. }), "{ea:?}");
        assert_eq!(format!("{ea:?}"), format!("{eb:?}"), "{}", op.name());
        assert_eq!(sa, sb);
        assert!(sa > 20, "{}: failed already at step {sa}", op.name());
        assert!(pa == pb, "{}: last good states differ", op.name());
    }
}

/// A checkpoint taken after an odd number of in-place steps (swapped layout) resumes bit
/// for bit, into either kernel.
#[test]
fn checkpoint_after_odd_steps_resumes_exactly() {
    for op in OPERATORS {
        let mut a = noisy::<f32>(op, 12, Streaming::InPlace);
        for s in 0..5 {
            force_step(&mut a, s);
            a.step_once().unwrap();
        }
        force_step(&mut a, 5);
        let snap = a.snapshot();
        let mut b = noisy::<f32>(op, 12, Streaming::InPlace);
        let mut c = noisy::<f32>(op, 12, Streaming::TwoLattice);
        b.restore(&snap).unwrap();
        c.restore(&snap).unwrap();
        for s in 6..13 {
            a.step_once().unwrap();
            b.step_once().unwrap();
            c.step_once().unwrap();
            force_step(&mut a, s);
            force_step(&mut b, s);
            force_step(&mut c, s);
        }
        assert!(a.snapshot() == b.snapshot() && b.snapshot() == c.snapshot(), "{}", op.name());
    }
}

/// The guard tests of tests/validation.rs, after an odd number of steps (swapped layout).
#[test]
fn guard_after_odd_steps() {
    let mut lat = noisy::<f64>(Operator::Bgk, 12, Streaming::InPlace);
    lat.run(5).unwrap();
    let good = lat.snapshot();
    // Direction 2 is c = (0, 1): the NaN streams from node (4, 8) into node (4, 9).
    lat.poke(4, 8, 2, f64::NAN);
    match lat.step_once() {
        Err(Error::Unstable { step: 6, ix: 4, iy: 9, kind: lbm::Instability::NotFinite }) => {}
        other => panic!("expected a NaN failure at step 6, node (4, 9): {other:?}"),
    }
    let mut poked = good.clone();
    poked.populations[(8 * 9 + 2) * 12 + 4] = f64::NAN;
    let now = lat.snapshot();
    assert_eq!(now.step, 5);
    assert!(now.populations.iter().zip(&poked.populations).all(|(x, y)| x == y || (x.is_nan() && y.is_nan())));
    lat.restore(&good).unwrap();
    lat.run(3).unwrap();
}

/// A +∞ rest population with finite others (ρ = +∞ > 0, u = j/ρ = 0) stops the run as
/// not finite, before the step, in both schemes and both precisions, keeping the state.
#[test]
fn infinite_rest_population_stops_the_run() {
    fn check<T: Real>(streaming: Streaming) {
        let mut lat = noisy::<T>(Operator::Bgk, 12, streaming);
        lat.run(3).unwrap();
        let good = lat.snapshot();
        lat.poke(5, 6, 0, T::from_f64(f64::INFINITY));
        match lat.step_once() {
            Err(Error::Unstable { step: 4, ix: 5, iy: 6, kind: lbm::Instability::NotFinite }) => {}
            other => {
                panic!("{} {streaming:?}: expected a non-finite failure at step 4, node (5, 6): {other:?}", T::NAME)
            }
        }
        let now = lat.snapshot();
        assert_eq!(now.step, 3);
        let changed = now.populations.iter().zip(&good.populations).filter(|(x, y)| x.to_f64() != y.to_f64()).count();
        assert_eq!(changed, 1, "only the poked population differs from the last good state");
    }
    for streaming in [Streaming::InPlace, Streaming::TwoLattice] {
        check::<f64>(streaming);
        check::<f32>(streaming);
    }
}

/// The in-place kernel's result does not depend on the thread count (odd step count).
#[test]
fn in_place_independent_of_thread_count() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut lat = noisy::<f64>(Operator::Mrt, 192, Streaming::InPlace);
            for s in 0..7 {
                force_step(&mut lat, s);
                lat.step_once().unwrap();
            }
            lat.snapshot()
        })
    };
    assert!(run(1) == run(3), "1 and 3 threads differ");
}
