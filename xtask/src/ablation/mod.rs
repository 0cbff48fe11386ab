//! `cargo xtask ablation`: the conditions × strengths × seeds study of model.md §8, run
//! locally or as a Slurm job array, with paired statistics of the full model against
//! every other condition.
//!
//! # Layout of the output folder (`--out`, default `out/<scene>/ablation`)
//!
//! ```text
//! manifest.csv        row,condition,lambda,seed,dir: one row per run
//! scene.toml          the resolved scene the runs use
//! data/               particles, pairs, fields, edges (the simulate and graph stages)
//! condition=full/lambda=0.05/seed=20261212/
//!     metrics.parquet the run's `metrics` table, provenance in the footer
//!     run.json        row, condition, λ, seed, status, seconds, start time
//!     error.txt       only when the run failed: the error
//! metrics.parquet     every finished run's rows concatenated (what the figures read)
//! statistics.csv      mean ± sd per condition/λ/metric, paired test against the full model
//! report.md           the same as tables, the missing and failed runs, the wall time
//! ```
//!
//! # The manifest
//!
//! [`plan()`] expands the scene ([`shared::scene::AblationConfig::runs`]): the full model
//! at every `ablation.lambdas` value, the other topological forms, EGNN only, EGNN +
//! refinement, and the L1, L0 and modularity penalties at each of their strengths, every
//! one with the seeds `scene.seed + k`, `k < seeds`. The local runner and the Slurm array
//! execute the same manifest: row K of `manifest.csv` is array task K.
//!
//! # Modules, in the order the study runs
//!
//! * `plan`: the manifest and `scene.toml`, written and read back.
//! * `data`: the training data, simulated once per study.
//! * `runner`: the [`Trainer`] interface and the runs, skipping finished ones.
//! * `aggregate`: each row's state, the reference and the paired statistics.
//! * `report`: `report.md`.
//! * `slurm`: the job files for a cluster.
//! * `cli`: the subcommands (`run`, `slurm`, `prepare`, `run-row`, `aggregate`) and the
//!   flag forms the Slurm files use.
//!
//! [`trainer`] returns the [`Trainer`] the command uses, the pinn crate's joint training;
//! any function with the signature of [`Trainer::train`] is a trainer, which is how the
//! tests drive the machinery with synthetic metrics.

mod aggregate;
mod cli;
mod data;
mod plan;
mod report;
mod runner;
mod slurm;

pub use aggregate::{
    Aggregate, Found, REGRESSION_METRICS, Statistic, TOPOLOGY_METRICS, Timing, aggregate, metric_value, statistics_csv,
};
pub use cli::{AblationArgs, AblationCommand, PlanArgs, RunArgs, run};
pub use data::{data_inputs, data_is_current, data_scene, data_stages, prepare_data};
pub use plan::{plan, write_plan};
pub use runner::{
    LocalRun, RunOutcome, RunRecord, RunStatus, Trainer, check_metrics, run_local, run_one, run_provenance, run_rows,
    trainer,
};
pub use shared::scene::{MANIFEST_HEADER, manifest_csv, read_manifest};
pub use slurm::{emit_slurm, slurm_files};

use runner::provenance_matches;

/// Name of the manifest file in the output folder.
pub const MANIFEST: &str = "manifest.csv";
/// Name of the resolved scene in the output folder.
pub const SCENE: &str = "scene.toml";
/// Folder of the simulated tables inside the output folder.
pub const DATA_DIR: &str = "data";
/// Name of a run's attempt record inside its folder.
pub const RUN_RECORD: &str = "run.json";
/// Name of a failed run's error inside its folder.
pub const ERROR_FILE: &str = "error.txt";
/// Stage name recorded in each run's provenance.
pub const STAGE: &str = "ablation";
/// Stage name of the concatenated `metrics.parquet`.
pub const AGGREGATE_STAGE: &str = "ablation-aggregate";
/// Name of the statistics table.
pub const STATISTICS: &str = "statistics.csv";
/// Name of the report.
pub const REPORT: &str = "report.md";
