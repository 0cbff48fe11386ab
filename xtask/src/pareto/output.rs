//! The files of `cargo xtask pareto`: `pareto.csv` (every point), per (family, error)
//! group a CSV and a chart, the steric map as CSV and chart, and `neighbour_methods.csv`.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

use super::{ParetoPoint, SearchRow, StericRow, chart, groups};

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) { format!("\"{}\"", s.replace('"', "\"\"")) } else { s.to_string() }
}

/// CSV of points (header first).
pub fn points_csv(points: &[ParetoPoint]) -> String {
    let mut s = String::from(
        "family,knob,value,cost_seconds,cost_ops,cost_ops_name,error,error_name,front_seconds,front_ops,note\n",
    );
    for p in points {
        s += &format!(
            "{},{},{},{},{},{},{},{},{},{},{}\n",
            csv_field(&p.family),
            csv_field(&p.knob),
            csv_field(&p.value),
            p.cost_seconds,
            p.cost_ops,
            csv_field(&p.cost_ops_name),
            p.error,
            csv_field(&p.error_name),
            p.front_seconds,
            p.front_ops,
            csv_field(&p.note)
        );
    }
    s
}

/// CSV of the steric map.
pub fn steric_csv(rows: &[StericRow]) -> String {
    let mut s = String::from("diameter,dt,outcome,step,steps,stable_dt,suggested_dt,message\n");
    for r in rows {
        s += &format!(
            "{},{},{},{},{},{},{},{}\n",
            r.diameter,
            r.dt,
            r.outcome,
            r.step,
            r.steps,
            r.stable_dt,
            r.suggested_dt,
            csv_field(&r.message)
        );
    }
    s
}

/// A file-name slug.
pub fn slug(s: &str) -> String {
    let mut out = String::new();
    for c in s.chars() {
        if c.is_ascii_alphanumeric() {
            out.push(c.to_ascii_lowercase());
        } else if !out.ends_with('_') {
            out.push('_');
        }
    }
    out.trim_matches('_').to_string()
}

/// Writes one CSV and one chart (PNG + SVG) per (family, error) group, the combined
/// `pareto.csv`, and the steric map; returns the files written.
pub fn write_outputs(points: &[ParetoPoint], steric: &[StericRow], dir: &Path) -> Result<Vec<PathBuf>> {
    write_all(points, steric, &[], dir)
}

/// [`write_outputs`] plus `neighbour_methods.csv` when `search` is not empty.
pub fn write_all(
    points: &[ParetoPoint],
    steric: &[StericRow],
    search: &[SearchRow],
    dir: &Path,
) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut files = Vec::new();
    let all = dir.join("pareto.csv");
    shared::io::write_atomic(&all, points_csv(points).as_bytes())?;
    files.push(all);
    for (family, error) in groups(points) {
        let group: Vec<ParetoPoint> =
            points.iter().filter(|p| p.family == family && p.error_name == error).cloned().collect();
        let name = format!("pareto_{}__{}", slug(&family), slug(&error));
        let csv = dir.join(format!("{name}.csv"));
        shared::io::write_atomic(&csv, points_csv(&group).as_bytes())?;
        files.push(csv);
        files.extend(chart::pareto_chart(&group, &family, &error, dir, &name)?);
    }
    if !steric.is_empty() {
        let csv = dir.join("steric_map.csv");
        shared::io::write_atomic(&csv, steric_csv(steric).as_bytes())?;
        files.push(csv);
        files.extend(chart::steric_chart(steric, dir)?);
    }
    if !search.is_empty() {
        let csv = dir.join("neighbour_methods.csv");
        let mut text = String::from("method,seconds_per_rebuild,pairs\n");
        for r in search {
            text += &format!("{},{},{}\n", r.method, r.seconds, r.pairs);
        }
        shared::io::write_atomic(&csv, text.as_bytes())?;
        files.push(csv);
    }
    Ok(files)
}
