//! Pair-force models in the dynamics, rollouts and their observables: the ground truth
//! through the model interface equals `simulate` bit for bit; g(r) of an ideal gas is 1;
//! MSD of ballistic and diffusive motion across the periodic boundary; every way a
//! rollout becomes unstable is detected and named; the comparison of two rollouts.

mod common;

use particles::model::{ModelError, ModelOutput, PairForceModel, ParticleForce, Scaled, StepInput};
use particles::observables::{CompareOptions, compare, msd, orientation_autocorrelation, pair_correlation};
use particles::rollout::{Frame, InstabilityKind, RolloutOptions, Trajectory, rollout};
use particles::run::{RunOptions, simulate, simulate_with_model};
use particles::{Error, GroundTruth};
use shared::Scene;

fn free_scene(m: usize, side: f64, v0: f64, d_t: f64, d_r: f64) -> Scene {
    let mut s = Scene { seed: 99, ..Default::default() };
    s.domain.side = side;
    s.particles.count = m;
    s.particles.v0 = v0;
    s.particles.init_min_distance = 0.0;
    s.force.epsilon = 0.0;
    s.force.amplitude = 0.0;
    s.force.cutoff = 0.4 * side;
    s.noise.translational = d_t;
    s.noise.rotational = d_r;
    s.time.dt = 0.01;
    s.time.steps = 200;
    s.record.start = 0;
    s.validate().unwrap();
    s
}

#[test]
fn ground_truth_through_the_model_interface_equals_simulate_bit_for_bit() {
    let scene = common::tiny();
    assert!(scene.fluid.is_some());
    let plain = simulate(&scene, &RunOptions::default(), &mut |_, _| {}).unwrap();
    let mut model = GroundTruth::new(&scene);
    let with = simulate_with_model(&scene, &RunOptions::default(), &mut model, &mut |_, _| {}).unwrap();
    assert_eq!(plain.tables, with.tables);
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let (a, b) = (&plain.tables.particles, &with.tables.particles);
    assert_eq!(bits(&a.x), bits(&b.x));
    assert_eq!(bits(&a.f_x), bits(&b.f_x));
    assert_eq!(bits(&plain.tables.pairs.fx), bits(&with.tables.pairs.fx));
    assert_eq!(bits(&plain.tables.fields.sxy), bits(&with.tables.fields.sxy));
}

/// The ground-truth pairs plus γ v0 e_i as a learned per-particle force.
struct PropulsionHead {
    inner: GroundTruth,
    kind: ParticleForce,
    gamma_v0: f64,
}

impl PairForceModel for PropulsionHead {
    fn name(&self) -> String {
        "propulsion head".into()
    }
    fn particle_force(&self) -> ParticleForce {
        self.kind
    }
    fn evaluate(&mut self, input: &StepInput<'_>, out: &mut ModelOutput) -> Result<(), ModelError> {
        self.inner.evaluate(input, out)?;
        for i in 0..input.ex.len() {
            out.particle_f[0][i] = self.gamma_v0 * input.ex[i];
            out.particle_f[1][i] = self.gamma_v0 * input.ey[i];
        }
        Ok(())
    }
}

#[test]
fn per_particle_forces_replace_or_add_to_the_analytic_propulsion() {
    let mut scene = common::tiny();
    scene.fluid = None; // no traction, so replacing γ v0 e by itself changes nothing
    let plain = simulate(&scene, &RunOptions::default(), &mut |_, _| {}).unwrap();
    let gamma_v0 = scene.particles.friction * scene.particles.v0;
    let mut head = PropulsionHead { inner: GroundTruth::new(&scene), kind: ParticleForce::ReplaceAnalytic, gamma_v0 };
    let replaced = simulate_with_model(&scene, &RunOptions::default(), &mut head, &mut |_, _| {}).unwrap();
    assert_eq!(plain.tables.particles.x, replaced.tables.particles.x);
    assert_eq!(plain.tables.particles.f_prop_x, replaced.tables.particles.f_prop_x);
    // Added on top, the propulsion doubles.
    head.kind = ParticleForce::AddToAnalytic;
    let added = simulate_with_model(&scene, &RunOptions::default(), &mut head, &mut |_, _| {}).unwrap();
    let (p, q) = (&plain.tables.particles, &added.tables.particles);
    assert_eq!(p.f_prop_x[0] * 2.0, q.f_prop_x[0]);
    assert_ne!(p.x[p.x.len() - 1], q.x[q.x.len() - 1]);
}

#[test]
fn pair_correlation_of_an_ideal_gas_is_one() {
    // 3000 uniform points in a box of side 40, 10 frames, 20 bins on [0, 15).
    let mut state = 0x9e3779b97f4a7c15u64;
    let mut uniform = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let side = 40.0;
    let frames: Vec<Frame> = (0..10)
        .map(|k| {
            let x: Vec<f64> = (0..3000).map(|_| side * uniform()).collect();
            let y: Vec<f64> = (0..3000).map(|_| side * uniform()).collect();
            Frame { step: k, xu: x.clone(), yu: y.clone(), x, y, theta: vec![0.0; 3000] }
        })
        .collect();
    let refs: Vec<&Frame> = frames.iter().collect();
    let g = pair_correlation(&refs, side, 15.0, 20).unwrap();
    for b in 0..20 {
        // Poisson counts: |count − expected| < 5 √expected.
        let z = (g.counts[b] as f64 - g.expected[b]) / g.expected[b].sqrt();
        assert!(z.abs() < 5.0, "bin {b} r = {}: g = {} (z = {z})", g.r[b], g.g[b]);
    }
    let mean = g.g.iter().sum::<f64>() / 20.0;
    assert!((mean - 1.0).abs() < 0.01, "mean g = {mean}");
    // A crystal is not an ideal gas: the same test fails on a square lattice.
    let lattice: Vec<f64> = (0..1600).map(|k| (k % 40) as f64 + 0.5).collect();
    let lattice_y: Vec<f64> = (0..1600).map(|k| (k / 40) as f64 + 0.5).collect();
    let f =
        Frame { step: 0, xu: lattice.clone(), yu: lattice_y.clone(), x: lattice, y: lattice_y, theta: vec![0.0; 1600] };
    let g = pair_correlation(&[&f], side, 15.0, 20).unwrap();
    assert!(g.g.iter().any(|v| (v - 1.0).abs() > 0.5), "{:?}", g.g);
    assert!(pair_correlation(&refs, side, 20.0, 20).is_err(), "r_max must be below L/2");
}

#[test]
fn ballistic_msd_is_v0_t_squared_across_the_periodic_boundary() {
    // No noise, no interactions: straight lines at v0 = 4 in a box of side 4, crossing it
    // twice in 200 steps of 0.01 (|F| dt/γ = 0.04 stays below the guard's 0.05).
    let scene = free_scene(50, 4.0, 4.0, 0.0, 0.0);
    let r = rollout(&scene, None, &RolloutOptions { every: 20, ..Default::default() }).unwrap();
    assert!(r.instability.is_none());
    let t = &r.trajectory;
    assert_eq!(t.frames.len(), 11);
    let m = msd(t);
    for (k, v) in m.iter().enumerate() {
        let exact = (4.0 * t.time(k)).powi(2);
        assert!((v - exact).abs() <= 1e-9 * exact.max(1.0), "frame {k}: {v} vs {exact}");
    }
    assert!(t.frames.last().unwrap().x.iter().all(|&x| (0.0..4.0).contains(&x)), "wrapped positions stay in the box");
    assert!(orientation_autocorrelation(t).iter().all(|&c| c == 1.0));
}

#[test]
fn diffusive_msd_is_4_d_t_and_orientations_decorrelate_as_exp_minus_d_r_t() {
    let (m, d_t, d_r) = (2000, 0.5, 1.0);
    let scene = free_scene(m, 3.0, 0.0, d_t, d_r);
    let r = rollout(&scene, None, &RolloutOptions { every: 50, ..Default::default() }).unwrap();
    let t = &r.trajectory;
    let (msds, c) = (msd(t), orientation_autocorrelation(t));
    for k in 1..t.frames.len() {
        let time = t.time(k);
        // Per particle |Δr|²/(4 D t) is χ²₂/2: mean 1, sd 1; per-particle cos has sd ≤ 1/√2.
        let z = (msds[k] / (4.0 * d_t * time) - 1.0) * (m as f64).sqrt();
        assert!(z.abs() < 5.0, "t = {time}: MSD {} vs {} (z = {z})", msds[k], 4.0 * d_t * time);
        // Discrete Euler–Maruyama: ⟨cos⟩ = exp(−D_r t) exactly for Gaussian increments.
        let z = (c[k] - (-d_r * time).exp()) / (0.5 / m as f64).sqrt();
        assert!(z.abs() < 5.0, "t = {time}: C {} (z = {z})", c[k]);
    }
    assert!(4.0 * d_t * t.time(t.frames.len() - 1) > 1.5 * 1.5, "the rms displacement exceeds L/2");
}

struct Broken {
    kind: u8,
}

impl PairForceModel for Broken {
    fn name(&self) -> String {
        format!("broken {}", self.kind)
    }
    fn evaluate(&mut self, input: &StepInput<'_>, out: &mut ModelOutput) -> Result<(), ModelError> {
        if input.step < 30 {
            return Ok(()); // zero forces: fine
        }
        match self.kind {
            0 => out.pair_f.iter_mut().for_each(|f| *f = [f64::NAN, 0.0]),
            1 => out.pair_f.iter_mut().for_each(|f| *f = [1e6, 0.0]),
            2 => out.pair_f.truncate(1),
            _ => return Err("out of memory on the device".into()),
        }
        Ok(())
    }
}

#[test]
fn every_kind_of_instability_is_detected_and_named() {
    let scene = common::tiny();
    let options = RolloutOptions { steps: Some(100), every: 10, ..Default::default() };
    let r = rollout(&scene, Some(&mut Broken { kind: 0 }), &options).unwrap();
    let i = r.instability.unwrap();
    assert_eq!((i.kind, i.step), (InstabilityKind::NonFinite, 30), "{}", i.message);
    assert!(i.message.contains("too large for the steric core"), "{}", i.message);
    assert_eq!(r.steps_run, 30);
    assert!(r.trajectory.frames.iter().all(|f| f.x.iter().chain(&f.xu).all(|v| v.is_finite())));
    let i = rollout(&scene, Some(&mut Broken { kind: 1 }), &options).unwrap().instability.unwrap();
    assert_eq!((i.kind, i.step), (InstabilityKind::StericGuard, 30), "{}", i.message);
    assert!(i.message.contains("try time.dt"), "{}", i.message);
    // A threshold below the propulsion force trips at once.
    let strict = RolloutOptions { max_force: Some(0.5), ..options.clone() };
    let i = rollout(&scene, None, &strict).unwrap().instability.unwrap();
    assert_eq!((i.kind, i.step), (InstabilityKind::Threshold, 0), "{}", i.message);
    assert!(i.message.contains("max_force"), "{}", i.message);
    // Contract violations and model errors are errors, not instabilities, naming the model.
    let e = rollout(&scene, Some(&mut Broken { kind: 2 }), &options).unwrap_err();
    assert!(matches!(e, Error::Model { step: 30, .. }), "{e}");
    assert!(e.to_string().contains("`broken 2` at step 30: returned 1 pair forces"), "{e}");
    let e = rollout(&scene, Some(&mut Broken { kind: 3 }), &options).unwrap_err();
    assert_eq!(e.to_string(), "pair-force model `broken 3` at step 30: out of memory on the device");
}

#[test]
fn comparison_is_zero_against_itself_and_drifts_for_a_wrong_force() {
    let mut scene = common::tiny();
    scene.time.steps = 300;
    let options = RolloutOptions { every: 20, ..Default::default() };
    let reference = rollout(&scene, None, &options).unwrap();
    let same = rollout(&scene, Some(&mut GroundTruth::new(&scene)), &options).unwrap();
    let cmp = CompareOptions::for_side(scene.domain.side);
    let c = compare(&reference, &same, &cmp).unwrap();
    assert_eq!(c.rows.len(), 16);
    assert!(c.rows.iter().all(|r| r.position_rms == 0.0 && r.g_rms_difference == 0.0 && r.msd_relative_error == 0.0));
    assert!(c.instability.is_none() && c.stable_steps == 300);
    let mut wrong = Scaled { inner: GroundTruth::new(&scene), factor: 1.5 };
    let drifted = rollout(&scene, Some(&mut wrong), &options).unwrap();
    let c = compare(&reference, &drifted, &cmp).unwrap();
    assert_eq!(c.rows[0].position_rms, 0.0);
    let last = c.last().unwrap();
    assert!(last.position_rms > 1e-3 && last.g_rms_difference > 0.0, "{last:?}");
    assert!(c.rows.windows(2).all(|w| w[1].position_rms >= 0.5 * w[0].position_rms));
    assert_eq!(c.to_csv().lines().count(), 17);
}

#[test]
fn unwrapping_a_recorded_table_agrees_with_the_rollout() {
    let scene = common::tiny();
    let out = simulate(&scene, &RunOptions::default(), &mut |_, _| {}).unwrap();
    let table = Trajectory::from_particles(&out.tables.particles, scene.domain.side, scene.time.dt).unwrap();
    let r = rollout(&scene, None, &RolloutOptions { every: 20, ..Default::default() }).unwrap();
    let first = table.frames[0].step;
    let k0 = r.trajectory.frames.iter().position(|f| f.step == first).unwrap();
    for (k, f) in table.frames.iter().enumerate() {
        let g = &r.trajectory.frames[k0 + k];
        assert_eq!(f.step, g.step);
        for i in 0..f.x.len() {
            let (a, b) = (f.xu[i] - table.frames[0].xu[i], g.xu[i] - r.trajectory.frames[k0].xu[i]);
            assert!((a - b).abs() < 1e-9, "step {} particle {i}: {a} vs {b}", f.step);
        }
    }
    // Too sparse a record to unwrap is refused, naming the step.
    let mut sparse = out.tables.particles.clone();
    let n = scene.particles.count;
    for v in sparse.vx.iter_mut().skip(n) {
        *v = 1e6;
    }
    let e = Trajectory::from_particles(&sparse, scene.domain.side, scene.time.dt).unwrap_err();
    assert!(e.to_string().contains("record more often"), "{e}");
}
