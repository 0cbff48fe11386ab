//! Physics validation of the lattice (issue 3): Taylor–Green convergence for every
//! operator and precision, conservation, forcing, the guard, determinism, checkpoints.

use lbm::{Error, Fluid, Instability, Lattice, LatticeConfig, Operator, Real, Streaming, flows};
use shared::scene::{Collision, FluidConfig, Precision};

const OPERATORS: [Operator; 3] = [Operator::Bgk, Operator::Trt { magic: 3.0 / 16.0 }, Operator::Mrt];

/// Relative L2 errors of u and of σ (finite differences) of a Taylor–Green run at
/// resolution `n` under diffusive scaling from (N = 32, u0 = 0.04, 128 steps), τ = 0.8.
fn taylor_green_errors<T: Real>(op: Operator, n: usize) -> (f64, f64) {
    let scale = n / 32;
    let u0 = 0.04 / scale as f64;
    let steps = 128 * (scale * scale) as u64;
    let cfg = LatticeConfig::new(n, 0.8).with_operator(op);
    let mut lat = Lattice::<T>::new(cfg).unwrap();
    lat.set_equilibrium(|ix, iy| flows::taylor_green(n, 1, u0, ix, iy));
    lat.run(steps).unwrap();
    let nu = cfg.viscosity();
    let d = flows::taylor_green_decay(n, 1, nu, steps as f64);
    let k = std::f64::consts::TAU / n as f64;
    let f = lat.fields();
    let (mut eu, mut nu2, mut es, mut ns) = (0.0, 0.0, 0.0, 0.0);
    for iy in 0..n {
        for ix in 0..n {
            let (x, y) = (k * ix as f64, k * iy as f64);
            let s = f.at(ix, iy);
            let (ux, uy) = (-u0 * d * x.cos() * y.sin(), u0 * d * x.sin() * y.cos());
            eu += (s.ux - ux).powi(2) + (s.uy - uy).powi(2);
            nu2 += ux * ux + uy * uy;
            // σ = ρν(∇u + ∇uᵀ) of the analytic field, ρ = 1: σ_xy vanishes.
            let sxx = 2.0 * nu * u0 * d * k * x.sin() * y.sin();
            let syy = -sxx;
            es += (s.sxx - sxx).powi(2) + 2.0 * s.sxy.powi(2) + (s.syy - syy).powi(2);
            ns += sxx * sxx + syy * syy;
        }
    }
    ((eu / nu2).sqrt(), (es / ns).sqrt())
}

fn check_orders<T: Real>(op: Operator) {
    let e: Vec<(f64, f64)> = [32, 64, 128].iter().map(|&n| taylor_green_errors::<T>(op, n)).collect();
    for w in e.windows(2) {
        let ou = (w[0].0 / w[1].0).log2();
        let os = (w[0].1 / w[1].1).log2();
        assert!((1.8..=2.2).contains(&ou), "{} {}: u order {ou:.3} from errors {e:?}", op.name(), T::NAME);
        assert!((1.8..=2.2).contains(&os), "{} {}: sigma order {os:.3} from errors {e:?}", op.name(), T::NAME);
    }
    eprintln!("taylor-green {} {}: errors (u, sigma) at N=32,64,128: {e:?}", op.name(), T::NAME);
}

#[test]
fn taylor_green_second_order_bgk_f64() {
    check_orders::<f64>(Operator::Bgk);
    // The reference value for a correct f64 BGK at N = 32.
    let (eu, _) = taylor_green_errors::<f64>(Operator::Bgk, 32);
    assert!((eu - 4.9e-3).abs() < 0.3e-3, "N=32 error {eu:.3e}, reference 4.9e-3");
}

#[test]
fn taylor_green_second_order_trt_f64() {
    check_orders::<f64>(OPERATORS[1]);
}

#[test]
fn taylor_green_second_order_mrt_f64() {
    check_orders::<f64>(Operator::Mrt);
}

#[test]
fn taylor_green_second_order_bgk_f32_shifted() {
    check_orders::<f32>(Operator::Bgk);
}

#[test]
fn taylor_green_second_order_trt_f32_shifted() {
    check_orders::<f32>(OPERATORS[1]);
}

#[test]
fn taylor_green_second_order_mrt_f32_shifted() {
    check_orders::<f32>(Operator::Mrt);
}

/// Shifted f32 storage reproduces f64 to about four digits (N = 64).
#[test]
fn shifted_f32_matches_f64() {
    for op in OPERATORS {
        let a = taylor_green_errors::<f32>(op, 64).0;
        let b = taylor_green_errors::<f64>(op, 64).0;
        assert!((a - b).abs() < 1e-3 * b.max(1e-6) + 1e-7, "{}: f32 {a:.6e} vs f64 {b:.6e}", op.name());
    }
}

/// The non-equilibrium-moment stress agrees with the finite-difference stress (two-lattice
/// scheme: the in-place one does not keep the pre-collision populations).
#[test]
fn stress_neq_cross_checks_finite_differences() {
    for op in OPERATORS {
        let n = 64;
        let cfg = LatticeConfig::new(n, 0.8).with_operator(op);
        let mut in_place = Lattice::<f64>::new(cfg).unwrap();
        in_place.run(2).unwrap();
        assert!(in_place.stress_neq().is_none());
        let mut lat = Lattice::<f64>::new(cfg.with_streaming(Streaming::TwoLattice)).unwrap();
        lat.set_equilibrium(|ix, iy| flows::taylor_green(n, 1, 0.02, ix, iy));
        lat.run(200).unwrap();
        let f = lat.fields();
        let (sxx, sxy, syy) = lat.stress_neq().unwrap();
        let norm: f64 = f.sxx.iter().map(|v| v * v).sum::<f64>().sqrt();
        let diff: f64 = (0..n * n)
            .map(|k| (sxx[k] - f.sxx[k]).powi(2) + (sxy[k] - f.sxy[k]).powi(2) + (syy[k] - f.syy[k]).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(diff / norm < 5e-3, "{}: relative difference {:.3e}", op.name(), diff / norm);
    }
}

fn noisy<T: Real>(op: Operator, n: usize) -> Lattice<T> {
    let mut lat = Lattice::<T>::new(LatticeConfig::new(n, 0.6).with_operator(op)).unwrap();
    lat.set_equilibrium(|ix, iy| {
        let (_, ux, uy) = flows::grid_noise(n, 0.02, 7, ix, iy);
        (1.0 + 0.5 * ux, ux, uy)
    });
    lat
}

#[test]
fn mass_and_momentum_conserved_without_force() {
    for op in OPERATORS {
        let mut lat = noisy::<f64>(op, 24);
        let (m0, p0) = lat.totals();
        lat.run(300).unwrap();
        let (m1, p1) = lat.totals();
        assert!((m1 - m0).abs() < 1e-11, "{}: mass {m0} -> {m1}", op.name());
        assert!((p1[0] - p0[0]).abs() < 1e-12 && (p1[1] - p0[1]).abs() < 1e-12, "{}: {p0:?} -> {p1:?}", op.name());
        let mut lat = noisy::<f32>(op, 24);
        let (m0, p0) = lat.totals();
        lat.run(300).unwrap();
        let (m1, p1) = lat.totals();
        assert!((m1 - m0).abs() < 1e-4, "{} f32: mass {m0} -> {m1}", op.name());
        assert!((p1[0] - p0[0]).abs() < 1e-5 && (p1[1] - p0[1]).abs() < 1e-5, "{} f32: {p0:?} -> {p1:?}", op.name());
    }
}

#[test]
fn uniform_body_force_grows_momentum_as_f_t() {
    for op in OPERATORS {
        let n = 16;
        let (fx, fy) = (1e-5, -2e-5);
        let mut lat = noisy::<f64>(op, n);
        lat.set_body_force(fx, fy);
        let nodes = (n * n) as f64;
        let (_, p0) = lat.totals();
        for t in 1..=200u64 {
            lat.step_once().unwrap();
            let (_, p) = lat.totals();
            let want = [p0[0] + nodes * fx * t as f64, p0[1] + nodes * fy * t as f64];
            assert!((p[0] - want[0]).abs() < 1e-12 && (p[1] - want[1]).abs() < 1e-12, "{} step {t}", op.name());
        }
    }
}

#[test]
fn guard_stops_on_nan_and_keeps_last_good_state() {
    let mut lat = noisy::<f64>(Operator::Bgk, 12);
    lat.run(5).unwrap();
    let good = lat.snapshot();
    // Direction 4 is c = (0, −1): the NaN streams from node (3, 7) into node (3, 6).
    lat.poke(3, 7, 4, f64::NAN);
    match lat.step_once() {
        Err(Error::Unstable { step: 6, ix: 3, iy: 6, kind: Instability::NotFinite }) => {}
        other => panic!("expected a NaN failure at step 6, node (3, 6): {other:?}"),
    }
    assert_eq!(lat.step(), 5);
    // Only the poked population differs from the good state; every moment stays finite.
    let f = lat.fields();
    assert!(f.rho.iter().enumerate().all(|(k, v)| v.is_finite() || k == 7 * 12 + 3));
    lat.restore(&good).unwrap();
    lat.step_once().unwrap();
}

#[test]
fn guard_reports_negative_density_and_mach() {
    let mut lat = Lattice::<f32>::new(LatticeConfig::new(8, 0.7)).unwrap();
    lat.step_once().unwrap();
    lat.poke(2, 1, 0, -3.0);
    assert!(matches!(
        lat.step_once(),
        Err(Error::Unstable { step: 2, ix: 2, iy: 1, kind: Instability::NegativeDensity { .. } })
    ));
    let mut cfg = LatticeConfig::new(8, 0.7);
    cfg.max_mach = 0.3;
    let mut lat = Lattice::<f64>::new(cfg).unwrap();
    lat.set_equilibrium(|ix, iy| (1.0, if (ix, iy) == (5, 6) { 0.2 } else { 0.0 }, 0.0));
    match lat.step_once() {
        Err(Error::Unstable { step: 0, ix: 5, iy: 6, kind: Instability::Mach { mach, limit } }) => {
            assert!((mach - 0.2 * 3f64.sqrt()).abs() < 1e-12 && limit == 0.3);
        }
        other => panic!("expected a Mach failure: {other:?}"),
    }
}

#[test]
fn result_independent_of_thread_count() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut lat = noisy::<f32>(Operator::Trt { magic: 3.0 / 16.0 }, 256);
            lat.run(8).unwrap();
            (lat.snapshot(), lat.fields())
        })
    };
    let (one, three) = (run(1), run(3));
    assert!(one.0 == three.0, "1 and 3 threads: populations differ");
    assert!(one.1 == three.1, "1 and 3 threads: fields differ");
}

fn fluid_config(precision: Precision, collision: Collision) -> FluidConfig {
    FluidConfig { nodes: 20, precision, collision, ..FluidConfig::default() }
}

#[test]
fn point_force_adds_f_dt_of_momentum_in_scene_units() {
    let (side, dt) = (5.0, 1e-3);
    let mut fluid = Fluid::new(&fluid_config(Precision::F64, Collision::Bgk), side, dt).unwrap();
    fluid.add_force(1.3, 4.9, 2.0, -1.0).unwrap();
    assert_eq!(fluid.momentum(), [0.0, 0.0]);
    // The step that applies F carries half of F dt (Guo's half-force), the next one all of it.
    fluid.step().unwrap();
    let p = fluid.momentum();
    assert!((p[0] - 1.0 * dt).abs() < 1e-15 && (p[1] + 0.5 * dt).abs() < 1e-15, "{p:?}");
    fluid.step().unwrap();
    let p = fluid.momentum();
    assert!((p[0] - 2.0 * dt).abs() < 1e-15 && (p[1] + 1.0 * dt).abs() < 1e-15, "{p:?}");
}

#[test]
fn dipoles_conserve_momentum() {
    for precision in [Precision::F64, Precision::F32] {
        for collision in [Collision::Bgk, Collision::Trt, Collision::Mrt] {
            let mut fluid = Fluid::new(&fluid_config(precision, collision), 5.0, 1e-3).unwrap();
            for s in 0..50 {
                let (x, y, th) = (1.0 + 0.05 * s as f64, 2.0, 0.1 * s as f64);
                let (ex, ey) = (th.cos(), th.sin());
                fluid.add_force(x + 0.25 * ex, y + 0.25 * ey, 0.5 * ex, 0.5 * ey).unwrap();
                fluid.add_force(x - 0.25 * ex, y - 0.25 * ey, -0.5 * ex, -0.5 * ey).unwrap();
                fluid.step().unwrap();
            }
            let p = fluid.momentum();
            // f64: round-off of the sum. f32: the populations' rounding, ~1e-5 of one arm's impulse.
            let tol = if precision == Precision::F64 { 1e-15 } else { 1e-8 };
            assert!(p[0].abs() < tol && p[1].abs() < tol, "{precision:?} {collision:?}: {p:?}");
            let s = fluid.sample(1.5, 2.0).unwrap();
            assert!(s.ux.abs() > 0.0 && s.sxy.is_finite());
        }
    }
}

#[test]
fn checkpoint_resume_is_bit_exact() {
    for precision in [Precision::F64, Precision::F32] {
        let mut a = Fluid::new(&fluid_config(precision, Collision::Trt), 5.0, 1e-3).unwrap();
        for _ in 0..10 {
            a.add_force(2.0, 2.0, 1.0, 0.5).unwrap();
            a.step().unwrap();
        }
        a.add_force(3.0, 1.0, -0.3, 0.0).unwrap();
        let bytes = a.snapshot().to_bytes();
        let snap = lbm::FluidSnapshot::from_bytes(&bytes).unwrap();
        assert!(snap == a.snapshot());
        assert!(lbm::FluidSnapshot::from_bytes(&bytes[..bytes.len() - 3]).is_err());
        let mut b = Fluid::new(&fluid_config(precision, Collision::Trt), 5.0, 1e-3).unwrap();
        b.restore(&snap).unwrap();
        for _ in 0..10 {
            a.step().unwrap();
            b.step().unwrap();
        }
        assert!(a.snapshot() == b.snapshot(), "{precision:?}: snapshots differ");
        assert!(a.fields_table(10) == b.fields_table(10), "{precision:?}: fields differ");
    }
}

#[test]
fn sampling_nearest_and_bilinear() {
    let cfg = FluidConfig { nodes: 32, ..FluidConfig::default() };
    let side = 8.0;
    let mut fluid = Fluid::new(&cfg, side, 1e-3).unwrap();
    let n = 32;
    fluid.set_equilibrium(|_, iy| flows::shear_wave(n, 1, 0.01, 0, iy));
    let dx = side / n as f64;
    // At a node both agree; halfway between rows bilinear is the mean of the two.
    let a = fluid.sample(3.0 * dx, 5.0 * dx).unwrap();
    let b = fluid.sample_bilinear(3.0 * dx, 5.0 * dx).unwrap();
    assert!((a.ux - b.ux).abs() < 1e-12 && (a.sxy - b.sxy).abs() < 1e-9);
    let lo = fluid.sample(0.0, 5.0 * dx).unwrap();
    let hi = fluid.sample(0.0, 6.0 * dx).unwrap();
    let mid = fluid.sample_bilinear(0.0, 5.5 * dx).unwrap();
    assert!((mid.ux - 0.5 * (lo.ux + hi.ux)).abs() < 1e-12);
    // Periodic wrap: x = side is node 0.
    assert_eq!(fluid.nearest_node(side, -1e-12).unwrap(), (0, 0));
    assert!(fluid.sample(f64::NAN, 0.0).is_err());
    // u_x = U sin(ky): σ_xy = ρν ∂y u_x, ω = −∂y u_x, with centred differences.
    let u = fluid.units();
    let k = std::f64::consts::TAU / n as f64;
    let fd = (k * 6.0).sin() - (k * 4.0).sin();
    let dudy_lb = 0.01 * 0.5 * fd;
    let rho_lb = a.rho / cfg.density;
    let want_sxy = u.stress_from_lattice(rho_lb * u.nu_lb * dudy_lb);
    assert!((a.sxy - want_sxy).abs() < 1e-9 * want_sxy.abs(), "{} vs {want_sxy}", a.sxy);
    assert!((a.vorticity + u.rate_from_lattice(dudy_lb)).abs() < 1e-9 * a.vorticity.abs());
}

#[test]
fn rejects_tau_at_or_below_half() {
    assert!(Lattice::<f64>::new(LatticeConfig::new(8, 0.5)).is_err());
    let cfg = FluidConfig { viscosity: 1e-12, ..FluidConfig::default() };
    assert!(Fluid::new(&cfg, 10.0, 1e-3).is_ok());
    assert!(matches!(Fluid::new(&cfg, 10.0, -1.0), Err(Error::Invalid { .. })));
}
