//! The `topology` command: persistence diagrams (and optionally the loss) of weighted
//! graphs.
//!
//! Stage mode (no `--edges`): reads `pairs` and `edges` from the run directory, writes
//! `persistence` there. Edge-list mode: reads `--edges FILE` (CSV or Parquet, columns
//! `i, j, w`, optional `step`, `nodes`), writes `<out>/persistence.parquet`, and prints a
//! JSON line per step with `--summary` and the loss with `--loss`.

use std::path::PathBuf;

use anyhow::Context;
use clap::Parser;
use rayon::prelude::*;
use shared::cli::{SceneArgs, progress};
use shared::tables::PersistenceTable;

use crate::{LossConfig, LossWorkspace, PersistenceOptions, Workspace, io, stage, summarise};

/// Persistent homology (H0, H1) of weighted flag complexes.
#[derive(Debug, Parser)]
#[command(name = "topology", version, about)]
pub struct Args {
    /// `--scene` and `--out`.
    #[command(flatten)]
    pub common: SceneArgs,
    /// Edge list to analyse instead of the run directory's tables.
    #[arg(long)]
    pub edges: Option<PathBuf>,
    /// Node count of every graph (default: the `nodes` column, else max id + 1).
    #[arg(long)]
    pub nodes: Option<usize>,
    /// Min-max normalise the weights per step (otherwise they must lie in [0, 1]).
    #[arg(long)]
    pub normalise: bool,
    /// Keep zero-length bars in the table (default: the scene's `topology.keep_zero_length`).
    #[arg(long)]
    pub keep_zero_length: bool,
    /// Print a JSON summary per step (Betti curves, lifetimes, counts above ε).
    #[arg(long)]
    pub summary: bool,
    /// Print the loss L_topo per step (weights taken as raw and min-max normalised).
    #[arg(long)]
    pub loss: bool,
    /// Run label written to the table.
    #[arg(long, default_value = "input")]
    pub run: String,
}

/// Runs the command; returns what is left to print after the per-step JSON lines.
pub fn run(args: Args) -> anyhow::Result<String> {
    let (scene, out) = args.common.resolve()?;
    let Some(path) = &args.edges else {
        let _lock = shared::lock::RunLock::acquire(&out)?;
        return Ok(format!("{}: {}", stage::NAME, stage::run(&scene, &out)?));
    };
    // Read (and check the memory estimate) before the lock creates the run directory.
    let mut graphs = io::read_edge_list(path, args.nodes)?;
    let _lock = shared::lock::RunLock::acquire(&out)?;
    if args.normalise {
        for g in &mut graphs {
            let raw = std::mem::take(&mut g.w);
            crate::normalise(&raw, &mut g.w).map_err(|e| e.at_step(g.step))?;
        }
    }
    let options = PersistenceOptions { keep_zero_length: args.keep_zero_length || scene.topology.keep_zero_length };
    let config = LossConfig { epsilon: scene.topology.epsilon, ..LossConfig::default() };
    let bar = progress("topology", graphs.len() as u64);
    let results: Vec<_> = graphs
        .par_iter()
        .map_init(
            || (Workspace::new(), LossWorkspace::default()),
            |(ws, lws), g| {
                let d = ws.compute(g.as_ref(), &options).map_err(|e| e.at_step(g.step))?;
                let loss =
                    if args.loss { Some(lws.loss(g.as_ref(), &config).map_err(|e| e.at_step(g.step))?) } else { None };
                bar.inc(1);
                Ok::<_, crate::Error>((d, loss))
            },
        )
        .collect();
    bar.finish_and_clear();
    let mut table = PersistenceTable::default();
    for (g, r) in graphs.iter().zip(results) {
        let (d, loss) = r?;
        io::push_bars(&mut table, &args.run, g.step, &d);
        if args.summary {
            println!("{}", serde_json::json!({ "step": g.step, "summary": summarise(&d, config.epsilon, 100) }));
        }
        if let Some(l) = loss {
            println!("{}", serde_json::json!({ "step": g.step, "loss": l.value, "l0": l.l0, "l1": l.l1 }));
        }
    }
    let table_out = shared::stage::table_path(&out, "persistence");
    let prov = shared::stage::provenance(stage::NAME, env!("CARGO_PKG_VERSION"), &scene, &[path])?;
    shared::io::write_table(&table_out, &table, &prov).with_context(|| format!("writing {}", table_out.display()))?;
    eprintln!("wrote {} bars of {} steps to {}", table.step.len(), graphs.len(), table_out.display());
    Ok(String::new())
}
