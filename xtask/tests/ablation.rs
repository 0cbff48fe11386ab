//! The ablation machinery without a real model: manifest expansion, the local runner
//! (skips, failures, panics) with a synthetic trainer, aggregation with missing and
//! failed runs, and the Slurm files. The metric values here are made up to test the
//! bookkeeping and the statistics; they are not results.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use anyhow::Result;
use shared::Scene;
use shared::io::{read_table, write_table};
use shared::scene::{Condition, RunSpec};
use shared::tables::MetricsTable;
use xtask::ablation::{self, Found, RunStatus, Timing};

fn scene(name: &str) -> Scene {
    Scene::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/scenes").join(name)).unwrap()
}

/// A one-row test-split metrics table whose every metric is `value`.
fn fake_metrics(run: &RunSpec, value: f64) -> MetricsTable {
    let v = vec![value];
    MetricsTable {
        run: vec![String::new()],
        condition: vec![run.condition.name().into()],
        seed: vec![run.seed],
        lambda: vec![run.lambda],
        split: vec!["test".into()],
        mse: v.clone(),
        rmse: v.clone(),
        mae: v.clone(),
        median_ae: v.clone(),
        mape: v.clone(),
        max_error: v.clone(),
        max_error_x: v.clone(),
        max_error_y: v.clone(),
        r2: v.clone(),
        pair_r2: v.clone(),
        h0_dominant_lifetime: v.clone(),
        h1_mean_lifetime: v.clone(),
        h1_median_lifetime: v.clone(),
        h1_bars_above_eps: v.clone(),
        spectral_gap: v.clone(),
        triangles: v.clone(),
        bottleneck_h0: v.clone(),
        bottleneck_h1: v.clone(),
        wasserstein_h0: v.clone(),
        wasserstein_h1: v.clone(),
        validation_loss: v,
    }
}

/// Made-up value of a run: the condition index plus the seed offset squared, so the
/// paired differences against the full model vary with the seed.
fn value(run: &RunSpec, base_seed: u64) -> f64 {
    // A fixed index per condition (not the report order), so the hand-computed values hold.
    let order = [
        Condition::Full,
        Condition::Egnn,
        Condition::Refine,
        Condition::L1,
        Condition::L0,
        Condition::Modularity,
        Condition::Paper,
        Condition::Prior,
        Condition::Match,
    ];
    let c = order.iter().position(|c| *c == run.condition).unwrap() as f64;
    let k = (run.seed - base_seed) as f64;
    1.0 + c + 10.0 * run.lambda + k * k * (1.0 + c)
}

/// Fake data tables: the runner only hashes them.
fn fake_data(out: &Path) {
    let data = out.join(ablation::DATA_DIR);
    std::fs::create_dir_all(&data).unwrap();
    for t in ["particles", "pairs", "fields", "edges"] {
        std::fs::write(data.join(format!("{t}.parquet")), format!("fake {t}")).unwrap();
    }
}

#[test]
fn manifest_counts_uniqueness_and_shared_seeds() {
    let paper = Scene::embedded_default();
    let runs = ablation::plan(&paper, None).unwrap();
    // full × 5 λ + two other forms × 4 non-zero λ + egnn + refine + 3 penalties × 2
    // strengths, 5 seeds each.
    assert_eq!(runs.len(), (5 + 2 * 4 + 1 + 1 + 3 * 2) * 5);
    let dirs: BTreeSet<String> = runs.iter().map(RunSpec::dir).collect();
    assert_eq!(dirs.len(), runs.len(), "every run has its own directory");
    let mut seeds: BTreeMap<(Condition, u64), BTreeSet<u64>> = BTreeMap::new();
    for r in &runs {
        seeds.entry((r.condition, r.lambda.to_bits())).or_default().insert(r.seed);
    }
    let expected: BTreeSet<u64> = (0..5).map(|k| paper.seed + k).collect();
    assert_eq!(seeds.len(), 21);
    assert!(seeds.values().all(|s| *s == expected), "{seeds:?}");
    for c in Condition::ALL {
        // The scene's own form is the condition `full`.
        let present = runs.iter().any(|r| r.condition == c);
        assert_eq!(present, c.form() != Some(paper.topology.loss), "{c}");
    }

    let tiny = scene("tiny.toml");
    assert_eq!(ablation::plan(&tiny, None).unwrap().len(), 2 * (2 + 1 + 1 + 1 + 3));
    assert_eq!(ablation::plan(&tiny, Some(3)).unwrap().len(), 3 * (2 + 1 + 1 + 1 + 3));

    let mut bad = tiny.clone();
    bad.learning.lambda_topo = shared::scene::LambdaTopo::Fixed(0.3);
    let e = ablation::plan(&bad, None).unwrap_err().to_string();
    assert!(e.contains("learning.lambda_topo = 0.3 is not in ablation.lambdas"), "{e}");
}

#[test]
fn manifest_round_trips_and_bad_rows_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let tiny = scene("tiny.toml");
    let runs = ablation::plan(&tiny, None).unwrap();
    ablation::write_plan(dir.path(), &tiny, &runs).unwrap();
    let path = dir.path().join(ablation::MANIFEST);
    assert_eq!(ablation::read_manifest(&path).unwrap(), runs);
    assert_eq!(Scene::load(dir.path().join("scene.toml")).unwrap(), tiny);

    let text = std::fs::read_to_string(&path).unwrap();
    let cases = [
        (text.replace("condition=egnn/lambda=0/seed=7", "condition=egnn/lambda=0/seed=8"), "line 8: column `dir`"),
        (text.replacen("egnn", "gnn", 1), "line 8: column `condition` = `gnn`"),
        (text.replacen("\n1,", "\n2,", 1), "line 3: column `row` = 2, expected 1"),
        (text.replacen("row,", "rows,", 1), "line 1"),
    ];
    for (bad, want) in cases {
        std::fs::write(&path, bad).unwrap();
        let e = format!("{:#}", ablation::read_manifest(&path).unwrap_err());
        assert!(e.contains(want), "{e} (want {want})");
    }
}

#[test]
fn runner_skips_finished_runs_and_records_failures() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path();
    let tiny = scene("tiny.toml");
    let base = tiny.seed;
    let runs = ablation::plan(&tiny, None).unwrap();
    ablation::write_plan(out, &tiny, &runs).unwrap();
    fake_data(out);

    // L0 runs fail, one modularity run panics, the rest succeed.
    let trainer = |_: &Scene, data: &Path, run: &RunSpec, run_dir: &Path| -> Result<MetricsTable> {
        assert!(data.join("particles.parquet").exists() && run_dir.is_dir());
        match run.condition {
            Condition::L0 => anyhow::bail!("gates diverged\nsecond line"),
            Condition::Modularity if run.seed == base => panic!("shape mismatch"),
            _ => Ok(fake_metrics(run, value(run, base))),
        }
    };
    let first = ablation::run_rows(&trainer, &tiny, out, &runs, 2).unwrap();
    assert_eq!(first.len(), runs.len());
    let failed: Vec<&ablation::RunOutcome> =
        first.iter().filter(|o| matches!(o.status, RunStatus::Failed(_))).collect();
    assert_eq!(failed.len(), 3);
    for o in &first {
        let run_dir = out.join(o.run.dir());
        assert!(run_dir.join("run.json").exists());
        match &o.status {
            RunStatus::Ran => assert!(run_dir.join("metrics.parquet").exists() && !run_dir.join("error.txt").exists()),
            RunStatus::Failed(m) => {
                let text = std::fs::read_to_string(run_dir.join("error.txt")).unwrap();
                assert_eq!(text.trim_end(), m);
                assert!(m == "gates diverged second line" || m == "the trainer panicked: shape mismatch", "{m}");
            }
            RunStatus::Skipped => panic!("nothing was finished before"),
        }
    }
    let written: MetricsTable = read_table(&out.join(runs[0].dir()).join("metrics.parquet")).unwrap();
    assert_eq!(written.run, vec![runs[0].dir()], "the empty run label is filled in");

    // Second pass: finished runs are skipped, failed ones are tried again.
    let second = ablation::run_rows(&trainer, &tiny, out, &runs, 1).unwrap();
    for (a, b) in first.iter().zip(&second) {
        match a.status {
            RunStatus::Ran => assert_eq!(b.status, RunStatus::Skipped, "{}", a.run.dir()),
            _ => assert!(matches!(b.status, RunStatus::Failed(_)), "{}", a.run.dir()),
        }
    }

    // New data makes every result stale: everything runs again.
    std::fs::write(out.join("data/edges.parquet"), "other edges").unwrap();
    let third = ablation::run_rows(&trainer, &tiny, out, &runs[..2], 1).unwrap();
    assert!(third.iter().all(|o| o.status == RunStatus::Ran), "{third:?}");

    // A trainer returning rows of another run is a failure, not a silent result.
    let wrong = |_: &Scene, _: &Path, run: &RunSpec, _: &Path| -> Result<MetricsTable> {
        let mut t = fake_metrics(run, 1.0);
        t.seed[0] += 100;
        Ok(t)
    };
    let r = &runs[2..3];
    std::fs::remove_file(out.join(r[0].dir()).join("metrics.parquet")).unwrap();
    let o = ablation::run_rows(&wrong, &tiny, out, r, 1).unwrap();
    assert!(matches!(&o[0].status, RunStatus::Failed(m) if m.contains("seed 107")), "{:?}", o[0].status);
}

#[test]
fn aggregation_lists_missing_and_failed_runs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path();
    let mut tiny = scene("tiny.toml");
    tiny.ablation.seeds = 3;
    tiny.learning.lambda_topo = shared::scene::LambdaTopo::Fixed(0.05);
    let base = tiny.seed;
    let runs = ablation::plan(&tiny, None).unwrap();
    assert_eq!(runs.len(), 3 * 8);
    ablation::write_plan(out, &tiny, &runs).unwrap();
    fake_data(out);
    let inputs = ablation::data_inputs(&out.join(ablation::DATA_DIR)).unwrap();

    let missing = runs.iter().find(|r| r.condition == Condition::Egnn && r.seed == base + 1).unwrap();
    let failed = runs.iter().find(|r| r.condition == Condition::L1 && r.seed == base + 2).unwrap();
    let stale = runs.iter().find(|r| r.condition == Condition::L0 && r.seed == base).unwrap();
    for r in &runs {
        let run_dir = out.join(r.dir());
        std::fs::create_dir_all(&run_dir).unwrap();
        if r == missing {
            continue;
        }
        if r == failed {
            std::fs::write(run_dir.join("error.txt"), "out of memory\n").unwrap();
            continue;
        }
        let mut prov = ablation::run_provenance(&tiny, &inputs, r);
        if r == stale {
            prov.scene_hash = "an older scene".into();
        }
        let mut t = fake_metrics(r, value(r, base));
        t.run[0] = r.dir();
        write_table(&run_dir.join("metrics.parquet"), &t, &prov).unwrap();
    }

    let agg = ablation::aggregate(out, Timing { wall_seconds: Some(12.5), jobs: Some(2) }).unwrap();
    let state = |r: &RunSpec| agg.rows.iter().find(|(s, _)| s == r).unwrap().1.clone();
    assert_eq!(state(missing), Found::Missing);
    assert_eq!(state(failed), Found::Failed("out of memory".into()));
    assert!(matches!(state(stale), Found::Invalid(m) if m.contains("stale")));
    assert_eq!(agg.rows.iter().filter(|(_, f)| *f == Found::Ok).count(), runs.len() - 3);

    // The concatenated table holds exactly the valid runs.
    let all: MetricsTable = read_table(&out.join("metrics.parquet")).unwrap();
    assert_eq!(all.run.len(), runs.len() - 3);
    assert!(!all.run.contains(&stale.dir()) && !all.run.contains(&failed.dir()));

    // The report names every run left out, and the wall time.
    let report = std::fs::read_to_string(out.join(ablation::REPORT)).unwrap();
    assert_eq!(report, agg.report);
    for (r, word) in [(missing, "missing"), (failed, "failed"), (stale, "invalid")] {
        let line = report.lines().find(|l| l.contains(&r.dir())).unwrap_or_else(|| panic!("{} listed", r.dir()));
        assert!(line.contains(word), "{line}");
    }
    assert!(report.contains("12.5 s"), "{report}");

    // Statistics. Full at λ_topo = 0.05 (the reference): values 1.5 + 1·k² for k = 0, 1, 2.
    let stat = |c: Condition, l: f64, m: &str| {
        agg.statistics.iter().find(|s| s.condition == c && s.lambda == l && s.metric == m).unwrap()
    };
    let reference = stat(Condition::Full, 0.05, "mse");
    let ms = reference.summary.unwrap();
    assert_eq!(ms.n, 3);
    // By hand: mean 19/6; Σx² − n·mean² = 38.75 − 361/12 = 26/3, so sd = √(13/3).
    assert!((ms.mean - 19.0 / 6.0).abs() < 1e-12, "mean of 1.5, 2.5, 5.5: {ms:?}");
    assert!((ms.sd - (13.0f64 / 3.0).sqrt()).abs() < 1e-12, "sd of 1.5, 2.5, 5.5: {ms:?}");
    assert!(reference.test.is_none());
    // EGNN (condition index 1): 2 + 2k², seed k = 1 missing → pairs k = 0, 2:
    // differences (1.5 − 2, 5.5 − 10) = (−0.5, −4.5): mean −2.5, sd 2√2, t = −2.5/2 = −1.25, df 1.
    let egnn = stat(Condition::Egnn, 0.0, "spectral_gap");
    assert_eq!(egnn.summary.unwrap().n, 2);
    let t = egnn.test.unwrap();
    assert_eq!((t.n, egnn.pairs), (2, 2));
    assert!((t.t + 1.25).abs() < 1e-12 && (t.df - 1.0).abs() < 1e-12, "{t:?}");
    assert!((t.p - (1.0 - 2.0 / std::f64::consts::PI * 1.25f64.atan())).abs() < 1e-12, "{t:?}");
    assert!((t.d_z + 2.5 / 8f64.sqrt()).abs() < 1e-12, "{t:?}");
    // L0 has two valid seeds (the stale one is left out), L1 two (one failed).
    assert_eq!(stat(Condition::L0, 0.05, "r2").summary.unwrap().n, 2);
    assert_eq!(stat(Condition::L1, 0.05, "r2").pairs, 2);

    let csv = std::fs::read_to_string(out.join(ablation::STATISTICS)).unwrap();
    assert_eq!(csv.lines().count(), 1 + 8 * 18, "header + 8 groups × 18 metrics");
    assert!(csv.lines().any(|l| l.starts_with("egnn,0,topology,spectral_gap,2,") && l.contains(",-1.25,1,")), "{csv}");
}

#[test]
fn slurm_files_run_every_row_then_aggregate() {
    let dir = tempfile::tempdir().unwrap();
    let tiny = scene("tiny.toml");
    let runs = ablation::plan(&tiny, None).unwrap();
    let bin = Path::new("/opt/activeforce/target/release/xtask");
    ablation::emit_slurm(dir.path(), &tiny, &runs, bin).unwrap();
    let root = std::fs::canonicalize(dir.path()).unwrap();
    let read = |f: &str| std::fs::read_to_string(dir.path().join(f)).unwrap();
    assert_eq!(ablation::read_manifest(&dir.path().join(ablation::MANIFEST)).unwrap(), runs);
    let array = read("array.sbatch");
    assert!(array.contains("#SBATCH --array=0-15\n"), "{array}");
    assert!(
        array.contains(&format!(
            "ablation --run-row \"$SLURM_ARRAY_TASK_ID\" --manifest {}/manifest.csv",
            root.display()
        ))
    );
    assert!(array.contains("/opt/activeforce/target/release/xtask"));
    assert!(read("data.sbatch").contains("ablation --prepare --manifest"));
    assert!(read("aggregate.sbatch").contains(&format!("ablation --aggregate {}", root.display())));
    let submit = read("submit.sh");
    assert!(submit.contains("--dependency=afterok:$data array.sbatch"), "{submit}");
    assert!(submit.contains("--dependency=afterany:$array aggregate.sbatch"), "{submit}");
    assert!(dir.path().join("logs").is_dir(), "Slurm does not create the log folder itself");
    assert!(array.contains(&format!("#SBATCH --output={}/logs/", root.display())));
}

#[test]
fn local_ablation_on_tiny_prepares_data_runs_and_aggregates() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path();
    let tiny = scene("tiny.toml");
    let base = tiny.seed;
    let trainer = |_: &Scene, data: &Path, run: &RunSpec, _: &Path| -> Result<MetricsTable> {
        // The real data tables are there.
        let edges: shared::tables::EdgesTable = read_table(&data.join("edges.parquet"))?;
        anyhow::ensure!(!edges.i.is_empty(), "no edges");
        Ok(fake_metrics(run, value(run, base)))
    };
    let first = ablation::run_local(&trainer, &tiny, None, out, 2).unwrap();
    assert_eq!(first.outcomes.len(), 16);
    assert!(first.outcomes.iter().all(|o| o.status == RunStatus::Ran));
    assert!(first.aggregate.rows.iter().all(|(_, f)| *f == Found::Ok));
    assert!(first.aggregate.report.contains("None: every run of the manifest finished."));
    assert!(ablation::data_is_current(&tiny, &out.join(ablation::DATA_DIR)));

    // Changing the sweep or the training settings neither re-simulates nor redoes runs
    // whose settings did not change.
    let data_hash = shared::provenance::file_hash(&out.join("data/particles.parquet")).unwrap();
    let mut more = tiny.clone();
    more.ablation.l1_strengths.push(0.5);
    let second = ablation::run_local(&trainer, &more, None, out, 1).unwrap();
    assert_eq!(second.outcomes.len(), 18);
    let ran: Vec<String> = second.outcomes.iter().filter(|o| o.status == RunStatus::Ran).map(|o| o.run.dir()).collect();
    assert_eq!(ran, ["condition=l1/lambda=0.5/seed=7", "condition=l1/lambda=0.5/seed=8"]);
    assert_eq!(shared::provenance::file_hash(&out.join("data/particles.parquet")).unwrap(), data_hash);
}

#[test]
fn two_seed_ablation_on_tiny_with_the_real_trainer() {
    // The tiny scene's [ablation]: 2 seeds, λ_topo ∈ {0, 0.05} ("auto"), the paper form
    // beside the scene's, one strength per penalty: 2 base EGNNs and 16 fine-tunings from
    // them, every condition end to end, then the statistics.
    let dir = tempfile::tempdir().unwrap();
    let tiny = scene("tiny.toml");
    let trainer = ablation::trainer().expect("the pinn trainer is plugged in");
    let run = ablation::run_local(trainer, &tiny, None, dir.path(), 1).unwrap();
    assert_eq!(run.outcomes.len(), 16);
    for o in &run.outcomes {
        assert_eq!(o.status, RunStatus::Ran, "{}: {:?}", o.run.dir(), o);
    }
    assert!(run.aggregate.rows.iter().all(|(_, f)| *f == Found::Ok));
    let all: MetricsTable = read_table(&dir.path().join("metrics.parquet")).unwrap();
    let test: Vec<usize> = (0..all.run.len()).filter(|&r| all.split[r] == "test").collect();
    assert_eq!(test.len(), 16);
    for &r in &test {
        assert!(all.r2[r].is_finite() && all.rmse[r].is_finite(), "{} has no regression metrics", all.condition[r]);
        assert!(all.h0_dominant_lifetime[r].is_finite(), "{} has no topology metrics", all.condition[r]);
    }
    assert!(run.aggregate.report.contains("d_z"), "{}", run.aggregate.report);
    let report = &run.aggregate.report;
    assert!(report.contains("λ_topo chosen on validation") && report.contains("full (match) λ_topo=auto"), "{report}");
    assert!(report.contains("## Did the topological term help?") && report.contains("| paper | 0.05 |"), "{report}");
    assert!(report.contains("16 finished runs completed their cycle"), "{report}");
    assert!(report.contains("0 did not; 0 have no training record"), "{report}");
    assert!(dir.path().join("base/seed=7/best.bpk").exists() && dir.path().join("base/seed=8/best.bpk").exists());
    for &r in &test {
        assert!(all.wasserstein_h0[r].is_finite() && all.bottleneck_h1[r].is_finite(), "{}", all.condition[r]);
    }
}
