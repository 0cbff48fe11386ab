//! The stability map: where each collision operator blows up over τ and lattice Mach.
//!
//! Every (operator, flow, τ, Mach) run starts from a flow of amplitude U = Ma/√3 on an
//! N × N lattice and steps until the guard stops it or `steps` pass. Flows: the
//! Taylor–Green vortex and the doubly periodic shear layer (smooth), and grid-scale noise
//! (independent random velocities per node, the kind of field nearest-node forcing
//! injects). The guard's Mach limit is set to [`SweepConfig::guard_mach`] (above every
//! initial Mach), so a run fails only by the runaway growth of |u| that precedes negative
//! density and NaN. Runs are independent and run in parallel; the rows come back in a
//! fixed order, so the table does not depend on the thread count.

use std::io::Write;
use std::path::{Path, PathBuf};

use rayon::prelude::*;

use crate::collision::Operator;
use crate::error::{Error, Instability, Result};
use crate::flows;
use crate::lattice::{Lattice, LatticeConfig};

/// The flows of the sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SweepFlow {
    /// Taylor–Green vortex, one period per side, analytic pressure.
    TaylorGreen,
    /// Doubly periodic shear layer (Minion & Brown).
    ShearLayer,
    /// Grid-scale noise, seeded.
    Noise,
}

impl SweepFlow {
    /// Name in the table.
    pub fn name(&self) -> &'static str {
        match self {
            SweepFlow::TaylorGreen => "taylor_green",
            SweepFlow::ShearLayer => "shear_layer",
            SweepFlow::Noise => "noise",
        }
    }
}

/// What to sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepConfig {
    /// Nodes per side. Default 64.
    pub n: usize,
    /// Steps per run. Default 2000.
    pub steps: u64,
    /// Relaxation times, each > ½. Default 0.50001 … 1 (13 values, log-spaced in τ − ½).
    pub taus: Vec<f64>,
    /// Initial lattice Mach numbers Ma = U√3. Default 0.05, 0.1, …, 0.4.
    pub machs: Vec<f64>,
    /// Operators. Default BGK, TRT (Λ = 3/16), MRT.
    pub operators: Vec<Operator>,
    /// Flows. Default all three.
    pub flows: Vec<SweepFlow>,
    /// Guard limit on the lattice Mach number. Default 0.9.
    pub guard_mach: f64,
    /// Seed of the noise flow. Default 1.
    pub seed: u64,
}

impl Default for SweepConfig {
    fn default() -> Self {
        Self {
            n: 64,
            steps: 2000,
            taus: [1e-5, 3e-5, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 2e-2, 5e-2, 0.1, 0.2, 0.35, 0.5]
                .iter()
                .map(|d| 0.5 + d)
                .collect(),
            machs: (1..=8).map(|k| 0.05 * k as f64).collect(),
            operators: vec![Operator::Bgk, Operator::Trt { magic: 3.0 / 16.0 }, Operator::Mrt],
            flows: vec![SweepFlow::TaylorGreen, SweepFlow::ShearLayer, SweepFlow::Noise],
            guard_mach: 0.9,
            seed: 1,
        }
    }
}

impl SweepConfig {
    /// A small sweep for tests and a quick look (N = 24, 300 steps, 5 τ × 3 Mach).
    pub fn quick() -> Self {
        Self {
            n: 24,
            steps: 300,
            taus: vec![0.50001, 0.501, 0.51, 0.55, 0.8],
            machs: vec![0.05, 0.2, 0.4],
            ..Self::default()
        }
    }

    /// Number of runs.
    pub fn runs(&self) -> usize {
        self.taus.len() * self.machs.len() * self.operators.len() * self.flows.len()
    }
}

/// One run of the sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct StabilityRow {
    /// `bgk`, `trt` or `mrt`.
    pub operator: &'static str,
    /// Flow name.
    pub flow: &'static str,
    /// Relaxation time.
    pub tau: f64,
    /// Initial lattice Mach number.
    pub mach: f64,
    /// Nodes per side.
    pub n: usize,
    /// Steps attempted.
    pub steps: u64,
    /// The step whose state failed the guard, if any.
    pub fail_step: Option<u64>,
    /// What the guard found (`not_finite`, `negative_density`, `mach`), if anything.
    pub failure: Option<&'static str>,
    /// Largest lattice Mach |u|√3 of the last good state.
    pub final_mach: f64,
    /// True when every population of the last good state is finite (the guard's promise).
    pub final_finite: bool,
}

impl StabilityRow {
    /// True when the run completed.
    pub fn stable(&self) -> bool {
        self.fail_step.is_none()
    }
}

/// One run.
pub fn run_one(op: Operator, flow: SweepFlow, tau: f64, mach: f64, cfg: &SweepConfig) -> Result<StabilityRow> {
    let n = cfg.n;
    let u0 = mach / 3f64.sqrt();
    let lc = LatticeConfig { operator: op, max_mach: cfg.guard_mach, ..LatticeConfig::new(n, tau) };
    let mut lat = Lattice::<f64>::new(lc)?;
    let seed = cfg.seed;
    match flow {
        SweepFlow::TaylorGreen => lat.set_equilibrium(|ix, iy| flows::taylor_green(n, 1, u0, ix, iy)),
        SweepFlow::ShearLayer => lat.set_equilibrium(|ix, iy| flows::double_shear_layer(n, u0, ix, iy)),
        SweepFlow::Noise => lat.set_equilibrium(|ix, iy| flows::grid_noise(n, u0, seed, ix, iy)),
    }
    let (fail_step, failure) = match lat.run(cfg.steps) {
        Ok(()) => (None, None),
        Err(Error::Unstable { step, kind, .. }) => (
            Some(step),
            Some(match kind {
                Instability::NotFinite => "not_finite",
                Instability::NegativeDensity { .. } => "negative_density",
                Instability::Mach { .. } => "mach",
            }),
        ),
        Err(e) => return Err(e),
    };
    let final_mach = lat.max_speed() * 3f64.sqrt();
    let final_finite = (0..n).all(|iy| (0..n).all(|ix| lat.node_populations(ix, iy).iter().all(|g| g.is_finite())));
    Ok(StabilityRow {
        operator: op.name(),
        flow: flow.name(),
        tau,
        mach,
        n,
        steps: cfg.steps,
        fail_step,
        failure,
        final_mach,
        final_finite,
    })
}

/// Runs the whole sweep (in parallel over runs; rows in a fixed order).
pub fn sweep(cfg: &SweepConfig) -> Result<Vec<StabilityRow>> {
    sweep_with_progress(cfg, &|| {})
}

/// [`sweep`] calling `tick` after each run.
pub fn sweep_with_progress(cfg: &SweepConfig, tick: &(dyn Fn() + Sync)) -> Result<Vec<StabilityRow>> {
    let mut jobs = Vec::with_capacity(cfg.runs());
    for &op in &cfg.operators {
        for &flow in &cfg.flows {
            for &mach in &cfg.machs {
                for &tau in &cfg.taus {
                    jobs.push((op, flow, tau, mach));
                }
            }
        }
    }
    jobs.par_iter()
        .map(|&(op, flow, tau, mach)| {
            let r = run_one(op, flow, tau, mach, cfg);
            tick();
            r
        })
        .collect()
}

/// For each Mach number, the smallest τ from which every larger τ in the sweep survived
/// (None if even the largest τ failed), for one operator and flow.
pub fn boundary(rows: &[StabilityRow], operator: &str, flow: &str) -> Vec<(f64, Option<f64>)> {
    let mut machs: Vec<f64> =
        rows.iter().filter(|r| r.operator == operator && r.flow == flow).map(|r| r.mach).collect();
    machs.sort_by(f64::total_cmp);
    machs.dedup();
    machs
        .into_iter()
        .map(|m| {
            let mut runs: Vec<&StabilityRow> =
                rows.iter().filter(|r| r.operator == operator && r.flow == flow && r.mach == m).collect();
            runs.sort_by(|a, b| b.tau.total_cmp(&a.tau));
            let mut lowest = None;
            for r in runs {
                if !r.stable() {
                    break;
                }
                lowest = Some(r.tau);
            }
            (m, lowest)
        })
        .collect()
}

/// A few lines: per operator and flow, the lowest stable τ − ½ at each Mach.
pub fn summary(rows: &[StabilityRow]) -> String {
    let mut ops: Vec<&str> = rows.iter().map(|r| r.operator).collect();
    ops.dedup();
    ops.sort();
    ops.dedup();
    let mut flows: Vec<&str> = rows.iter().map(|r| r.flow).collect();
    flows.sort();
    flows.dedup();
    let mut out = String::from("lowest stable tau-1/2 per Mach (\"-\": none):\n");
    for op in &ops {
        for flow in &flows {
            let b = boundary(rows, op, flow);
            let cells: Vec<String> = b
                .iter()
                .map(|(m, t)| format!("Ma {m:.2}: {}", t.map_or("-".to_string(), |t| format!("{:.0e}", t - 0.5))))
                .collect();
            out.push_str(&format!("  {op} {flow:12} {}\n", cells.join(", ")));
        }
    }
    let escaped = rows.iter().filter(|r| !r.final_finite).count();
    out.push_str(&format!(
        "  runs {}, failed {}, non-finite last states {escaped}",
        rows.len(),
        rows.iter().filter(|r| !r.stable()).count()
    ));
    out
}

/// Writes the table as CSV (one row per run).
pub fn write_csv(rows: &[StabilityRow], path: &Path) -> Result<()> {
    let err = |e: std::io::Error| Error::Output { path: path.to_path_buf(), message: e.to_string() };
    let mut text = String::from(
        "operator,flow,tau,tau_minus_half,mach,n,steps,stable,fail_step,failure,final_mach,final_finite\n",
    );
    for r in rows {
        text.push_str(&format!(
            "{},{},{},{:e},{},{},{},{},{},{},{:.6},{}\n",
            r.operator,
            r.flow,
            r.tau,
            r.tau - 0.5,
            r.mach,
            r.n,
            r.steps,
            r.stable(),
            r.fail_step.map_or(String::new(), |s| s.to_string()),
            r.failure.unwrap_or(""),
            r.final_mach,
            r.final_finite
        ));
    }
    let (staged, mut file) = shared::io::StagedFile::create(path)?;
    file.write_all(text.as_bytes()).map_err(err)?;
    file.sync_all().map_err(err)?;
    staged.commit()?;
    Ok(())
}

/// Writes `stability.csv` and the chart `stability.svg` / `stability.png` into `dir`.
pub fn write(rows: &[StabilityRow], dir: &Path) -> Result<Vec<PathBuf>> {
    let csv = dir.join("stability.csv");
    write_csv(rows, &csv)?;
    let mut out = vec![csv];
    out.extend(crate::chart::stability_chart(rows, dir)?);
    Ok(out)
}
