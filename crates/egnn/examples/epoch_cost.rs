//! Training time per directed edge per epoch, one scene against another in one process:
//!
//! ```text
//! cargo run -p egnn --example epoch_cost -- SCENE RUN SCENE RUN ... [--epochs K] [--json PATH]
//! ```
//!
//! Each RUN is a run directory with the scene's `particles`, `pairs` and `edges` tables
//! (e.g. from `cargo xtask pipeline`, or `simulate` and `graph`). Every scene trains K
//! epochs (default 6, early stopping off, no checkpoint) with its own `[learning]` table,
//! so a scene over `learning.max_edges_per_batch` trains in tiles. Prints, per scene, the
//! median epoch time without the first epoch, the training and validation directed edges,
//! the time per training edge and its ratio to the first scene, and the process's peak RSS
//! after that scene; `--json` writes the same table as a reference result for
//! `cargo xtask bench-report`.

use std::path::Path;
use std::time::Instant;

use egnn::train::{TrainOptions, TrainingConfig, train};

/// Peak resident set size of this process so far, in MB (`VmHWM`, Linux; NaN elsewhere).
fn peak_rss_mb() -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<f64>().ok())
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (mut pairs, mut epochs, mut json) = (Vec::new(), 6usize, None);
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--epochs" => epochs = it.next().ok_or("--epochs needs a value")?.parse()?,
            "--json" => json = Some(it.next().ok_or("--json needs a path")?.clone()),
            _ => pairs.push(a.clone()),
        }
    }
    if pairs.is_empty() || pairs.len() % 2 != 0 || epochs < 2 {
        return Err("usage: epoch_cost SCENE RUN [SCENE RUN ...] [--epochs K >= 2] [--json PATH]".into());
    }
    let mut rows = Vec::new();
    let mut first = None;
    for pair in pairs.chunks(2) {
        let scene = shared::Scene::load(&pair[0])?;
        let data = egnn::SplitData::load(&scene, Path::new(&pair[1]))?;
        let edges = |idx: &[usize]| idx.iter().map(|&i| 2 * data.data.snapshots[i].pairs.len()).sum::<usize>();
        let (train_edges, validation_edges) = (edges(&data.split.train), edges(&data.split.validation));
        let mut config = TrainingConfig::from_scene(&scene);
        (config.epochs, config.patience) = (epochs, 0);
        let batch: Vec<&egnn::Snapshot> =
            data.split.train.iter().take(config.batch_size).map(|&i| &data.data.snapshots[i]).collect();
        let tiled = egnn::tile::plan(&batch, config.tiling.as_ref(), config.model.layers)?
            .map_or("whole snapshots".to_string(), |l| format!("{0}x{0} tiles", l.per_side));
        let mut times = Vec::new();
        let mut last = Instant::now();
        train(&data.data.snapshots, &data.split, &config, &TrainOptions::default(), &mut |r| {
            times.push(last.elapsed().as_secs_f64());
            last = Instant::now();
            eprintln!("{}: epoch {} {:.3} s", scene.name, r.epoch + 1, times[times.len() - 1]);
        })?;
        let mut later = times[1..].to_vec();
        later.sort_by(f64::total_cmp);
        let median = later[later.len() / 2];
        let per_edge = median / train_edges as f64 * 1e6;
        let ratio = per_edge / *first.get_or_insert(per_edge);
        let rss = peak_rss_mb();
        println!(
            "{}: {} training / {} validation directed edges ({tiled}), {median:.3} s per epoch (median of epochs 2..{epochs}), \
             {per_edge:.2} us per training edge ({ratio:.2}x the first), peak RSS {rss:.0} MB",
            scene.name, train_edges, validation_edges
        );
        rows.push(serde_json::json!([
            scene.name,
            train_edges,
            validation_edges,
            tiled,
            format!("{median:.3} s"),
            format!("{per_edge:.2} µs"),
            format!("{ratio:.2}"),
            format!("{rss:.0} MB"),
        ]));
    }
    if let Some(path) = json {
        let table = serde_json::json!({
            "title": "EGNN training time per directed edge per epoch (dev build, one process)",
            "command": format!("cargo run -p egnn --example epoch_cost -- {}", args.join(" ")),
            "columns": ["scene", "training edges", "validation edges", "batches", "epoch (median)",
                        "per training edge", "ratio", "peak RSS so far"],
            "rows": rows,
        });
        if let Some(dir) = Path::new(&path).parent() {
            std::fs::create_dir_all(dir)?;
        }
        std::fs::write(&path, serde_json::to_string_pretty(&table)?)?;
    }
    Ok(())
}
