//! `topology`: persistence diagrams (and optionally the loss) of weighted graphs.
//!
//! Stage mode (no `--edges`): reads `pairs` and `edges` from `--out DIR`, writes
//! `persistence` there. Edge-list mode: reads `--edges FILE` (CSV or Parquet, columns
//! `i, j, w`, optional `step`, `nodes`), writes `DIR/persistence.parquet`, and prints a
//! JSON summary per step with `--summary` and the loss with `--loss`.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use shared::Scene;
use shared::tables::PersistenceTable;
use topology::{LossConfig, LossWorkspace, PersistenceOptions, Workspace, io, stage, summarise};

#[derive(Parser, Debug)]
#[command(name = "topology", version, about = "Persistent homology (H0, H1) of weighted flag complexes")]
struct Args {
    /// Scene file (default: the embedded paper scene).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Run directory (stage mode) or output directory (edge-list mode).
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// Edge list to analyse instead of the run directory's tables.
    #[arg(long)]
    edges: Option<PathBuf>,
    /// Node count of every graph (default: the `nodes` column, else max id + 1).
    #[arg(long)]
    nodes: Option<usize>,
    /// Min-max normalise the weights per step (otherwise they must lie in [0, 1]).
    #[arg(long)]
    normalise: bool,
    /// Keep zero-length bars in the table (default: the scene's `topology.keep_zero_length`).
    #[arg(long)]
    keep_zero_length: bool,
    /// Print a JSON summary per step (Betti curves, lifetimes, counts above ε).
    #[arg(long)]
    summary: bool,
    /// Print the loss L_topo per step (weights taken as raw and min-max normalised).
    #[arg(long)]
    loss: bool,
    /// Run label written to the table.
    #[arg(long, default_value = "input")]
    run: String,
}

fn main() {
    if let Err(e) = run(Args::parse()) {
        eprintln!("error: {}", format!("{e:#}").replace('\n', " "));
        std::process::exit(1);
    }
}

fn run(args: Args) -> Result<()> {
    let scene = match &args.scene {
        Some(p) => Scene::load(p)?,
        None => Scene::embedded_default(),
    };
    let Some(path) = &args.edges else {
        println!("{}: {}", stage::NAME, stage::run(&scene, &args.out)?);
        return Ok(());
    };
    let mut graphs = io::read_edge_list(path, args.nodes)?;
    if args.normalise {
        for g in &mut graphs {
            let raw = std::mem::take(&mut g.w);
            topology::normalise(&raw, &mut g.w).map_err(|e| e.at_step(g.step))?;
        }
    }
    let options = PersistenceOptions { keep_zero_length: args.keep_zero_length || scene.topology.keep_zero_length };
    let config = LossConfig { epsilon: scene.topology.epsilon, ..LossConfig::default() };
    let bar = ProgressBar::new(graphs.len() as u64)
        .with_style(ProgressStyle::with_template("{bar:40} {pos}/{len} steps {elapsed}")?);
    let results: Vec<_> = graphs
        .par_iter()
        .map_init(
            || (Workspace::new(), LossWorkspace::default()),
            |(ws, lws), g| {
                let d = ws.compute(g.as_ref(), &options).map_err(|e| e.at_step(g.step))?;
                let loss =
                    if args.loss { Some(lws.loss(g.as_ref(), &config).map_err(|e| e.at_step(g.step))?) } else { None };
                bar.inc(1);
                Ok::<_, topology::Error>((d, loss))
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
    let out = shared::stage::table_path(&args.out, "persistence");
    let prov = shared::stage::provenance(stage::NAME, env!("CARGO_PKG_VERSION"), &scene, &[path])?;
    shared::io::write_table(&out, &table, &prov).with_context(|| format!("writing {}", out.display()))?;
    eprintln!("wrote {} bars of {} steps to {}", table.step.len(), graphs.len(), out.display());
    Ok(())
}
