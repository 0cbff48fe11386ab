//! `cargo xtask bench-report`: writes `docs/performance.md` from benchmark outputs.
//!
//! With `--run` it first runs each crate's criterion benchmarks with `CRITERION_HOME` set
//! to `target/bench-report/<crate>/`, so every measurement is filed under the crate that
//! made it. It then reads, per crate, each benchmark's `new/benchmark.json` and
//! `new/estimates.json` (criterion's own output) and any reference-script results in
//! `target/bench-report/reference/*.json`, and renders one table per criterion group:
//! the median time with its 95 % interval, the throughput where the benchmark declares
//! one, and the ratio to the group's first row (all rows of a group are measured in the
//! same run). Each crate's section records the blake3 digest of the crate's `src/` and
//! `benches/` at measurement time (kept in `target/bench-report/<crate>/measured-sources`,
//! so rewriting the report without `--run` keeps the digests of the code measured); `--check` recomputes the digests and names every crate
//! whose code changed since, and fails when the file is missing or was edited by hand.
//!
//! A reference result is a JSON object
//! `{"title": "...", "command": "...", "columns": ["...", ...], "rows": [[...], ...]}`
//! rendered as a table under its title.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result, bail, ensure};
use serde::Deserialize;

use crate::workspace_root;

/// The crates with criterion benchmarks, in the order of the report.
pub const CRATES: &[&str] = &["lbm", "particles", "graph", "egnn", "topology", "analysis"];

/// Each crate's criterion bench target (`crates/<crate>/benches/<name>.rs`).
fn bench_target(krate: &str) -> &'static str {
    match krate {
        "lbm" => "mlups",
        "particles" => "simulate",
        "graph" => "search",
        "egnn" => "step",
        "topology" => "persistence",
        _ => "descriptors",
    }
}

/// Where the report is written, relative to the workspace root.
pub const REPORT: &str = "docs/performance.md";

const DIGEST_KEY: &str = "<!-- body-digest:";
const SOURCE_KEY: &str = "<!-- sources";

/// Options of the command.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// Run the benchmarks first (release build; minutes to tens of minutes).
    pub run: bool,
    /// With `run`: criterion's `--quick` mode (fewer samples, wider intervals).
    pub quick: bool,
    /// Only these crates (default: all of [`CRATES`]).
    pub crates: Vec<String>,
    /// Check the existing report instead of writing it.
    pub check: bool,
}

/// Runs the command.
pub fn run(options: &Options) -> Result<()> {
    let root = workspace_root();
    if options.check {
        let report = check(&root)?;
        println!("{report}");
        return Ok(());
    }
    let crates: Vec<String> = if options.crates.is_empty() {
        CRATES.iter().map(|s| s.to_string()).collect()
    } else {
        for c in &options.crates {
            ensure!(CRATES.contains(&c.as_str()), "--crate {c}: expected one of {}", CRATES.join(", "));
        }
        options.crates.clone()
    };
    let out = root.join("target/bench-report");
    if options.run {
        for c in &crates {
            run_benches(&root, &out, c, options.quick)?;
        }
    }
    let text = render(&root, &out, &command_line(options))?;
    shared::io::write_atomic(&root.join(REPORT), text.as_bytes())?;
    println!("wrote {REPORT}");
    Ok(())
}

fn command_line(options: &Options) -> String {
    let mut cmd = String::from("cargo xtask bench-report");
    if options.run {
        cmd += " --run";
    }
    if options.quick {
        cmd += " --quick";
    }
    for c in &options.crates {
        cmd += &format!(" --crate {c}");
    }
    cmd
}

/// File beside a crate's criterion results holding the digest of the code they measured.
const MEASURED: &str = "measured-sources";

fn run_benches(root: &Path, out: &Path, krate: &str, quick: bool) -> Result<()> {
    let home = out.join(krate);
    let target = bench_target(krate);
    let digest = source_digest(root, krate)?;
    eprintln!("bench-report: cargo bench --workspace --bench {target} (results in {})", home.display());
    // `--workspace` with one bench target: every crate resolves the same features, so all
    // benchmarks share one release build of the dependencies.
    let mut cmd = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    cmd.current_dir(root).env("CRITERION_HOME", &home).args(["bench", "--workspace", "--bench", target, "--"]);
    if quick {
        cmd.arg("--quick");
    }
    let status = cmd.status().with_context(|| format!("running cargo bench --bench {target}"))?;
    ensure!(status.success(), "cargo bench --bench {target} failed ({status})");
    shared::io::write_atomic(&home.join(MEASURED), digest.as_bytes())?;
    Ok(())
}

/// The digest of the code a crate's results measured: recorded by `--run`, else the one
/// the existing report gives (results kept from an earlier run), else `unrecorded`.
fn measured_digest(root: &Path, out: &Path, krate: &str) -> String {
    if let Ok(d) = std::fs::read_to_string(out.join(krate).join(MEASURED)) {
        return d.trim().to_string();
    }
    let previous = std::fs::read_to_string(root.join(REPORT)).unwrap_or_default();
    let prefix = format!("{SOURCE_KEY} {krate} ");
    previous
        .lines()
        .find_map(|l| l.strip_prefix(&prefix).and_then(|r| r.strip_suffix("-->")).map(|d| d.trim().to_string()))
        .unwrap_or_else(|| "unrecorded".into())
}

#[derive(Debug, Deserialize)]
struct BenchmarkJson {
    group_id: String,
    function_id: Option<String>,
    value_str: Option<String>,
    throughput: Option<serde_json::Value>,
}

#[derive(Debug, Deserialize)]
struct Estimate {
    point_estimate: f64,
    confidence_interval: Interval,
}

#[derive(Debug, Deserialize)]
struct Interval {
    lower_bound: f64,
    upper_bound: f64,
}

#[derive(Debug, Deserialize)]
struct Estimates {
    median: Estimate,
}

/// One criterion benchmark's median.
#[derive(Debug, Clone)]
struct Row {
    /// The benchmark's function (criterion's function id).
    function: String,
    /// Its parameter (criterion's value string, or a numeric last path segment).
    value: Option<String>,
    median_ns: f64,
    low_ns: f64,
    high_ns: f64,
    /// (amount, unit) per iteration, e.g. (1.6e6, "elements").
    throughput: Option<(f64, String)>,
    /// When criterion wrote it: the benchmarks' order in their file.
    written: std::time::SystemTime,
}

#[derive(Debug, Deserialize)]
struct Reference {
    title: String,
    command: String,
    columns: Vec<String>,
    rows: Vec<Vec<serde_json::Value>>,
}

/// Every `new/benchmark.json` below `dir`, grouped by criterion group in file order.
fn read_criterion(dir: &Path) -> Result<BTreeMap<String, Vec<Row>>> {
    let mut found = Vec::new();
    collect(dir, &mut found)?;
    let mut groups: BTreeMap<String, Vec<Row>> = BTreeMap::new();
    for bench in found {
        let read = |name: &str| -> Result<String> {
            let p = bench.join(name);
            std::fs::read_to_string(&p).with_context(|| format!("reading {}", p.display()))
        };
        let b: BenchmarkJson = serde_json::from_str(&read("benchmark.json")?)
            .with_context(|| format!("{}: not criterion's benchmark.json", bench.join("benchmark.json").display()))?;
        let e: Estimates = serde_json::from_str(&read("estimates.json")?)
            .with_context(|| format!("{}: not criterion's estimates.json", bench.join("estimates.json").display()))?;
        let (function, value) = match (b.function_id, b.value_str) {
            (Some(f), Some(v)) => (f, Some(v)),
            (Some(f), None) => match f.rsplit_once('/') {
                Some((head, tail)) if tail.chars().all(|c| c.is_ascii_digit()) => {
                    (head.to_string(), Some(tail.to_string()))
                }
                _ => (f, None),
            },
            (None, v) => (String::new(), v),
        };
        let throughput = b
            .throughput
            .as_ref()
            .and_then(|t| t.as_object())
            .and_then(|o| o.iter().next())
            .and_then(|(unit, amount)| amount.as_f64().map(|a| (a, unit.to_lowercase())));
        groups.entry(b.group_id).or_default().push(Row {
            function,
            value,
            median_ns: e.median.point_estimate,
            low_ns: e.median.confidence_interval.lower_bound,
            high_ns: e.median.confidence_interval.upper_bound,
            throughput,
            written: std::fs::metadata(bench.join("estimates.json")).and_then(|m| m.modified())?,
        });
    }
    for rows in groups.values_mut() {
        rows.sort_by_key(|r| r.written);
    }
    Ok(groups)
}

/// Splits an id into text and number runs so `n=1000` sorts after `n=200`.
fn natural_key(id: &str) -> Vec<(String, u64)> {
    let mut key = Vec::new();
    let mut text = String::new();
    let mut num: Option<u64> = None;
    for ch in id.chars() {
        match (ch.to_digit(10), num) {
            (Some(d), Some(n)) => num = Some(n.saturating_mul(10).saturating_add(d as u64)),
            (Some(d), None) => num = Some(d as u64),
            (None, Some(n)) => {
                key.push((std::mem::take(&mut text), n));
                num = None;
                text.push(ch);
            }
            (None, None) => text.push(ch),
        }
    }
    key.push((text, num.unwrap_or(0)));
    key
}

fn collect(dir: &Path, found: &mut Vec<PathBuf>) -> Result<()> {
    for p in sorted_entries(dir)? {
        if p.file_name().is_some_and(|n| n == "new") && p.join("benchmark.json").is_file() {
            found.push(p);
        } else if p.is_dir() && p.file_name().is_some_and(|n| n != "report" && n != "base" && n != "change") {
            collect(&p, found)?;
        }
    }
    Ok(())
}

/// The entries of `dir`, sorted by path (empty when `dir` is not a directory).
fn sorted_entries(dir: &Path) -> Result<Vec<PathBuf>> {
    if !dir.is_dir() {
        return Ok(Vec::new());
    }
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("listing {}", dir.display()))?
        .map(|e| e.map(|e| e.path()))
        .collect::<std::io::Result<_>>()?;
    entries.sort();
    Ok(entries)
}

/// `v` in the largest of `units` (factor, name; descending, last factor 1) it reaches.
fn scaled(v: f64, units: &[(f64, &'static str)]) -> (f64, &'static str) {
    let &(factor, name) = units.iter().find(|(f, _)| v >= *f).unwrap_or(&units[units.len() - 1]);
    (v / factor, name)
}

fn time(ns: f64) -> String {
    let (v, unit) = scaled(ns, &[(1e9, "s"), (1e6, "ms"), (1e3, "µs"), (1.0, "ns")]);
    format!("{} {unit}", significant(v))
}

fn significant(v: f64) -> String {
    if v >= 100.0 {
        format!("{v:.0}")
    } else if v >= 10.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

fn rate(amount: f64, unit: &str, ns: f64) -> String {
    let per_s = amount / (ns * 1e-9);
    let (v, prefix) = scaled(per_s, &[(1e9, "G"), (1e6, "M"), (1e3, "k"), (1.0, "")]);
    let unit = match unit {
        "bytes" | "bytesdecimal" => "B",
        "elements" => "elem",
        other => other,
    };
    format!("{} {prefix}{unit}/s", significant(v))
}

/// The blake3 digest of a crate's `src/` and `benches/` files (sorted paths and contents).
fn source_digest(root: &Path, krate: &str) -> Result<String> {
    let mut files = Vec::new();
    for sub in ["src", "benches"] {
        walk(&root.join("crates").join(krate).join(sub), &mut files)?;
    }
    files.sort();
    let mut h = blake3::Hasher::new();
    for f in &files {
        let rel = f.strip_prefix(root).unwrap_or(f);
        h.update(rel.to_string_lossy().as_bytes());
        h.update(&[0]);
        h.update(&std::fs::read(f).with_context(|| format!("reading {}", f.display()))?);
        h.update(&[0]);
    }
    Ok(h.finalize().to_hex()[..16].to_string())
}

fn walk(dir: &Path, files: &mut Vec<PathBuf>) -> Result<()> {
    for p in sorted_entries(dir)? {
        if p.is_dir() {
            walk(&p, files)?;
        } else {
            files.push(p);
        }
    }
    Ok(())
}

fn git(root: &Path, args: &[&str]) -> Option<String> {
    let out = Command::new("git").current_dir(root).args(args).output().ok()?;
    out.status.success().then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(str::trim)
                .map(String::from)
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string())
}

/// Days since 1970-01-01 to (year, month, day): Hinnant's civil-from-days algorithm.
fn civil(days: i64) -> (i64, u32, u32) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    (yoe + era * 400 + i64::from(m <= 2), m, d)
}

fn utc_now() -> String {
    let secs =
        std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs() as i64).unwrap_or(0);
    let (y, m, d) = civil(secs.div_euclid(86_400));
    let s = secs.rem_euclid(86_400);
    format!("{y:04}-{m:02}-{d:02} {:02}:{:02} UTC", s / 3600, (s / 60) % 60)
}

fn render(root: &Path, out: &Path, command: &str) -> Result<String> {
    let commit = git(root, &["rev-parse", "--short=10", "HEAD"]).unwrap_or_else(|| "unknown".into());
    let dirty = git(root, &["status", "--porcelain", "--untracked-files=no"]).is_some_and(|s| !s.is_empty());
    let mut body = String::new();
    let mut any = false;
    for krate in CRATES {
        let groups = read_criterion(&out.join(krate))?;
        if groups.is_empty() {
            continue;
        }
        any = true;
        writeln!(body, "\n## {krate}\n")?;
        writeln!(body, "{SOURCE_KEY} {krate} {} -->", measured_digest(root, out, krate))?;
        writeln!(body, "Benchmarks: `crates/{krate}/benches/`.\n")?;
        for (group, rows) in &groups {
            writeln!(body, "### {group}\n")?;
            table(&mut body, group, rows)?;
            writeln!(body)?;
        }
    }
    let refs = out.join("reference");
    let mut ref_files = sorted_entries(&refs)?;
    ref_files.retain(|p| p.extension().is_some_and(|e| e == "json"));
    if !ref_files.is_empty() {
        writeln!(body, "\n## Reference implementations\n")?;
    }
    for p in ref_files {
        let text = std::fs::read_to_string(&p).with_context(|| format!("reading {}", p.display()))?;
        let r: Reference = serde_json::from_str(&text)
            .with_context(|| format!("{}: expected {{title, command, columns, rows}}", p.display()))?;
        any = true;
        writeln!(body, "### {}\n\nCommand: `{}`\n", r.title, r.command)?;
        writeln!(body, "| {} |", r.columns.join(" | "))?;
        writeln!(body, "|{}", "---|".repeat(r.columns.len()))?;
        for row in &r.rows {
            ensure!(
                row.len() == r.columns.len(),
                "{}: a row has {} cells for {} columns",
                p.display(),
                row.len(),
                r.columns.len()
            );
            let cells: Vec<String> = row
                .iter()
                .map(|v| match v {
                    serde_json::Value::String(s) => s.clone(),
                    serde_json::Value::Number(n) => n.as_f64().map(significant_any).unwrap_or_else(|| n.to_string()),
                    other => other.to_string(),
                })
                .collect();
            writeln!(body, "| {} |", cells.join(" | "))?;
        }
        writeln!(body)?;
    }
    if !any {
        bail!(
            "no benchmark results under {}: run `cargo xtask bench-report --run` (or `--run --quick`)",
            out.display()
        );
    }
    let mut head = String::new();
    writeln!(head, "# Performance")?;
    writeln!(head)?;
    writeln!(
        head,
        "Generated by `{command}` on {}, {}, at commit {commit}{}. Do not edit: rerun the command \
         (`cargo xtask bench-report --check` names the sections whose code has changed since).",
        utc_now(),
        cpu_model(),
        if dirty { " with uncommitted changes" } else { "" }
    )?;
    writeln!(
        head,
        "\nTimes are criterion medians ± the half-width of the median's 95 % interval, in the bench \
         profile (optimised, `cargo bench`). A ratio compares a cell with the first column of its \
         row, both measured in the same run."
    )?;
    let digest = blake3::hash(body.as_bytes()).to_hex()[..16].to_string();
    Ok(format!("{head}{body}{DIGEST_KEY} {digest} -->\n"))
}

/// One criterion group as a table: a row per parameter value and a column per function
/// when the benchmarks have parameters, else a row per benchmark. A cell is the median,
/// the half-width of its 95 % interval in per cent, the throughput where declared, and,
/// beyond the first column, the ratio to the first column's median in the same row.
fn table(body: &mut String, group: &str, rows: &[Row]) -> Result<()> {
    let cell = |r: &Row, base: Option<f64>| {
        let half = 50.0 * (r.high_ns - r.low_ns) / r.median_ns;
        let mut c = format!("{} ±{half:.0} %", time(r.median_ns));
        if let Some((amount, unit)) = &r.throughput {
            c += &format!(", {}", rate(*amount, unit, r.median_ns));
        }
        if let Some(b) = base {
            c += &format!(" ({:.2}×)", r.median_ns / b);
        }
        c
    };
    let mut functions: Vec<&str> = Vec::new();
    let mut values: Vec<&str> = Vec::new();
    for r in rows {
        if !functions.contains(&r.function.as_str()) {
            functions.push(&r.function);
        }
        if let Some(v) = &r.value {
            if !values.contains(&v.as_str()) {
                values.push(v);
            }
        }
    }
    if rows.iter().all(|r| r.value.is_some()) {
        values.sort_by_cached_key(|v| natural_key(v));
        writeln!(body, "| parameter | {} |", functions.join(" | "))?;
        writeln!(body, "|---|{}", "---|".repeat(functions.len()))?;
        for v in values {
            let find = |f: &str| rows.iter().find(|r| r.function == f && r.value.as_deref() == Some(v));
            let base = find(functions[0]).map(|r| r.median_ns);
            let cells: Vec<String> = functions
                .iter()
                .enumerate()
                .map(|(k, f)| find(f).map(|r| cell(r, if k == 0 { None } else { base })).unwrap_or_default())
                .collect();
            writeln!(body, "| {v} | {} |", cells.join(" | "))?;
        }
    } else {
        writeln!(body, "| benchmark | median ±95 % interval |")?;
        writeln!(body, "|---|---|")?;
        for r in rows {
            let parts: Vec<&str> = [Some(r.function.as_str()), r.value.as_deref()]
                .into_iter()
                .flatten()
                .filter(|s| !s.is_empty())
                .collect();
            let id = if parts.is_empty() { group.to_string() } else { parts.join("/") };
            writeln!(body, "| {id} | {} |", cell(r, None))?;
        }
    }
    Ok(())
}

fn significant_any(v: f64) -> String {
    if v == v.trunc() && v.abs() < 1e15 {
        format!("{v:.0}")
    } else if v.abs() >= 1.0 || v == 0.0 {
        significant(v)
    } else {
        format!("{v:.3e}")
    }
}

/// Checks `docs/performance.md`: generated (its body digest holds) and, per crate section,
/// whether the crate's code changed since it was measured. Returns the lines to print.
pub fn check(root: &Path) -> Result<String> {
    let path = root.join(REPORT);
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("{}: missing; generate it with `cargo xtask bench-report --run`", path.display()))?;
    let (rest, digest_line) = text
        .trim_end()
        .rsplit_once('\n')
        .with_context(|| format!("{}: not generated by `cargo xtask bench-report`", path.display()))?;
    let recorded = digest_line
        .strip_prefix(DIGEST_KEY)
        .and_then(|s| s.strip_suffix("-->"))
        .map(str::trim)
        .with_context(|| format!("{}: last line is not its body digest; regenerate it", path.display()))?;
    let body_start = rest.find("\n## ").map(|i| i + 1).unwrap_or(rest.len());
    let body = format!("\n{}\n", &rest[body_start..]);
    let actual = blake3::hash(body.as_bytes()).to_hex()[..16].to_string();
    ensure!(
        actual == recorded,
        "{}: edited by hand (body digest {actual}, recorded {recorded}); regenerate it with `cargo xtask bench-report`",
        path.display()
    );
    let mut lines = Vec::new();
    let mut stale = 0;
    for line in text.lines().filter(|l| l.starts_with(SOURCE_KEY)) {
        let mut parts = line.trim_start_matches(SOURCE_KEY).trim_end_matches("-->").split_whitespace();
        let (Some(krate), Some(then)) = (parts.next(), parts.next()) else {
            bail!("{}: malformed line `{line}`", path.display());
        };
        let now = source_digest(root, krate)?;
        if now == then {
            lines.push(format!("{krate}: up to date"));
        } else {
            stale += 1;
            lines.push(format!(
                "{krate}: stale: crates/{krate} changed since it was measured; rerun `cargo xtask bench-report --run --crate {krate}`"
            ));
        }
    }
    lines.push(format!("{REPORT}: generated; {stale} of {} sections older than their code", lines.len()));
    Ok(lines.join("\n"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn civil_dates_match_known_days() {
        assert_eq!(civil(0), (1970, 1, 1));
        assert_eq!(civil(11_016), (2000, 2, 29));
        assert_eq!(civil(20_811), (2026, 12, 24));
    }

    #[test]
    fn times_and_rates_take_the_largest_unit_they_reach() {
        assert_eq!(time(2.5e6), "2.50 ms");
        assert_eq!(time(999.0), "999 ns");
        assert_eq!(time(0.5), "0.50 ns");
        assert_eq!(rate(1e6, "elements", 1e6), "1.00 Gelem/s");
        assert_eq!(rate(10.0, "bytes", 1e9), "10.0 B/s");
    }

    #[test]
    fn ids_sort_by_their_numbers() {
        let mut ids = vec!["cells/10000", "cells/1000", "cells/200"];
        ids.sort_by_key(|s| natural_key(s));
        assert_eq!(ids, ["cells/200", "cells/1000", "cells/10000"]);
    }
}
