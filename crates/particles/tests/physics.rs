//! Newton's third law per step, the recorded drift and velocity, fluid momentum under
//! dipole forcing, thread-count independence, checkpoint/resume, and the too-large time
//! step.

mod common;

use particles::run::{RunOptions, simulate};
use particles::{Error, ParticleState, Simulation};

#[test]
fn pair_forces_sum_to_zero_per_step_and_rebuild_the_interaction_force() {
    let scene = common::tiny();
    let mut sim = Simulation::new(&scene).unwrap();
    for _ in 0..150 {
        sim.evaluate().unwrap();
        let e = &sim.eval;
        let scale: f64 = e.pair_f.iter().map(|f| f[0].abs() + f[1].abs()).sum::<f64>().max(1.0);
        let total = [e.f_int[0].iter().sum::<f64>(), e.f_int[1].iter().sum::<f64>()];
        assert!(total[0].abs() < 1e-14 * scale && total[1].abs() < 1e-14 * scale, "step {}: {total:?}", e.step);
        sim.advance().unwrap();
    }
    // The recorded pairs rebuild the recorded f_int of every particle.
    let out = simulate(&scene, &RunOptions::default(), &mut |_, _| {}).unwrap();
    let (p, q) = (&out.tables.particles, &out.tables.pairs);
    let n = scene.particles.count;
    let mut rows = 0;
    for (k, &step) in p.step.iter().enumerate().step_by(n) {
        let mut f = vec![[0.0f64; 2]; n];
        for r in 0..q.step.len() {
            if q.step[r] == step {
                let (i, j) = (q.i[r] as usize, q.j[r] as usize);
                assert!(i < j);
                f[i][0] += q.fx[r];
                f[i][1] += q.fy[r];
                f[j][0] -= q.fx[r];
                f[j][1] -= q.fy[r];
                rows += 1;
            }
        }
        let sum = f.iter().fold([0.0, 0.0], |a, v| [a[0] + v[0], a[1] + v[1]]);
        assert!(sum[0].abs() < 1e-12 && sum[1].abs() < 1e-12);
        for i in 0..n {
            assert!((f[i][0] - p.f_int_x[k + i]).abs() < 1e-12 && (f[i][1] - p.f_int_y[k + i]).abs() < 1e-12);
            // The label is the sum of its terms (no observation noise in tiny).
            let fx = p.f_int_x[k + i] + p.f_prop_x[k + i] + p.f_hyd_x[k + i];
            assert_eq!(fx, p.f_x[k + i]);
        }
    }
    assert_eq!(rows, q.step.len());
}

/// The tiny scene recording every step, with γ_t ≠ 1 (so F/γ_t differs from F) and
/// observation noise on the labels (which the drift must not see).
fn every_step_scene(translational: f64) -> shared::Scene {
    let mut scene = common::tiny();
    scene.particles.friction = 2.5;
    scene.noise.observation_noise = 0.1;
    scene.noise.translational = translational;
    scene.time.steps = 40;
    scene.record.start = 0;
    scene.record.every = 1;
    scene.validate().unwrap();
    scene
}

/// The row at step n records the step n → n + 1: drift = F/γ_t + u with F = f_int +
/// f_prop + f_hyd the exact force at state n (not the noisy label f_x), and vx = Δr/dt of
/// that step; so vx − drift is the Brownian step √(2 D_t/dt) ξ, and with D_t = 0,
/// vx = drift and r(n + 1) − r(n) = drift(n) dt (minimum image).
#[test]
fn the_drift_is_the_noise_free_velocity_of_the_step_that_follows() {
    let close = |a: f64, b: f64, scale: f64| (a - b).abs() <= 1e-12 * scale.max(f64::MIN_POSITIVE);
    for translational in [0.01, 0.0] {
        let scene = every_step_scene(translational);
        let p = simulate(&scene, &RunOptions::default(), &mut |_, _| {}).unwrap().tables.particles;
        let n = scene.particles.count;
        let gamma = scene.particles.friction;
        assert_eq!(p.step.len(), 41 * n);
        let (mut label_gap, mut max_u) = (0.0f64, 0.0f64);
        let mut noise = Vec::new();
        for k in 0..p.step.len() {
            let f = [p.f_int_x[k] + p.f_prop_x[k] + p.f_hyd_x[k], p.f_int_y[k] + p.f_prop_y[k] + p.f_hyd_y[k]];
            let (u, drift, v) = ([p.ux[k], p.uy[k]], [p.drift_x[k], p.drift_y[k]], [p.vx[k], p.vy[k]]);
            for a in 0..2 {
                let want = f[a] / gamma + u[a];
                assert!(close(drift[a], want, (f[a] / gamma).abs() + u[a].abs()), "row {k}: {drift:?} vs {want}");
                noise.push(v[a] - drift[a]);
                if translational == 0.0 {
                    assert!(close(v[a], drift[a], drift[a].abs()), "row {k}: v {v:?}, drift {drift:?}");
                }
                max_u = max_u.max(u[a].abs());
            }
            label_gap = label_gap.max((p.f_x[k] / gamma + u[0] - drift[0]).abs());
        }
        // The fluid term and the observation noise are really there (so the checks above see them).
        assert!(max_u > 0.0, "no fluid velocity at the particles");
        assert!(label_gap > 1e-3, "the drift follows the noisy label");
        if translational > 0.0 {
            // vx − drift is the Brownian step / dt: N(0, 2 D_t/dt) per component.
            let m = noise.len() as f64;
            let sd = (noise.iter().map(|z| z * z).sum::<f64>() / m).sqrt();
            let want = (2.0 * translational / scene.time.dt).sqrt();
            assert!((sd - want).abs() <= 5.0 * want / (2.0 * m).sqrt(), "sd {sd}, want {want} over {m}");
        } else {
            // Which step: vx(n) dt is the displacement from step n to step n + 1 (up to the
            // rounding of the wrapped positions), and is far from the one from n − 1 to n.
            let side = scene.domain.side;
            let tol = 16.0 * f64::EPSILON * side;
            let image = |d: f64| d - side * (d / side).round();
            let (mut after, mut before) = (0.0f64, 0.0f64);
            for k in n..p.step.len() - n {
                let next = [image(p.x[k + n] - p.x[k]), image(p.y[k + n] - p.y[k])];
                let prev = [image(p.x[k] - p.x[k - n]), image(p.y[k] - p.y[k - n])];
                let v = [p.vx[k], p.vy[k]];
                for a in 0..2 {
                    after = after.max((next[a] - v[a] * scene.time.dt).abs());
                    before = before.max((prev[a] - v[a] * scene.time.dt).abs());
                }
            }
            eprintln!("|Δr − v dt|: step after {after:e}, step before {before:e} (tolerance {tol:e})");
            assert!(after <= tol, "v(n) dt differs from r(n + 1) − r(n) by {after:e}");
            assert!(before > 1e3 * tol, "v(n) dt also matches r(n) − r(n − 1) ({before:e}): the test cannot tell");
        }
    }
}

#[test]
fn dipoles_alone_conserve_fluid_momentum() {
    let mut scene = common::tiny();
    if let Some(f) = &mut scene.fluid {
        f.dipole_strength = 2.0;
        f.substeps = 2;
    }
    let mut sim = Simulation::new(&scene).unwrap();
    let mut max: f64 = 0.0;
    let mut moved = 0.0;
    for _ in 0..200 {
        sim.step().unwrap();
        let fl = sim.fluid.as_ref().unwrap();
        let p = fl.momentum();
        max = max.max(p[0].abs()).max(p[1].abs());
        moved = fl.fields().ux.iter().map(|u| u.abs()).fold(moved, f64::max);
    }
    assert_eq!(sim.fluid.as_ref().unwrap().lattice_steps(), 100);
    // The dipoles do stir the fluid, yet the total momentum stays at round-off.
    assert!(moved > 1e-4, "fluid did not move: max |u| = {moved}");
    assert!(max < 1e-12, "total momentum drifted to {max}");
}

#[test]
fn same_seed_same_tables_with_one_and_two_threads() {
    // 10^4 particles: above every parallel threshold (particle chunks, pair search, lattice rows).
    let scene = common::dense(10_000, 20, true);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| simulate(&scene, &RunOptions::default(), &mut |_, _| {}).unwrap().tables)
    };
    let one = run(1);
    let two = run(2);
    assert_eq!(one.particles.step.len(), 3 * 10_000);
    assert!(!one.fields.step.is_empty());
    assert!(one == two, "tables differ between 1 and 2 threads");
}

#[test]
fn a_resumed_run_writes_the_same_tables_bit_for_bit() {
    let mut scene = common::tiny();
    scene.time.steps = 90;
    scene.record.start = 10;
    scene.record.every = 10;
    if let Some(f) = &mut scene.fluid {
        f.substeps = 3; // stop in the middle of a lattice step
    }
    let whole = simulate(&scene, &RunOptions::default(), &mut |_, _| {}).unwrap().tables;
    let dir = tempfile::tempdir().unwrap();
    let ckpt = dir.path().join("run.ckpt");
    let opts = RunOptions { checkpoint: Some(ckpt.clone()), resume: true, stop_after: Some(37), ..Default::default() };
    let first = simulate(&scene, &opts, &mut |_, _| {}).unwrap();
    assert_eq!(first.stopped_at, Some(37));
    let opts = RunOptions { stop_after: None, ..opts };
    let second = simulate(&scene, &opts, &mut |_, _| {}).unwrap();
    assert_eq!(second.resumed_from, 37);
    assert_eq!(second.steps_run, 90 - 37);
    assert!(second.tables == whole, "resumed tables differ from the uninterrupted run");
    // A checkpoint of another scene is refused.
    let mut other = scene.clone();
    other.seed += 1;
    assert!(matches!(simulate(&other, &opts, &mut |_, _| {}), Err(Error::Checkpoint { .. })));
}

#[test]
fn an_overlap_is_reported_with_a_suggested_time_step_and_the_state_is_kept() {
    let mut scene = common::tiny();
    scene.particles.count = 3;
    scene.fluid = None;
    // Two particles 0.3 a apart: the WCA force would fling them across the box.
    let state = ParticleState { step: 5, x: vec![1.0, 1.15, 4.0], y: vec![1.0, 1.0, 4.0], theta: vec![0.0, 1.0, 2.0] };
    let mut sim = Simulation::with_state(&scene, state.clone()).unwrap();
    match sim.step() {
        Err(Error::TimeStepTooLarge { step, displacement, limit, suggested_dt, dt, .. }) => {
            assert_eq!(step, 5);
            assert!(displacement > limit);
            assert!(suggested_dt < dt && suggested_dt > 0.0);
        }
        other => panic!("expected TimeStepTooLarge, got {other:?}"),
    }
    assert_eq!(sim.state, state, "the last good state is kept");
    let msg = sim.step().unwrap_err().to_string();
    assert!(msg.contains("time.dt") && msg.contains("try time.dt"), "{msg}");
}

#[test]
fn a_time_step_beyond_the_steric_bound_is_refused_up_front() {
    let mut scene = common::tiny();
    scene.time.dt = 0.02;
    scene.fluid = None;
    match Simulation::new(&scene) {
        Err(Error::StericBound { suggested_dt, stable_dt, .. }) => {
            assert!(suggested_dt < stable_dt && stable_dt < 0.02)
        }
        other => panic!("expected StericBound, got {other:?}"),
    }
}

#[test]
fn a_run_that_explodes_stops_with_the_last_good_checkpoint() {
    // dt just under the static bound with a strong drive: particles pushed deep into
    // each other's cores overshoot. The run must stop cleanly, never write NaN.
    let mut scene = common::dense(400, 400, false);
    scene.particles.v0 = 20.0;
    scene.time.dt = 5e-3;
    let bound = particles::DynamicsParams::new(&scene).steric_bound().unwrap();
    scene.time.dt = 0.9 * bound.stable_dt;
    let dir = tempfile::tempdir().unwrap();
    let ckpt = dir.path().join("last.ckpt");
    let opts = RunOptions { checkpoint: Some(ckpt.clone()), ..Default::default() };
    match simulate(&scene, &opts, &mut |_, _| {}) {
        Err(Error::TimeStepTooLarge { step, suggested_dt, .. }) => {
            eprintln!("stopped at step {step}, suggested dt {suggested_dt:e} (dt {:e})", scene.time.dt);
            assert!(step > 0, "the start has no overlaps: the explosion must come from the dynamics");
            assert!(suggested_dt < scene.time.dt);
            let c = particles::checkpoint::Checkpoint::read(&ckpt).unwrap();
            assert_eq!(c.state.step, step);
            assert!(c.state.x.iter().chain(&c.state.y).all(|v| v.is_finite()));
        }
        Ok(_) => panic!("expected the run to be stopped"),
        Err(e) => panic!("unexpected error {e}"),
    }
}
