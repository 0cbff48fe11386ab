//! `report.md`: the runs that finished and those that did not, the wall time, whether
//! every arm converged, the λ chosen on validation, whether each topological form helped,
//! and the tables of mean ± sd and of paired tests against the reference.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Result;
use shared::Scene;
use shared::scene::{Condition, RunSpec};

use super::aggregate::{Values, paired};
use super::{Found, REGRESSION_METRICS, RUN_RECORD, RunRecord, Statistic, TOPOLOGY_METRICS, Timing};

/// What the report is written from.
pub(super) struct Inputs<'a> {
    /// The study's scene.
    pub scene: &'a Scene,
    /// The output folder (for `run.json` and the training records).
    pub out: &'a Path,
    /// Each manifest row and its state.
    pub rows: &'a [(RunSpec, Found)],
    /// The (condition, λ) groups, the reference first with `"auto"`.
    pub groups: &'a [(Condition, f64)],
    /// The finished runs' test-split rows.
    pub values: &'a Values,
    /// One entry per group and metric.
    pub statistics: &'a [Statistic],
    /// λ of the reference (NaN with `"auto"`).
    pub reference_lambda: f64,
    /// Seed → λ chosen on validation (`"auto"`).
    pub chosen: &'a BTreeMap<u64, f64>,
    /// Wall time of the invocation.
    pub timing: Timing,
}

/// Significant-figure formatting for the report.
fn sig(x: f64) -> String {
    if x.is_nan() {
        "NaN".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf".into() } else { "-inf".into() }
    } else if x == 0.0 {
        "0".into()
    } else if (1e-3..1e5).contains(&x.abs()) {
        let digits = (3 - x.abs().log10().floor() as i32).max(0) as usize;
        format!("{x:.digits$}")
    } else {
        format!("{x:.3e}")
    }
}

/// The report text.
pub(super) fn render(r: &Inputs<'_>) -> Result<String> {
    let verdicts = form_verdicts(r.scene, r.values, r.groups)?;
    let convergence = convergence(r.out, r.rows);
    let mut s = String::new();
    header(&mut s, r);
    wall_time(&mut s, r);
    left_out(&mut s, r.rows);
    let _ = writeln!(s, "{convergence}");
    if !r.chosen.is_empty() {
        let picks: Vec<String> = r.chosen.iter().map(|(s, l)| format!("seed {s}: λ {l}")).collect();
        let _ = writeln!(
            s,
            "## λ_topo chosen on validation\n\n`learning.lambda_topo = \"auto\"`: per seed, the full model at the \
             λ of lowest validation data loss (ties to the smaller λ) is the reference `full λ_topo=auto`: {}.\n",
            picks.join(", ")
        );
    }
    let _ = writeln!(s, "{verdicts}");
    means(&mut s, r);
    paired_tests(&mut s, r);
    Ok(s)
}

fn header(s: &mut String, r: &Inputs<'_>) {
    let seeds: BTreeSet<u64> = r.rows.iter().map(|(run, _)| run.seed).collect();
    let ok = r.rows.iter().filter(|(_, f)| *f == Found::Ok).count();
    let _ = writeln!(s, "# Ablation of scene `{}`\n", r.scene.name);
    let _ = writeln!(
        s,
        "{} runs in the manifest ({} conditions/strengths × {} seeds: {}); {ok} finished, {} not.\n",
        r.rows.len(),
        r.groups.len(),
        seeds.len(),
        seeds.iter().map(u64::to_string).collect::<Vec<_>>().join(", "),
        r.rows.len() - ok
    );
}

fn run_records(out: &Path, runs: &[(RunSpec, Found)]) -> Vec<RunRecord> {
    runs.iter()
        .filter_map(|(r, _)| std::fs::read_to_string(out.join(r.dir()).join(RUN_RECORD)).ok())
        .filter_map(|t| serde_json::from_str(&t).ok())
        .collect()
}

/// This invocation's wall time, and the runs' training time from their `run.json`.
fn wall_time(s: &mut String, r: &Inputs<'_>) {
    let _ = writeln!(s, "## Wall time\n");
    match (r.timing.wall_seconds, r.timing.jobs) {
        (Some(w), Some(j)) => {
            let _ = writeln!(s, "- This invocation (local runner, {j} job(s) at a time): {w:.1} s.");
        }
        (Some(w), None) => {
            let _ = writeln!(s, "- This invocation: {w:.1} s.");
        }
        _ => {}
    }
    let records = run_records(r.out, r.rows);
    if records.is_empty() && r.timing.wall_seconds.is_none() {
        let _ = writeln!(s, "- Not recorded: no run has a `run.json` yet.");
    }
    if !records.is_empty() {
        let total: f64 = records.iter().map(|r| r.seconds).sum();
        let first = records.iter().map(|r| r.started_unix).fold(f64::INFINITY, f64::min);
        let last = records.iter().map(|r| r.started_unix + r.seconds).fold(f64::NEG_INFINITY, f64::max);
        let _ = writeln!(
            s,
            "- Training time summed over the {} runs with a `run.json` (last attempt each): {total:.1} s; from the \
             first start to the last end: {:.1} s.",
            records.len(),
            last - first
        );
    }
    let _ = writeln!(s);
}

/// The rows left out of the statistics, and why.
fn left_out(s: &mut String, rows: &[(RunSpec, Found)]) {
    let not_ok: Vec<&(RunSpec, Found)> = rows.iter().filter(|(_, f)| *f != Found::Ok).collect();
    let _ = writeln!(s, "## Runs missing or failed\n");
    if not_ok.is_empty() {
        let _ = writeln!(s, "None: every run of the manifest finished.\n");
        return;
    }
    let _ = writeln!(s, "Left out of the statistics below.\n\n| row | run | state | detail |\n|---|---|---|---|");
    for (r, f) in not_ok {
        let (state, detail) = match f {
            Found::Failed(m) => ("failed", m.as_str()),
            Found::Invalid(m) => ("invalid", m.as_str()),
            Found::Missing => ("missing", "no metrics.parquet, no error.txt"),
            Found::Ok => unreachable!(),
        };
        let _ = writeln!(s, "| {} | `{}` | {state} | {} |", r.row, r.dir(), detail.replace('|', "\\|"));
    }
    let _ = writeln!(s);
}

/// Whether each run converged: its cosine cycle completed (`epochs_done` = its epochs) or
/// it stopped by patience after its best epoch, read from `training.json` and
/// `checkpoint/config.json`.
fn convergence(out: &Path, rows: &[(RunSpec, Found)]) -> String {
    let (mut done, mut not, mut unknown) = (0usize, Vec::new(), 0usize);
    let mut start = 0usize;
    for (r, f) in rows {
        if *f != Found::Ok {
            continue;
        }
        let dir = out.join(r.dir());
        let read =
            |p: PathBuf| -> Option<serde_json::Value> { serde_json::from_str(&std::fs::read_to_string(p).ok()?).ok() };
        let (Some(state), Some(config)) = (read(dir.join("training.json")), read(dir.join("checkpoint/config.json")))
        else {
            unknown += 1;
            continue;
        };
        let n = |v: &serde_json::Value, k: &str| v.get(k).and_then(serde_json::Value::as_u64);
        let epochs_done = n(&state, "epochs_done");
        let epochs = n(&config, "epochs");
        let early = state.get("stopped_early").and_then(serde_json::Value::as_bool) == Some(true);
        let best = n(&state, "best_epoch");
        if state.get("best_is_start").and_then(serde_json::Value::as_bool) == Some(true) {
            start += 1;
        }
        let ok = epochs_done.is_some() && (epochs_done == epochs || (early && best < epochs_done));
        if ok {
            done += 1;
        } else {
            not.push(r.dir());
        }
    }
    let mut s = String::from("## Convergence\n\n");
    let _ = writeln!(
        s,
        "Every arm fine-tunes its seed's converged EGNN for the same number of optimizer steps. {done} finished runs \
         completed their cycle (or stopped by patience after their best epoch); {} did not{}; {unknown} have no \
         training record. {start} kept the warm start itself (no epoch improved its validation loss).\n",
        not.len(),
        if not.is_empty() { String::new() } else { format!(": {}", not.join(", ")) },
    );
    s
}

/// For each topological form: at each non-zero λ, the paired difference against the
/// refinement without a structural term (`refine`) in R² and in the diagram distances,
/// and what that says.
fn form_verdicts(scene: &Scene, values: &Values, groups: &[(Condition, f64)]) -> Result<String> {
    let mut s = String::from("## Did the topological term help?\n\n");
    let _ = writeln!(
        s,
        "Each form at each λ against `refine` (the same fine-tuning without L_topo), paired over seeds: mean \
         difference form − refine, `p`, `d_z`. Forces: R² (higher is better). Diagrams: the 1-Wasserstein \
         distances to the true network's diagram, H0 and H1 (lower is closer). A difference counts at p < 0.05.\n"
    );
    let Some(base) = values.get(&(Condition::Refine, 0f64.to_bits())) else {
        let _ = writeln!(s, "No finished `refine` runs: nothing to compare with.\n");
        return Ok(s);
    };
    let _ = writeln!(
        s,
        "| form | λ | ΔR² (p, d_z) | ΔW1 H0 (p, d_z) | ΔW1 H1 (p, d_z) | verdict |\n|---|---|---|---|---|---|"
    );
    for &(c, l) in groups {
        let form = match c {
            Condition::Full if l.is_finite() && l > 0.0 => scene.topology.loss,
            Condition::Paper | Condition::Prior | Condition::Match => c.form().expect("a form condition"),
            _ => continue,
        };
        let Some(by_seed) = values.get(&(c, l.to_bits())) else { continue };
        let mut cells = Vec::new();
        let mut signs = Vec::new();
        for (metric, higher_better) in [("r2", true), ("wasserstein_h0", false), ("wasserstein_h1", false)] {
            let (a, b) = paired(by_seed, base, metric);
            match analysis::stats::paired_t_test(&a, &b)? {
                Some(t) => {
                    cells.push(format!("{} ({}, {})", sig(t.mean_diff), sig(t.p), sig(t.d_z)));
                    let better = if higher_better { t.mean_diff > 0.0 } else { t.mean_diff < 0.0 };
                    signs.push(if t.p < 0.05 { Some(better) } else { None });
                }
                None => {
                    cells.push("–".into());
                    signs.push(None);
                }
            }
        }
        let word = |x: Option<bool>, what: &str| match x {
            Some(true) => format!("{what} better"),
            Some(false) => format!("{what} worse"),
            None => format!("{what}: no significant change"),
        };
        let verdict = format!(
            "{}; {}; {}",
            word(signs[0], "forces"),
            word(signs[1], "H0 diagrams"),
            word(signs[2], "H1 diagrams")
        );
        let _ = writeln!(s, "| {form} | {l} | {} | {} | {} | {verdict} |", cells[0], cells[1], cells[2]);
    }
    let _ = writeln!(s);
    Ok(s)
}

/// The metric sets of the tables: (heading, metrics).
const SETS: [(&str, &[&str]); 2] = [("Regression", REGRESSION_METRICS), ("Topology-aware", TOPOLOGY_METRICS)];

impl Inputs<'_> {
    /// A group's name in the tables.
    fn label(&self, c: Condition, l: f64) -> String {
        let loss = self.scene.topology.loss;
        match c {
            Condition::Egnn => "egnn (data-only continuation)".to_string(),
            Condition::Refine => c.name().to_string(),
            Condition::Full if l.is_nan() => format!("full ({loss}) λ_topo=auto"),
            Condition::Full => format!("full ({loss}) λ_topo={l}"),
            Condition::Paper | Condition::Prior | Condition::Match => format!("{c} λ_topo={l}"),
            _ => format!("{c} strength={l}"),
        }
    }

    /// The statistic of one group and metric.
    fn find(&self, c: Condition, l: f64, m: &str) -> &Statistic {
        self.statistics
            .iter()
            .find(|st| st.condition == c && st.lambda.to_bits() == l.to_bits() && st.metric == m)
            .expect("every cell computed")
    }

    /// One table: a row per group of `groups` (`label`, then a cell per metric).
    fn table(
        &self,
        s: &mut String,
        first: &str,
        metrics: &[&str],
        groups: &[(Condition, f64)],
        cell: impl Fn(&Statistic) -> String,
    ) {
        let _ = writeln!(s, "| {first} | {} |", metrics.join(" | "));
        let _ = writeln!(s, "|---|{}", "---|".repeat(metrics.len()));
        for &(c, l) in groups {
            let cells: Vec<String> = metrics.iter().map(|m| cell(self.find(c, l, m))).collect();
            let _ = writeln!(s, "| {} | {} |", self.label(c, l), cells.join(" | "));
        }
        let _ = writeln!(s);
    }
}

/// Mean ± sd over seeds of every group, one table per metric set.
fn means(s: &mut String, r: &Inputs<'_>) {
    for (set, metrics) in SETS {
        let _ = writeln!(s, "## {set} (test split): mean ± sd over seeds (n)\n");
        r.table(s, "condition", metrics, r.groups, |st| match st.summary {
            None => "–".into(),
            Some(ms) if ms.n == 1 => format!("{} (1)", sig(ms.mean)),
            Some(ms) => format!("{} ± {} ({})", sig(ms.mean), sig(ms.sd), ms.n),
        });
    }
}

/// The reference against every other group, one table per metric set.
fn paired_tests(s: &mut String, r: &Inputs<'_>) {
    let _ = writeln!(s, "## Paired tests: {} against each condition\n", r.label(Condition::Full, r.reference_lambda));
    let _ = writeln!(
        s,
        "Two-sided paired t-test over the seeds both finished (differences full − other, so a negative d_z on an \
         error metric means the full model's error is lower); each cell is `p / d_z (pairs)`, `–` with fewer than \
         two pairs. `statistics.csv` has t, df and the mean difference as well.\n"
    );
    let others: Vec<(Condition, f64)> = r
        .groups
        .iter()
        .copied()
        .filter(|&(c, l)| !(c == Condition::Full && l.to_bits() == r.reference_lambda.to_bits()))
        .collect();
    for (set, metrics) in SETS {
        let _ = writeln!(s, "### {set}\n");
        r.table(s, "against", metrics, &others, |st| match st.test {
            None => "–".into(),
            Some(t) => format!("{} / {} ({})", sig(t.p), sig(t.d_z), t.n),
        });
    }
}
