//! Free active Brownian particles (no interactions, no fluid) against the exact results
//! of the discrete Euler–Maruyama scheme, q = exp(−D_r dt):
//!
//! ```text
//! ⟨cos(θ_n − θ_0)⟩ = qⁿ
//! MSD_n = 4 D_t n dt + v0² dt² [ n(1+q)/(1−q) − 2q(1−qⁿ)/(1−q)² ]
//! ```
//!
//! M independent particles, fixed seed, |z| < 5 at D_r t = 0.1, 1, 10 with z from the
//! sample standard deviation.

use particles::Simulation;
use shared::Scene;

fn free_scene(m: usize) -> Scene {
    let mut s = Scene { seed: 2024, ..Default::default() };
    s.domain.side = 100.0;
    s.particles.count = m;
    s.particles.v0 = 1.0;
    s.particles.init_min_distance = 0.0;
    s.force.epsilon = 0.0;
    s.force.amplitude = 0.0;
    s.noise.translational = 0.05;
    s.noise.rotational = 1.0;
    s.time.dt = 0.01;
    s.time.steps = 1000;
    s.record.start = 0;
    s.validate().unwrap();
    s
}

fn z_score(samples: &[f64], exact: f64) -> f64 {
    let m = samples.len() as f64;
    let mean = samples.iter().sum::<f64>() / m;
    let var = samples.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (m - 1.0);
    (mean - exact) / (var / m).sqrt()
}

#[test]
fn msd_and_orientation_match_the_discrete_euler_maruyama_results() {
    let m = 2000;
    let scene = free_scene(m);
    let mut sim = Simulation::new(&scene).unwrap();
    assert!(sim.fluid.is_none(), "a scene without [fluid] builds no lattice");
    let (dt, v0, d_t, d_r) = (scene.time.dt, scene.particles.v0, scene.noise.translational, scene.noise.rotational);
    let x0 = sim.state.x.clone();
    let y0 = sim.state.y.clone();
    let th0 = sim.state.theta.clone();
    let (mut ux, mut uy) = (x0.clone(), y0.clone());
    let lags = [10u64, 100, 1000]; // D_r t = 0.1, 1, 10
    let q = (-d_r * dt).exp();
    let mut worst: f64 = 0.0;
    for n in 1..=1000u64 {
        let (px, py) = (sim.state.x.clone(), sim.state.y.clone());
        sim.step().unwrap();
        assert!(sim.pairs().is_empty(), "a zero pair law runs no neighbour search");
        for i in 0..m {
            let d = sim.space().displacement([sim.state.x[i], sim.state.y[i]], [px[i], py[i]]);
            ux[i] += d[0];
            uy[i] += d[1];
        }
        if lags.contains(&n) {
            let nf = n as f64;
            let msd_exact = 4.0 * d_t * nf * dt
                + v0 * v0
                    * dt
                    * dt
                    * (nf * (1.0 + q) / (1.0 - q) - 2.0 * q * (1.0 - q.powi(n as i32)) / (1.0 - q).powi(2));
            let msd: Vec<f64> = (0..m).map(|i| (ux[i] - x0[i]).powi(2) + (uy[i] - y0[i]).powi(2)).collect();
            let cos: Vec<f64> = (0..m).map(|i| (sim.state.theta[i] - th0[i]).cos()).collect();
            let z_msd = z_score(&msd, msd_exact);
            let z_cos = z_score(&cos, q.powi(n as i32));
            eprintln!("lag n = {n} (D_r t = {:.1}): z_msd = {z_msd:+.3}, z_cos = {z_cos:+.3}", d_r * nf * dt);
            worst = worst.max(z_msd.abs()).max(z_cos.abs());
        }
    }
    assert!(worst < 5.0, "largest |z| = {worst}");
}

#[test]
fn a_wrong_formula_is_rejected_by_the_same_test() {
    // Guard against a test that cannot fail: the continuous-time MSD with v0 doubled
    // must give |z| far above 5 on the same data.
    let m = 2000;
    let scene = free_scene(m);
    let mut sim = Simulation::new(&scene).unwrap();
    let (x0, y0) = (sim.state.x.clone(), sim.state.y.clone());
    let (mut ux, mut uy) = (x0.clone(), y0.clone());
    for _ in 0..100 {
        let (px, py) = (sim.state.x.clone(), sim.state.y.clone());
        sim.step().unwrap();
        for i in 0..m {
            let d = sim.space().displacement([sim.state.x[i], sim.state.y[i]], [px[i], py[i]]);
            ux[i] += d[0];
            uy[i] += d[1];
        }
    }
    let t: f64 = 1.0;
    let wrong = 4.0 * 0.05 * t + 2.0 * 4.0 * (t - 1.0 + (-t).exp());
    let msd: Vec<f64> = (0..m).map(|i| (ux[i] - x0[i]).powi(2) + (uy[i] - y0[i]).powi(2)).collect();
    assert!(z_score(&msd, wrong).abs() > 20.0);
}
