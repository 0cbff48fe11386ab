//! Criterion: one particle step (evaluate + advance) for the paper scene and 10⁴
//! particles at the same density, with and without fluid.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use particles::Simulation;
use shared::Scene;

fn scene(count: usize, fluid: bool) -> Scene {
    let mut s = Scene::embedded_default();
    s.particles.count = count;
    s.domain.side = (count as f64).sqrt();
    match (&mut s.fluid, fluid) {
        (Some(f), true) => f.nodes = (4.0 * s.domain.side).round() as usize,
        (_, false) => s.fluid = None,
        (None, true) => unreachable!("the paper scene has a fluid"),
    }
    s.validate().unwrap();
    s
}

fn bench_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("step");
    for count in [100usize, 10_000] {
        for fluid in [false, true] {
            let scene = scene(count, fluid);
            let mut sim = Simulation::new(&scene).unwrap();
            for _ in 0..20 {
                sim.step().unwrap();
            }
            let id = BenchmarkId::new(if fluid { "fluid" } else { "no_fluid" }, count);
            group.bench_function(id, |b| b.iter(|| sim.step().unwrap()));
        }
    }
    group.finish();
}

fn bench_kernel(c: &mut Criterion) {
    let p = particles::PairParams::new(&shared::scene::ForceConfig::default());
    let pts: Vec<[f64; 2]> = (0..1024).map(|k| [0.4 + 2.5 * (k as f64 / 1024.0), 0.1]).collect();
    c.bench_function("pair_force x1024", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for r in &pts {
                acc += particles::pair_force(std::hint::black_box(*r), [1.0, 0.0], [0.6, 0.8], &p)[0];
            }
            acc
        })
    });
}

criterion_group!(benches, bench_step, bench_kernel);
criterion_main!(benches);
