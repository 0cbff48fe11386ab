//! Aggregation: reads every manifest row's result ([`Found`]), concatenates the finished
//! runs' metrics, picks the reference (the full model at `learning.lambda_topo`, or per
//! seed the λ of lowest validation loss with `"auto"`), and computes mean ± sd per
//! condition, λ and metric with a paired t-test against the reference ([`Statistic`]).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result, ensure};
use shared::io::{read_provenance, read_table, write_table};
use shared::provenance::{Provenance, file_hash};
use shared::scene::{Condition, RunSpec};
use shared::stage::table_path;
use shared::tables::MetricsTable;
use shared::{Scene, Table};

use super::{
    AGGREGATE_STAGE, DATA_DIR, ERROR_FILE, MANIFEST, REPORT, SCENE, STATISTICS, check_metrics, data_inputs,
    provenance_matches, read_manifest, report, run_provenance,
};

/// Regression metrics summarised in the report (columns of the `metrics` table).
pub const REGRESSION_METRICS: &[&str] = &["mse", "rmse", "mae", "median_ae", "mape", "max_error", "r2", "pair_r2"];
/// Topology-aware metrics summarised in the report.
pub const TOPOLOGY_METRICS: &[&str] = &[
    "h0_dominant_lifetime",
    "h1_mean_lifetime",
    "h1_median_lifetime",
    "h1_bars_above_eps",
    "spectral_gap",
    "triangles",
    "bottleneck_h0",
    "bottleneck_h1",
    "wasserstein_h0",
    "wasserstein_h1",
];

/// The state of one manifest row as the aggregation finds it.
#[derive(Debug, Clone, PartialEq)]
pub enum Found {
    /// Finished, provenance matching, metrics valid.
    Ok,
    /// `error.txt` exists: the message.
    Failed(String),
    /// `metrics.parquet` exists but is stale, unreadable or invalid: why.
    Invalid(String),
    /// Nothing there.
    Missing,
}

/// What [`aggregate`] found and wrote.
#[derive(Debug, Clone)]
pub struct Aggregate {
    /// Each manifest row and its state, in manifest order.
    pub rows: Vec<(RunSpec, Found)>,
    /// The statistics, one entry per condition/λ/metric.
    pub statistics: Vec<Statistic>,
    /// The report text.
    pub report: String,
}

/// Summary of one metric for one condition/λ over seeds, and its paired comparison
/// with the reference (the full model at `learning.lambda_topo`).
#[derive(Debug, Clone)]
pub struct Statistic {
    /// Condition.
    pub condition: Condition,
    /// λ or strength.
    pub lambda: f64,
    /// Metric (column of the `metrics` table).
    pub metric: &'static str,
    /// `regression` or `topology`.
    pub set: &'static str,
    /// Mean ± sd over the seeds with a value (None: no value).
    pub summary: Option<analysis::stats::MeanSd>,
    /// Paired test reference − this, over seeds where both have a value (None for the
    /// reference itself, or with fewer than two pairs).
    pub test: Option<analysis::stats::PairedTest>,
    /// Number of seeds where both have a value.
    pub pairs: usize,
}

/// The value of `metric` in row `k` (NaN when null).
pub fn metric_value(t: &MetricsTable, metric: &str, k: usize) -> Option<f64> {
    let col = match metric {
        "mse" => &t.mse,
        "rmse" => &t.rmse,
        "mae" => &t.mae,
        "median_ae" => &t.median_ae,
        "mape" => &t.mape,
        "max_error" => &t.max_error,
        "max_error_x" => &t.max_error_x,
        "max_error_y" => &t.max_error_y,
        "r2" => &t.r2,
        "pair_r2" => &t.pair_r2,
        "h0_dominant_lifetime" => &t.h0_dominant_lifetime,
        "h1_mean_lifetime" => &t.h1_mean_lifetime,
        "h1_median_lifetime" => &t.h1_median_lifetime,
        "h1_bars_above_eps" => &t.h1_bars_above_eps,
        "spectral_gap" => &t.spectral_gap,
        "triangles" => &t.triangles,
        "bottleneck_h0" => &t.bottleneck_h0,
        "bottleneck_h1" => &t.bottleneck_h1,
        "wasserstein_h0" => &t.wasserstein_h0,
        "wasserstein_h1" => &t.wasserstein_h1,
        "validation_loss" => &t.validation_loss,
        _ => return None,
    };
    col.get(k).copied()
}

/// The value of `metric` in the single-row table `t` when it is finite.
pub(super) fn test_value(t: &MetricsTable, metric: &str) -> Option<f64> {
    metric_value(t, metric, 0).filter(|v| v.is_finite())
}

/// One test-split row per seed.
pub(super) type BySeed = BTreeMap<u64, MetricsTable>;

/// The test-split rows of the finished runs by (condition, λ bits) and seed.
pub(super) type Values = BTreeMap<(Condition, u64), BySeed>;

/// `metric` paired by seed over the seeds of `of`, in seed order, where both `of` and
/// `against` have a finite value: (values of `of`, values of `against`).
pub(super) fn paired(of: &BySeed, against: &BySeed, metric: &str) -> (Vec<f64>, Vec<f64>) {
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for (seed, t) in of {
        if let (Some(v), Some(r)) = (test_value(t, metric), against.get(seed).and_then(|t| test_value(t, metric))) {
            a.push(v);
            b.push(r);
        }
    }
    (a, b)
}

/// The state of one row in `out` and, when it finished, its metrics table.
fn inspect(
    scene: &Scene,
    out: &Path,
    inputs: Option<&BTreeMap<String, String>>,
    run: &RunSpec,
) -> (Found, Option<MetricsTable>) {
    let run_dir = out.join(run.dir());
    let metrics_path = table_path(&run_dir, "metrics");
    let error_path = run_dir.join(ERROR_FILE);
    if metrics_path.exists() {
        let check = || -> Result<MetricsTable> {
            let found = read_provenance(&metrics_path)?.context("no provenance in the footer")?;
            let inputs = inputs.context("the data tables are missing, so the provenance cannot be checked")?;
            ensure!(
                provenance_matches(&found, &run_provenance(scene, inputs, run)),
                "stale: its provenance does not match the scene, the run and the data"
            );
            let table: MetricsTable = read_table(&metrics_path)?;
            check_metrics(&table, run)?;
            Ok(table)
        };
        return match check() {
            Ok(t) => (Found::Ok, Some(t)),
            Err(e) => (Found::Invalid(format!("{e:#}").replace('\n', " ")), None),
        };
    }
    if error_path.exists() {
        let text = std::fs::read_to_string(&error_path).unwrap_or_else(|e| format!("(error.txt unreadable: {e})"));
        return (Found::Failed(text.lines().next().unwrap_or("").trim().to_string()), None);
    }
    (Found::Missing, None)
}

fn csv_num(x: Option<f64>) -> String {
    x.map_or(String::new(), |v| format!("{v}"))
}

/// The statistics table as CSV.
pub fn statistics_csv(stats: &[Statistic]) -> String {
    let mut s = String::from("condition,lambda,set,metric,n,mean,sd,n_pairs,mean_diff,sd_diff,t,df,p,d_z\n");
    for st in stats {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            st.condition,
            st.lambda,
            st.set,
            st.metric,
            st.summary.map_or(0, |m| m.n),
            csv_num(st.summary.map(|m| m.mean)),
            csv_num(st.summary.map(|m| m.sd)),
            st.pairs,
            csv_num(st.test.map(|t| t.mean_diff)),
            csv_num(st.test.map(|t| t.sd_diff)),
            csv_num(st.test.map(|t| t.t)),
            csv_num(st.test.map(|t| t.df)),
            csv_num(st.test.map(|t| t.p)),
            csv_num(st.test.map(|t| t.d_z)),
        );
    }
    s
}

/// Timing of the study, for the report.
#[derive(Debug, Clone, Copy, Default)]
pub struct Timing {
    /// Wall time of the invocation that ran the runs (local runner), seconds.
    pub wall_seconds: Option<f64>,
    /// Concurrent runs of that invocation.
    pub jobs: Option<usize>,
}

/// Reads every row's result in `out` (with `manifest.csv` and `scene.toml`), writes
/// `metrics.parquet` (all finished runs' rows), `statistics.csv` and `report.md`.
/// Missing, failed and invalid runs are listed in the report and left out of the
/// statistics; paired tests use the seeds both conditions finished.
pub fn aggregate(out: &Path, timing: Timing) -> Result<Aggregate> {
    let runs = read_manifest(&out.join(MANIFEST))?;
    let scene = Scene::load(out.join(SCENE))?;
    let inputs = data_inputs(&out.join(DATA_DIR)).ok();
    // NaN stands for "chosen per seed on validation" (`lambda_topo = "auto"`).
    let reference_lambda = scene.learning.lambda_topo.fixed().unwrap_or(f64::NAN);

    let mut found = collect(&scene, out, inputs.as_ref(), &runs)?;
    let chosen = if reference_lambda.is_nan() {
        choose_on_validation(&mut found.values, &mut found.groups, reference_lambda)
    } else {
        BTreeMap::new()
    };
    let statistics = statistics(&found.values, &found.groups, reference_lambda)?;

    write_table(&table_path(out, "metrics"), &found.all, &found.provenance)?;
    shared::io::write_atomic(&out.join(STATISTICS), statistics_csv(&statistics).as_bytes())?;
    let report = report::render(&report::Inputs {
        scene: &scene,
        out,
        rows: &found.rows,
        groups: &found.groups,
        values: &found.values,
        statistics: &statistics,
        reference_lambda,
        chosen: &chosen,
        timing,
    })?;
    shared::io::write_atomic(&out.join(REPORT), report.as_bytes())?;
    Ok(Aggregate { rows: found.rows, statistics, report })
}

/// What the aggregation reads from the run folders.
struct Collected {
    /// Each manifest row and its state, in manifest order.
    rows: Vec<(RunSpec, Found)>,
    /// Every finished run's rows, concatenated.
    all: MetricsTable,
    /// The provenance of `all`: the scene and each run's `metrics.parquet`.
    provenance: Provenance,
    /// The test-split row of each finished run.
    values: Values,
    /// The (condition, λ) groups in manifest order.
    groups: Vec<(Condition, f64)>,
}

fn collect(
    scene: &Scene,
    out: &Path,
    inputs: Option<&BTreeMap<String, String>>,
    runs: &[RunSpec],
) -> Result<Collected> {
    let mut c = Collected {
        rows: Vec::new(),
        all: MetricsTable::default(),
        provenance: Provenance::new(AGGREGATE_STAGE, env!("CARGO_PKG_VERSION"), &scene.hash(), scene.seed),
        values: BTreeMap::new(),
        groups: Vec::new(),
    };
    for run in runs {
        if !c.groups.iter().any(|g| g.0 == run.condition && g.1 == run.lambda) {
            c.groups.push((run.condition, run.lambda));
        }
        let (found, table) = inspect(scene, out, inputs, run);
        if let Some(table) = table {
            let path = table_path(&out.join(run.dir()), "metrics");
            c.provenance.inputs.insert(format!("{}/metrics.parquet", run.dir()), file_hash(&path)?);
            let mut test = MetricsTable::default();
            let k = table.split.iter().position(|s| s == "test").expect("checked: one test row");
            test.append(table.row(k));
            c.values.entry((run.condition, run.lambda.to_bits())).or_default().insert(run.seed, test);
            c.all.append(table);
        }
        c.rows.push((run.clone(), found));
    }
    Ok(c)
}

/// With `lambda_topo = "auto"`: per seed, the full model at the λ of lowest validation
/// loss (ties to the smaller λ) becomes the reference group `(full, reference_lambda)`,
/// put first. Returns seed → chosen λ.
fn choose_on_validation(
    values: &mut Values,
    groups: &mut Vec<(Condition, f64)>,
    reference_lambda: f64,
) -> BTreeMap<u64, f64> {
    let mut lambdas: Vec<f64> = groups.iter().filter(|g| g.0 == Condition::Full).map(|g| g.1).collect();
    lambdas.sort_by(f64::total_cmp);
    let mut picked: BTreeMap<u64, (f64, MetricsTable)> = BTreeMap::new();
    for &l in &lambdas {
        for (seed, t) in values.get(&(Condition::Full, l.to_bits())).into_iter().flatten() {
            let v = metric_value(t, "validation_loss", 0).unwrap_or(f64::NAN);
            // Increasing λ, strict improvement: ties go to the smaller λ.
            let better = picked
                .get(seed)
                .is_none_or(|(_, best)| v < metric_value(best, "validation_loss", 0).unwrap_or(f64::NAN));
            if v.is_finite() && better {
                picked.insert(*seed, (l, t.clone()));
            }
        }
    }
    let chosen = picked.iter().map(|(s, (l, _))| (*s, *l)).collect();
    values
        .insert((Condition::Full, reference_lambda.to_bits()), picked.into_iter().map(|(s, (_, t))| (s, t)).collect());
    groups.insert(0, (Condition::Full, reference_lambda));
    chosen
}

/// Mean ± sd of every metric of every group, and its paired test against the reference.
fn statistics(values: &Values, groups: &[(Condition, f64)], reference_lambda: f64) -> Result<Vec<Statistic>> {
    let is_reference = |c: Condition, l: f64| c == Condition::Full && l.to_bits() == reference_lambda.to_bits();
    let reference = values.get(&(Condition::Full, reference_lambda.to_bits())).cloned().unwrap_or_default();
    let mut statistics = Vec::new();
    let sets = [("regression", REGRESSION_METRICS), ("topology", TOPOLOGY_METRICS)];
    for &(condition, lambda) in groups {
        let by_seed = values.get(&(condition, lambda.to_bits())).cloned().unwrap_or_default();
        for (set, metrics) in sets {
            for &metric in metrics {
                let xs: Vec<f64> = by_seed.values().filter_map(|t| test_value(t, metric)).collect();
                let summary = analysis::stats::mean_sd(&xs)?;
                // Differences reference − this.
                let (this, refs) = if is_reference(condition, lambda) {
                    Default::default()
                } else {
                    paired(&by_seed, &reference, metric)
                };
                let test = analysis::stats::paired_t_test(&refs, &this)?;
                statistics.push(Statistic { condition, lambda, metric, set, summary, test, pairs: refs.len() });
            }
        }
    }
    Ok(statistics)
}
