//! `cargo xtask fuzz`: runs the libFuzzer targets of `fuzz/` for a bounded time each.
//!
//! Each target runs through `cargo fuzz run` with `RUSTC_BOOTSTRAP=1` (so the stable
//! toolchain accepts the sanitizer flags), AddressSanitizer, a 2 GB RSS limit, a 2.2 GB
//! limit on one allocation and a 10 s limit on one input. (The parquet crate reserves
//! the uncompressed size a page header states, an i32, before it reads the page: up to
//! 2 GiB of untouched virtual memory for a corrupt header, which the allocation limit
//! allows and the RSS limit still bounds.) New inputs go to
//! `target/fuzz/corpus/<target>/`; the committed seeds in `fuzz/corpus/<target>/` are
//! read, never written. A crash, a leak of the limits or a timeout fails the command
//! and names the input libFuzzer saved under `fuzz/artifacts/<target>/`. The build goes
//! to `ACTIVEFORCE_FUZZ_TARGET_DIR` when it is set (a cache shared between clones), else
//! to `fuzz/target/`.

use std::path::Path;
use std::process::{Command, Stdio};

use anyhow::{Context, Result, bail, ensure};

/// The targets, in the order they run.
pub const TARGETS: &[&str] = &["scene", "edges", "trajectory", "table", "checkpoint", "manifest"];

/// What one target's run printed at the end.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Stats {
    /// Inputs executed.
    pub executions: u64,
    /// Code edges covered (libFuzzer's `cov`).
    pub coverage: u64,
    /// Features (libFuzzer's `ft`).
    pub features: u64,
    /// Inputs in the corpus at the end.
    pub corpus: u64,
    /// Seconds run.
    pub seconds: u64,
}

/// Reads libFuzzer's output: the last `#N ... cov: C ft: F corp: K` status line and the
/// final `stat::number_of_executed_units` and `stat::...` lines.
pub fn parse_stats(output: &str) -> Stats {
    let mut s = Stats::default();
    let field = |line: &str, key: &str| -> Option<u64> {
        let rest = &line[line.find(key)? + key.len()..];
        rest.split(|c: char| !c.is_ascii_digit()).find(|t| !t.is_empty())?.parse().ok()
    };
    for line in output.lines() {
        if line.starts_with('#') {
            s.coverage = field(line, "cov: ").unwrap_or(s.coverage);
            s.features = field(line, "ft: ").unwrap_or(s.features);
            s.corpus = field(line, "corp: ").unwrap_or(s.corpus);
        }
        if let Some(v) = line.strip_prefix("stat::number_of_executed_units:") {
            s.executions = v.trim().parse().unwrap_or(s.executions);
        }
    }
    s
}

/// Whether `cargo fuzz` runs here.
pub fn available() -> bool {
    Command::new("cargo")
        .args(["fuzz", "--version"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// Runs `targets` (all when empty) for `seconds` each, printing one line per target.
pub fn run(targets: &[String], seconds: u64) -> Result<Vec<(String, Stats)>> {
    ensure!(
        available(),
        "cargo-fuzz is not installed: `cargo install cargo-fuzz --locked` (libFuzzer is built from its crate)"
    );
    let chosen: Vec<&str> = if targets.is_empty() {
        TARGETS.to_vec()
    } else {
        for t in targets {
            ensure!(TARGETS.contains(&t.as_str()), "unknown fuzz target `{t}`: the targets are {}", TARGETS.join(", "));
        }
        targets.iter().map(String::as_str).collect()
    };
    let root = crate::workspace_root();
    let mut all = Vec::new();
    for target in chosen {
        let corpus = root.join("target/fuzz/corpus").join(target);
        std::fs::create_dir_all(&corpus).with_context(|| format!("creating {}", corpus.display()))?;
        let seeds = root.join("fuzz/corpus").join(target);
        eprintln!("fuzz {target:<11} building and running for {seconds} s ...");
        let output = fuzz_one(&root, target, &corpus, &seeds, seconds)?;
        remove_stale_scratch();
        let stats = parse_stats(&output.1);
        eprintln!(
            "fuzz {target:<11} {} executions in {seconds} s, cov {} ft {}, corpus {}",
            stats.executions, stats.coverage, stats.features, stats.corpus
        );
        if !output.0 {
            let artifact = output.1.lines().rev().find_map(|l| l.split("Test unit written to ").nth(1));
            let tail: Vec<&str> = output.1.lines().rev().take(30).collect();
            bail!(
                "fuzz target `{target}` failed; input saved as {}; last lines:\n{}",
                artifact.unwrap_or("(none)"),
                tail.into_iter().rev().collect::<Vec<_>>().join("\n")
            );
        }
        all.push((target.to_string(), Stats { seconds, ..stats }));
    }
    Ok(all)
}

/// Removes the targets' scratch folders (`activeforce-fuzz-<pid>` in /dev/shm or the
/// temporary folder) whose process has ended.
fn remove_stale_scratch() {
    for base in [Path::new("/dev/shm").to_path_buf(), std::env::temp_dir()] {
        let Ok(entries) = std::fs::read_dir(&base) else { continue };
        for entry in entries.flatten() {
            let name = entry.file_name();
            let Some(pid) = name.to_str().and_then(|n| n.strip_prefix("activeforce-fuzz-")) else { continue };
            if pid.parse::<u32>().is_ok() && !Path::new("/proc").join(pid).exists() {
                let _ = std::fs::remove_dir_all(entry.path());
            }
        }
    }
}

/// One `cargo fuzz run`: whether it succeeded, and its combined output.
fn fuzz_one(root: &Path, target: &str, corpus: &Path, seeds: &Path, seconds: u64) -> Result<(bool, String)> {
    let mut cmd = Command::new("cargo");
    cmd.current_dir(root)
        .env("RUSTC_BOOTSTRAP", "1")
        .args(["fuzz", "run", target])
        .arg("--target-dir")
        .arg(std::env::var_os("ACTIVEFORCE_FUZZ_TARGET_DIR").map_or_else(|| root.join("fuzz/target"), Into::into))
        .arg(corpus)
        .arg(seeds)
        .args(["--", &format!("-max_total_time={seconds}")])
        .args(["-rss_limit_mb=2048", "-malloc_limit_mb=2200", "-timeout=10", "-print_final_stats=1"]);
    let out = cmd.output().with_context(|| format!("running cargo fuzz run {target}"))?;
    let mut text = String::from_utf8_lossy(&out.stdout).into_owned();
    text.push_str(&String::from_utf8_lossy(&out.stderr));
    Ok((out.status.success(), text))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stats_come_from_the_last_status_line_and_the_final_stats() {
        let out = "INFO: seed corpus: files: 4\n#2\tINITED cov: 120 ft: 130 corp: 4/300b exec/s: 0\n\
                   #1024\tpulse  cov: 151 ft: 190 corp: 9/1Kb lim: 4096 exec/s: 512\n\
                   #2048\tDONE   cov: 160 ft: 201 corp: 11/2Kb lim: 4096 exec/s: 1000\n\
                   stat::number_of_executed_units: 2048\nstat::average_exec_per_sec:     1000\n";
        let s = parse_stats(out);
        assert_eq!(s, Stats { executions: 2048, coverage: 160, features: 201, corpus: 11, seconds: 0 });
    }
}
