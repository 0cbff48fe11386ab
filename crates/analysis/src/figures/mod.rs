//! The study's figures (model.md §9), drawn with plotters as PNG and SVG from the tables of
//! a run directory.
//!
//! | file stem | figure | needs |
//! |---|---|---|
//! | `fig1_descriptors` | Figure 1: assortativity, spectral gap, modularity against step | `descriptors` |
//! | `fig2a_snapshot` | Figure 2a at one step: orientations, pair forces, coarse-grained force field | `particles`, `edges`, `pair_predictions` (run `pinn`) or `pairs` |
//! | `fig2b_graph` | Figure 2b: the interaction graph at that step | `particles`, `edges` (+ `edge_metrics`, `node_metrics`) |
//! | `persistence_diagrams` | H0 and H1 diagrams, one panel per step (at most 12 steps) | `persistence` |
//! | `persistence_barcodes` | H0 and H1 barcodes, one panel per step (at most 6 steps) | `persistence` |
//! | `persistence_lifetimes` | bar lifetimes against step | `persistence` |
//! | `ablation_bars` | metrics per condition, mean ± sd over seeds, every seed as a dot | `ablation/metrics` |
//! | `ablation_lambda` | the λ_topo sweep of condition `full` | `ablation/metrics` |
//!
//! A figure whose tables are absent is not drawn; [`FigureSet::omitted`] says why, and
//! the report prints that reason. A table that exists but cannot be read is an error.
//!
//! plotters was chosen because it is pure Rust (no system libraries, builds offline),
//! writes both PNG and SVG from one drawing routine, and is already a dependency of the
//! lbm crate's stability chart.

mod ablation;
mod persistence;
mod series;
mod snapshot;
pub mod style;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use shared::Scene;
use shared::io::read_table;
use shared::stage::table_path;
use shared::tables::{
    DescriptorsTable, EdgeMetricsTable, EdgesTable, MetricsTable, NodeMetricsTable, PairPredictionsTable, PairsTable,
    ParticlesTable, PersistenceTable, Table,
};

pub use persistence::{PersistenceSummary, summarise_persistence};

use crate::error::{Error, Result};

/// Folder of the figures inside a run directory.
pub const FIGURES_DIR: &str = "figures";
/// Folder of the ablation study inside a run directory (its `metrics.parquet`).
pub const ABLATION_DIR: &str = "ablation";
/// Run label of the refined (PINN) predictions that Figure 2a prefers.
pub const PREDICTED_RUN: &str = "pinn";

/// The tables of one run directory that the figures and the report use; `None` where a
/// file is absent.
#[derive(Debug, Clone, Default)]
pub struct RunData {
    /// The run directory.
    pub dir: PathBuf,
    /// `scene.toml` (the resolved scene the pipeline wrote).
    pub scene: Option<Scene>,
    /// `particles`.
    pub particles: Option<ParticlesTable>,
    /// `pairs` (ground-truth pair forces).
    pub pairs: Option<PairsTable>,
    /// `edges`.
    pub edges: Option<EdgesTable>,
    /// `pair_predictions`.
    pub pair_predictions: Option<PairPredictionsTable>,
    /// `persistence`.
    pub persistence: Option<PersistenceTable>,
    /// `descriptors`.
    pub descriptors: Option<DescriptorsTable>,
    /// `node_metrics`.
    pub node_metrics: Option<NodeMetricsTable>,
    /// `edge_metrics`.
    pub edge_metrics: Option<EdgeMetricsTable>,
    /// `metrics` (Table 1).
    pub metrics: Option<MetricsTable>,
    /// `ablation/metrics` (one row per finished ablation run).
    pub ablation: Option<MetricsTable>,
}

fn optional<T: Table>(path: &Path) -> Result<Option<T>> {
    if path.exists() { Ok(Some(read_table(path)?)) } else { Ok(None) }
}

impl RunData {
    /// Reads every table the figures use from `dir` (absent files stay `None`).
    pub fn load(dir: &Path) -> Result<Self> {
        if !dir.is_dir() {
            return Err(Error::Output { path: dir.to_path_buf(), message: "run directory does not exist".into() });
        }
        let t = |name: &str| table_path(dir, name);
        let scene_path = dir.join("scene.toml");
        let scene = if scene_path.exists() { Some(Scene::load(&scene_path)?) } else { None };
        Ok(Self {
            dir: dir.to_path_buf(),
            scene,
            particles: optional(&t("particles"))?,
            pairs: optional(&t("pairs"))?,
            edges: optional(&t("edges"))?,
            pair_predictions: optional(&t("pair_predictions"))?,
            persistence: optional(&t("persistence"))?,
            descriptors: optional(&t("descriptors"))?,
            node_metrics: optional(&t("node_metrics"))?,
            edge_metrics: optional(&t("edge_metrics"))?,
            metrics: optional(&t("metrics"))?,
            ablation: optional(&table_path(&dir.join(ABLATION_DIR), "metrics"))?,
        })
    }

    /// The recorded steps of the `particles` table, ascending.
    pub fn steps(&self) -> Vec<u64> {
        let set: BTreeSet<u64> = self.particles.iter().flat_map(|p| p.step.iter().copied()).collect();
        set.into_iter().collect()
    }
}

/// Options of [`render`].
#[derive(Debug, Clone, Default)]
pub struct FigureOptions {
    /// Step of Figures 2a and 2b; default the last recorded step.
    pub step: Option<u64>,
}

/// One written figure.
#[derive(Debug, Clone)]
pub struct Figure {
    /// File stem (`fig1_descriptors`).
    pub stem: &'static str,
    /// Title as the report shows it.
    pub title: String,
    /// What it shows, with the data it came from.
    pub caption: String,
    /// The PNG file.
    pub png: PathBuf,
    /// The SVG file.
    pub svg: PathBuf,
    /// Size in pixels.
    pub size: (u32, u32),
}

/// A figure that was not drawn and why.
#[derive(Debug, Clone)]
pub struct Omitted {
    /// File stem it would have had.
    pub stem: &'static str,
    /// Why it was not drawn (the missing table).
    pub reason: String,
}

/// What [`render`] wrote.
#[derive(Debug, Clone, Default)]
pub struct FigureSet {
    /// The figures folder.
    pub dir: PathBuf,
    /// Figures written, in report order.
    pub figures: Vec<Figure>,
    /// Figures not drawn.
    pub omitted: Vec<Omitted>,
    /// The step of Figures 2a and 2b, if they were drawn.
    pub step: Option<u64>,
}

impl FigureSet {
    fn add(
        &mut self,
        stem: &'static str,
        title: &str,
        caption: String,
        size: (u32, u32),
        plot: &impl style::Plot,
    ) -> Result<()> {
        let (png, svg) = style::save(plot, &self.dir, stem, size)?;
        self.figures.push(Figure { stem, title: title.into(), caption, png, svg, size });
        Ok(())
    }

    fn omit(&mut self, stem: &'static str, reason: impl Into<String>) {
        self.omitted.push(Omitted { stem, reason: reason.into() });
    }
}

/// Renders every figure the run's tables allow into `<run dir>/figures/`.
pub fn render(run: &RunData, options: &FigureOptions) -> Result<FigureSet> {
    let mut set = FigureSet { dir: run.dir.join(FIGURES_DIR), ..FigureSet::default() };
    std::fs::create_dir_all(&set.dir).map_err(|e| Error::Output { path: set.dir.clone(), message: e.to_string() })?;
    series::figure1(run, &mut set)?;
    snapshot::figure2(run, options, &mut set)?;
    persistence::figures(run, &mut set)?;
    ablation::figures(run, &mut set)?;
    Ok(set)
}

/// The step Figures 2a/2b use: `requested` if recorded, else the last recorded step.
fn pick_step(steps: &[u64], requested: Option<u64>) -> Result<Option<u64>> {
    match requested {
        None => Ok(steps.last().copied()),
        Some(s) if steps.binary_search(&s).is_ok() => Ok(Some(s)),
        Some(s) => Err(Error::Config {
            key: "step",
            value: format!(
                "{s} (recorded: {} steps from {} to {})",
                steps.len(),
                steps.first().map_or("-".into(), u64::to_string),
                steps.last().map_or("-".into(), u64::to_string)
            ),
            limit: "must be a recorded step of the particles table",
        }),
    }
}

/// At most `k` items of `items`, evenly spaced, always with the first and the last.
fn evenly<T: Copy>(items: &[T], k: usize) -> Vec<T> {
    let k = k.max(2);
    if items.len() <= k.max(2) {
        return items.to_vec();
    }
    let n = items.len() - 1;
    let mut idx: Vec<usize> = (0..k).map(|r| (r * n + (k - 1) / 2) / (k - 1)).collect();
    idx.dedup();
    idx.into_iter().map(|i| items[i]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn evenly_spaced_keeps_the_ends() {
        let v: Vec<u32> = (0..60).collect();
        let e = evenly(&v, 12);
        assert_eq!(e.len(), 12);
        assert_eq!((e[0], e[11]), (0, 59));
        assert_eq!(evenly(&v[..5], 12), vec![0, 1, 2, 3, 4]);
    }

    #[test]
    fn an_unrecorded_step_is_an_error_naming_the_range() {
        let e = pick_step(&[200, 220], Some(210)).unwrap_err().to_string();
        assert!(e.contains("210") && e.contains("200") && e.contains("220"), "{e}");
        assert_eq!(pick_step(&[200, 220], None).unwrap(), Some(220));
    }
}
