//! The command line of `cargo xtask ablation`: one subcommand per mode (`run`, the
//! default, `slurm`, `prepare`, `run-row`, `aggregate`), and the flag forms of the same
//! modes (`--emit-slurm DIR`, `--prepare --manifest F`, `--run-row K --manifest F`,
//! `--aggregate DIR`) that the Slurm files and the README use.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail, ensure};
use shared::Scene;
use shared::scene::RunSpec;

use super::plan::manifest_dir;
use super::{
    DATA_DIR, REPORT, RunStatus, SCENE, Timing, aggregate, data_inputs, data_is_current, emit_slurm, plan,
    prepare_data, read_manifest, run_local, run_one, trainer, write_plan,
};

/// Shown after `xtask ablation --help`.
const FLAG_FORMS: &str = "Without a subcommand, `xtask ablation [OPTIONS]` is `xtask ablation run [OPTIONS]`. \
The flag forms `--emit-slurm DIR`, `--prepare --manifest FILE`, `--run-row K --manifest FILE` and `--aggregate DIR` \
are the subcommands `slurm`, `prepare`, `run-row` and `aggregate` (the Slurm job files use them).";

/// `cargo xtask ablation` arguments: a subcommand, or `run`'s options and the flag forms.
#[derive(Debug, Clone, Default, clap::Args)]
#[command(args_conflicts_with_subcommands = true, after_help = FLAG_FORMS)]
pub struct AblationArgs {
    /// What to do (default: `run`).
    #[command(subcommand)]
    pub command: Option<AblationCommand>,
    /// `run`'s options, for `xtask ablation` without a subcommand.
    #[command(flatten)]
    pub run: RunArgs,
    /// Flag form of `slurm DIR`.
    #[arg(long, value_name = "DIR", hide = true, conflicts_with_all = ["out", "run_row", "aggregate", "prepare"])]
    pub emit_slurm: Option<PathBuf>,
    /// Flag form of `run-row K` (with `--manifest`).
    #[arg(
        long,
        value_name = "K",
        hide = true,
        requires = "manifest",
        conflicts_with_all = ["scene", "seeds", "out", "aggregate", "prepare"]
    )]
    pub run_row: Option<usize>,
    /// The manifest of `--run-row` and `--prepare`.
    #[arg(long, value_name = "FILE", hide = true)]
    pub manifest: Option<PathBuf>,
    /// Flag form of `prepare` (with `--manifest`).
    #[arg(long, hide = true, requires = "manifest", conflicts_with_all = ["scene", "seeds", "out", "aggregate"])]
    pub prepare: bool,
    /// Flag form of `aggregate DIR`.
    #[arg(long, value_name = "DIR", hide = true, conflicts_with_all = ["scene", "seeds", "out"])]
    pub aggregate: Option<PathBuf>,
}

/// The modes of `cargo xtask ablation`.
#[derive(Debug, Clone, clap::Subcommand)]
pub enum AblationCommand {
    /// Run every condition here, `--jobs` at a time, skipping finished runs, then
    /// aggregate (the default).
    Run(RunArgs),
    /// Write the manifest, the scene and Slurm job files into DIR, which becomes the jobs'
    /// output folder; run nothing.
    #[command(alias = "emit-slurm")]
    Slurm {
        /// Folder on a file system the cluster's nodes share.
        #[arg(value_name = "DIR")]
        dir: PathBuf,
        #[command(flatten)]
        plan: PlanArgs,
    },
    /// Simulate the data tables of a manifest (the Slurm job before the array).
    Prepare(ManifestArg),
    /// Run row K of a manifest (a Slurm array task); the data must be prepared.
    RunRow {
        /// Manifest row (0-based).
        #[arg(value_name = "K")]
        row: usize,
        #[command(flatten)]
        manifest: ManifestArg,
    },
    /// Aggregate the runs in DIR (an output folder) into metrics.parquet, statistics.csv
    /// and report.md.
    Aggregate {
        /// Output folder holding `manifest.csv` and `scene.toml`.
        #[arg(value_name = "DIR")]
        dir: PathBuf,
    },
}

/// The scene and the seeds: what the manifest is expanded from.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct PlanArgs {
    /// Scene file; default: the embedded `data/scenes/paper.toml`.
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Seeds per condition (overrides `ablation.seeds`).
    #[arg(long)]
    pub seeds: Option<usize>,
}

/// `run` options.
#[derive(Debug, Clone, clap::Args)]
pub struct RunArgs {
    #[command(flatten)]
    pub plan: PlanArgs,
    /// Runs trained at the same time by the local runner.
    #[arg(long, default_value_t = 1)]
    pub jobs: usize,
    /// Output folder; default `out/<scene name>/ablation`.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

impl Default for RunArgs {
    fn default() -> Self {
        Self { plan: PlanArgs::default(), jobs: 1, out: None }
    }
}

/// A manifest written by `run` or `slurm`.
#[derive(Debug, Clone, clap::Args)]
pub struct ManifestArg {
    /// Manifest file; its folder is the output folder and holds `scene.toml`.
    #[arg(long, value_name = "FILE")]
    pub manifest: PathBuf,
}

impl AblationArgs {
    /// The mode these arguments select: the subcommand, else the flag form, else `run`.
    pub fn command(&self) -> Result<AblationCommand> {
        if let Some(command) = &self.command {
            return Ok(command.clone());
        }
        if let Some(dir) = &self.aggregate {
            return Ok(AblationCommand::Aggregate { dir: dir.clone() });
        }
        if let Some(manifest) = &self.manifest {
            let manifest = ManifestArg { manifest: manifest.clone() };
            if self.prepare {
                return Ok(AblationCommand::Prepare(manifest));
            }
            let row = self.run_row.context("--manifest needs --run-row K or --prepare")?;
            return Ok(AblationCommand::RunRow { row, manifest });
        }
        if let Some(dir) = &self.emit_slurm {
            return Ok(AblationCommand::Slurm { dir: dir.clone(), plan: self.run.plan.clone() });
        }
        Ok(AblationCommand::Run(self.run.clone()))
    }
}

impl PlanArgs {
    /// The scene (the embedded paper scene by default) and its runs.
    fn resolve(&self) -> Result<(Scene, Vec<RunSpec>)> {
        let scene = Scene::load_or_default(self.scene.as_deref())?;
        let runs = plan(&scene, self.seeds)?;
        Ok((scene, runs))
    }
}

/// The command.
pub fn run(args: &AblationArgs) -> Result<()> {
    match args.command()? {
        AblationCommand::Run(a) => run_here(&a),
        AblationCommand::Slurm { dir, plan } => slurm(&dir, &plan),
        AblationCommand::Prepare(m) => prepare(&m.manifest),
        AblationCommand::RunRow { row, manifest } => run_row(row, &manifest.manifest),
        AblationCommand::Aggregate { dir } => {
            // Rows may still be running (each holds its own row's lock); the aggregate
            // files are written by one process at a time.
            let _lock = shared::lock::RunLock::acquire(&dir)?;
            let agg = aggregate(&dir, Timing::default())?;
            let ok = agg.rows.iter().filter(|(_, f)| *f == super::Found::Ok).count();
            eprintln!("ablation: aggregated {ok} of {} runs; report in {}", agg.rows.len(), dir.join(REPORT).display());
            Ok(())
        }
    }
}

fn no_trainer() -> anyhow::Error {
    anyhow::anyhow!(
        "no trainer: the ablation needs the pinn trainer, which is not plugged in yet (xtask::ablation::trainer \
         returns None)"
    )
}

fn run_here(args: &RunArgs) -> Result<()> {
    let (scene, runs) = args.plan.resolve()?;
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from("out").join(&scene.name).join("ablation"));
    let _lock = shared::lock::RunLock::acquire(&out)?;
    let Some(trainer) = trainer() else {
        write_plan(&out, &scene, &runs)?;
        return Err(no_trainer());
    };
    let local = run_local(trainer, &scene, args.plan.seeds, &out, args.jobs)?;
    let count = |f: fn(&RunStatus) -> bool| local.outcomes.iter().filter(|o| f(&o.status)).count();
    let ran = count(|s| *s == RunStatus::Ran);
    let skipped = count(|s| *s == RunStatus::Skipped);
    let failed = count(|s| matches!(s, RunStatus::Failed(_)));
    eprintln!(
        "ablation: {} runs: {ran} ran, {skipped} skipped, {failed} failed; wall time {:.1} s; report in {}",
        runs.len(),
        local.wall_seconds,
        out.join(REPORT).display()
    );
    ensure!(failed == 0, "{failed} of {} runs failed (listed in {})", runs.len(), out.join(REPORT).display());
    Ok(())
}

fn slurm(dir: &Path, plan: &PlanArgs) -> Result<()> {
    let (scene, runs) = plan.resolve()?;
    let bin = crate::workspace_root().join("target/release/xtask");
    emit_slurm(dir, &scene, &runs, &bin)?;
    eprintln!(
        "ablation: {} runs; manifest, scene and Slurm scripts in {} (submit with {}/submit.sh after \
         `cargo build --release -p xtask`)",
        runs.len(),
        dir.display(),
        dir.display()
    );
    Ok(())
}

/// A manifest's output folder, its rows and its scene.
fn open_manifest(manifest: &Path) -> Result<(PathBuf, Vec<RunSpec>, Scene)> {
    let out = manifest_dir(manifest);
    let runs = read_manifest(manifest)?;
    let scene = Scene::load(out.join(SCENE))?;
    Ok((out, runs, scene))
}

fn prepare(manifest: &Path) -> Result<()> {
    let (out, _, scene) = open_manifest(manifest)?;
    let _lock = shared::lock::RunLock::acquire(&out.join(DATA_DIR))?;
    let started = Instant::now();
    prepare_data(&scene, &out.join(DATA_DIR))?;
    eprintln!("ablation: data in {} ({:.1} s)", out.join(DATA_DIR).display(), started.elapsed().as_secs_f64());
    Ok(())
}

fn run_row(k: usize, manifest: &Path) -> Result<()> {
    let (out, runs, scene) = open_manifest(manifest)?;
    let run =
        runs.get(k).with_context(|| format!("--run-row {k}: {} has rows 0..{}", manifest.display(), runs.len()))?;
    ensure!(
        data_is_current(&scene, &out.join(DATA_DIR)),
        "the data in {} is missing or not up to date with {}: run `xtask ablation --prepare --manifest {}` first",
        out.join(DATA_DIR).display(),
        out.join(SCENE).display(),
        manifest.display()
    );
    let trainer = trainer().ok_or_else(no_trainer)?;
    // A Slurm task writes only its own row's folder, so rows run side by side.
    let _lock = shared::lock::RunLock::acquire(&out.join(run.dir()))?;
    let inputs = data_inputs(&out.join(DATA_DIR))?;
    let outcome = run_one(trainer, &scene, &out, &inputs, run)?;
    match outcome.status {
        RunStatus::Skipped => eprintln!("ablation: row {k} ({}) is finished, skipped", run.dir()),
        RunStatus::Ran => eprintln!("ablation: row {k} ({}) ran in {:.1} s", run.dir(), outcome.seconds),
        RunStatus::Failed(m) => bail!("row {k} ({}) failed: {m}", run.dir()),
    }
    Ok(())
}
