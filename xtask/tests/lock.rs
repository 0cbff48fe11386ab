//! One writer per run directory: `xtask pipeline` refuses a directory another process
//! holds, names the holder, writes nothing, and runs once the holder lets go; the ablation
//! aggregation does the same for its folder.

use std::process::Command;

use shared::lock::RunLock;

#[test]
fn a_second_pipeline_on_a_held_directory_fails_at_once_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let scene = xtask::workspace_root().join("data/scenes/tiny.toml");
    let pipeline = || {
        Command::new(env!("CARGO_BIN_EXE_xtask"))
            .arg("pipeline")
            .arg("--scene")
            .arg(&scene)
            .arg("--out")
            .arg(&dir)
            .output()
            .unwrap()
    };

    let held = RunLock::acquire(&dir).unwrap();
    let refused = pipeline();
    assert!(!refused.status.success());
    let stderr = String::from_utf8_lossy(&refused.stderr);
    let expected = format!("error: {} is in use by pid {} (started", dir.display(), std::process::id());
    assert!(stderr.starts_with(&expected), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(!dir.join("particles.parquet").exists(), "the refused run wrote a table");

    drop(held);
    let ran = pipeline();
    assert!(ran.status.success(), "{}", String::from_utf8_lossy(&ran.stderr));
    assert!(dir.join("particles.parquet").exists());
}

#[test]
fn the_ablation_aggregation_locks_its_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("ablation");
    let scene = xtask::workspace_root().join("data/scenes/tiny.toml");
    let xtask = |args: &[&str]| Command::new(env!("CARGO_BIN_EXE_xtask")).args(args).output().unwrap();
    let plan = xtask(&["ablation", "slurm", "--scene", scene.to_str().unwrap(), dir.to_str().unwrap()]);
    assert!(plan.status.success(), "{}", String::from_utf8_lossy(&plan.stderr));

    let held = RunLock::acquire(&dir).unwrap();
    let refused = xtask(&["ablation", "aggregate", dir.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&refused.stderr);
    let expected = format!("error: {} is in use by pid {} (started", dir.display(), std::process::id());
    assert!(!refused.status.success() && stderr.starts_with(&expected), "{stderr}");
    assert!(!dir.join("report.md").exists(), "the refused aggregation wrote its report");
    drop(held);
    // Unlocked, it aggregates (no run has finished: the report lists them as missing).
    let ran = xtask(&["ablation", "aggregate", dir.to_str().unwrap()]);
    assert!(ran.status.success(), "{}", String::from_utf8_lossy(&ran.stderr));
    assert!(dir.join("report.md").exists());
}
