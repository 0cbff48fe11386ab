//! The run report: one self-contained HTML file, `<run dir>/report.html`, with Table 1
//! (regression and topology metrics, test split), Table 2 (descriptors per step), Table 3
//! (persistence summary per step), the figures (PNG inline, linked to the SVG), the
//! scene, the provenance of every table and the per-stage timings of `pipeline.json`.
//!
//! Links are relative (`figures/…`, `descriptors.parquet`), so the run directory can be
//! moved or zipped whole; the report links only files that exist, and [`write_report`]
//! checks that before it writes. A table or figure that cannot be shown is replaced by a
//! sentence saying which input is missing.
//!
//! ```no_run
//! let path = analysis::report::write_report(std::path::Path::new("out/paper"), &Default::default()).unwrap();
//! println!("{}", path.display());
//! ```

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use shared::io::read_provenance;
use shared::stage::table_path;
use shared::tables::{DescriptorsTable, MetricsTable, TABLE_NAMES};

use crate::error::{Error, Result};
use crate::figures::style::fmt_num;
use crate::figures::{ABLATION_DIR, FigureOptions, FigureSet, RunData, render, summarise_persistence};

/// File name of the report inside the run directory.
pub const REPORT_FILE: &str = "report.html";

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

fn num(v: f64) -> String {
    if v.is_finite() { fmt_num(v) } else { "–".into() }
}

fn opt(v: Option<f64>) -> String {
    v.map_or("–".into(), num)
}

/// An HTML table from a header and rows of already-escaped cells.
fn table(head: &[&str], rows: &[Vec<String>]) -> String {
    let mut s = String::from("<table>\n<thead><tr>");
    for h in head {
        let _ = write!(s, "<th>{}</th>", esc(h));
    }
    s += "</tr></thead>\n<tbody>\n";
    for row in rows {
        s += "<tr>";
        for c in row {
            let _ = write!(s, "<td>{c}</td>");
        }
        s += "</tr>\n";
    }
    s + "</tbody></table>\n"
}

fn note(text: &str) -> String {
    format!("<p class=\"note\">{}</p>\n", esc(text))
}

fn table1(m: Option<&MetricsTable>) -> String {
    let Some(m) = m else {
        return note("Not available: the run directory has no `metrics` table (the learning stages have not run).");
    };
    let rows: Vec<Vec<String>> = (0..m.run.len())
        .filter(|&r| m.split[r] == "test")
        .map(|r| {
            vec![
                esc(&m.run[r]),
                esc(&m.condition[r]),
                m.seed[r].to_string(),
                num(m.lambda[r]),
                num(m.mse[r]),
                num(m.rmse[r]),
                num(m.mae[r]),
                num(m.median_ae[r]),
                num(m.mape[r]),
                num(m.max_error[r]),
                num(m.max_error_x[r]),
                num(m.max_error_y[r]),
                num(m.r2[r]),
                num(m.pair_r2[r]),
                num(m.h0_dominant_lifetime[r]),
                num(m.h1_mean_lifetime[r]),
                num(m.h1_median_lifetime[r]),
                num(m.h1_bars_above_eps[r]),
                num(m.spectral_gap[r]),
                num(m.triangles[r]),
            ]
        })
        .collect();
    if rows.is_empty() {
        return note("Not available: the `metrics` table has no rows with split = test.");
    }
    table(
        &[
            "run",
            "condition",
            "seed",
            "λ",
            "MSE",
            "RMSE",
            "MAE",
            "median AE",
            "MAPE",
            "max error",
            "max |err x|",
            "max |err y|",
            "R²",
            "pair R²",
            "dominant H0",
            "mean H1",
            "median H1",
            "H1 bars > ε",
            "spectral gap",
            "triangles",
        ],
        &rows,
    ) + "<p>Forces in the scene's units; MAPE as defined by the learning crates; topology columns are means \
         over the test snapshots of the predicted networks.</p>\n"
}

fn table2(d: Option<&DescriptorsTable>) -> String {
    let Some(d) = d else {
        return note("Not available: the run directory has no `descriptors` table (the analysis stage has not run).");
    };
    let mut order: Vec<usize> = (0..d.run.len()).collect();
    order.sort_by(|&a, &b| d.run[a].cmp(&d.run[b]).then(d.step[a].cmp(&d.step[b])));
    let rows: Vec<Vec<String>> = order
        .into_iter()
        .map(|r| {
            vec![
                esc(&d.run[r]),
                d.step[r].to_string(),
                d.nodes[r].to_string(),
                d.edges[r].to_string(),
                num(d.mean_degree[r]),
                num(d.avg_clustering[r]),
                num(d.assortativity[r]),
                num(d.spectral_gap[r]),
                num(d.algebraic_connectivity[r]),
                format!("{} ± {}", num(d.modularity[r]), num(d.modularity_std[r])),
                num(d.force_alignment_variance[r]),
                num(d.interaction_strength[r]),
                num(d.avg_edge_distance[r]),
                num(d.triangles[r]),
                num(d.avg_shortest_path[r]),
                d.components[r].to_string(),
                d.largest_component[r].to_string(),
                num(d.rich_club[r]),
            ]
        })
        .collect();
    table(
        &[
            "run",
            "step",
            "nodes",
            "edges",
            "mean degree",
            "clustering",
            "assortativity",
            "spectral gap",
            "alg. connectivity",
            "modularity ± sd",
            "force-alignment var.",
            "interaction strength",
            "mean edge length",
            "triangles",
            "mean path (hops)",
            "components",
            "largest",
            "rich club",
        ],
        &rows,
    ) + "<p>Every descriptor column (weighted variants included) is in \
         <a href=\"descriptors.parquet\">descriptors.parquet</a>.</p>\n"
}

fn table3(run: &RunData, epsilon: f64) -> String {
    let Some(p) = &run.persistence else {
        return note("Not available: the run directory has no `persistence` table (the topology stage has not run).");
    };
    let rows: Vec<Vec<String>> = summarise_persistence(p, epsilon)
        .into_iter()
        .map(|s| {
            vec![
                esc(&s.run),
                s.step.to_string(),
                s.h0_bars.to_string(),
                s.h1_bars.to_string(),
                s.components.to_string(),
                opt(s.dominant_h0),
                opt(s.h1_mean),
                opt(s.h1_median),
                s.h0_above_epsilon.to_string(),
                s.h1_above_epsilon.to_string(),
            ]
        })
        .collect();
    if rows.is_empty() {
        return note("Not available: the `persistence` table has no rows.");
    }
    table(
        &[
            "run",
            "step",
            "H0 bars",
            "H1 bars",
            "components",
            "dominant H0 lifetime",
            "mean H1 lifetime",
            "median H1 lifetime",
            "H0 bars ≥ ε",
            "H1 bars ≥ ε",
        ],
        &rows,
    ) + &format!(
        "<p>Superlevel filtration of the min-max normalised ‖f_ij‖ (lifetimes in [0, 1]); ε = {}; the dominant \
         H0 lifetime is the longest finite H0 bar; essential bars count with length = birth.</p>\n",
        fmt_num(epsilon)
    )
}

/// Links to the ablation's own report and table, where `cargo xtask ablation` wrote them.
fn ablation_html(dir: &Path) -> String {
    let report = format!("{ABLATION_DIR}/report.md");
    let table = format!("{ABLATION_DIR}/metrics.parquet");
    let links: Vec<String> = [(&report, "paired statistics (report.md)"), (&table, "every run's metrics")]
        .into_iter()
        .filter(|(p, _)| dir.join(p).exists())
        .map(|(p, what)| format!("<a href=\"{}\">{}</a>", esc(p), esc(what)))
        .collect();
    if links.is_empty() {
        return note("Not available: no `ablation/` folder in the run directory (run `cargo xtask ablation`).");
    }
    format!("<p>The ablation study: {}. Its figures are <a href=\"#ablation_bars\">below</a>.</p>\n", links.join(", "))
}

fn rel(dir: &Path, path: &Path) -> String {
    path.strip_prefix(dir).unwrap_or(path).to_string_lossy().replace('\\', "/")
}

fn figures_html(dir: &Path, set: &FigureSet) -> String {
    let mut s = String::new();
    for f in &set.figures {
        let (png, svg) = (rel(dir, &f.png), rel(dir, &f.svg));
        let _ = writeln!(
            s,
            "<figure id=\"{stem}\"><a href=\"{svg}\"><img src=\"{png}\" alt=\"{title}\" width=\"{w}\"></a>\
             <figcaption><b>{title}.</b> {caption} (<a href=\"{svg}\">SVG</a>, <a href=\"{png}\">PNG</a>)</figcaption></figure>",
            stem = f.stem,
            svg = esc(&svg),
            png = esc(&png),
            title = esc(&f.title),
            w = f.size.0.min(1100),
            caption = esc(&f.caption),
        );
    }
    if !set.omitted.is_empty() {
        s += "<p>Not drawn:</p>\n<ul>\n";
        for o in &set.omitted {
            let _ = writeln!(s, "<li><code>{}</code>: {}</li>", esc(o.stem), esc(&o.reason));
        }
        s += "</ul>\n";
    }
    s
}

fn provenance_html(dir: &Path) -> Result<String> {
    let mut rows = Vec::new();
    let mut files: Vec<(String, PathBuf)> = TABLE_NAMES.iter().map(|t| (t.to_string(), table_path(dir, t))).collect();
    files.push((format!("{ABLATION_DIR}/metrics"), table_path(&dir.join(ABLATION_DIR), "metrics")));
    for (name, path) in files {
        if !path.exists() {
            continue;
        }
        let link = format!("<a href=\"{}\">{}</a>", esc(&rel(dir, &path)), esc(&name));
        match read_provenance(&path)? {
            Some(p) => {
                let inputs: Vec<String> = p
                    .inputs
                    .iter()
                    .map(|(k, v)| format!("{} <code>{}</code>", esc(k), esc(&v[..v.len().min(12)])))
                    .collect();
                rows.push(vec![
                    link,
                    esc(&p.stage),
                    esc(&p.crate_version),
                    format!("<code>{}</code>", esc(&p.scene_hash[..p.scene_hash.len().min(12)])),
                    p.seed.to_string(),
                    if inputs.is_empty() { "–".into() } else { inputs.join("<br>") },
                ]);
            }
            None => rows.push(vec![
                link,
                "(no provenance footer)".into(),
                String::new(),
                String::new(),
                String::new(),
                String::new(),
            ]),
        }
    }
    if rows.is_empty() {
        return Ok(note("No tables in the run directory."));
    }
    Ok(table(&["table", "stage", "version", "scene hash", "seed", "inputs (BLAKE3, first 12 hex)"], &rows)
        + "<p>The full JSON is in each file's Parquet footer under <code>activeforce.provenance</code>.</p>\n")
}

/// The component plan `cargo xtask pipeline` wrote (`components.txt`: one line per
/// component, `runs` or `skipped`, its name and why).
fn components_html(dir: &Path) -> String {
    match std::fs::read_to_string(dir.join("components.txt")) {
        Ok(text) => {
            let mut h = String::from("<ul>\n");
            for line in text.lines().filter(|l| !l.trim().is_empty()) {
                let _ = writeln!(h, "<li><code>{}</code></li>", esc(line));
            }
            h + "</ul>\n"
        }
        Err(_) => note("Not available: no `components.txt` (the run was not made by `cargo xtask pipeline`)."),
    }
}

fn timings_html(dir: &Path) -> Result<String> {
    let path = dir.join("pipeline.json");
    if !path.exists() {
        return Ok(note("Not available: no `pipeline.json` (the run was not made by `cargo xtask pipeline`)."));
    }
    let text =
        std::fs::read_to_string(&path).map_err(|e| Error::Output { path: path.clone(), message: e.to_string() })?;
    let value: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| Error::Output { path: path.clone(), message: format!("not JSON: {e}") })?;
    let Some(items) = value.as_array() else {
        return Err(Error::Output { path, message: "expected a JSON array of stage outcomes".into() });
    };
    let mut total = 0.0;
    let mut rows = Vec::new();
    for (k, item) in items.iter().enumerate() {
        let field = |key: &str| {
            item.get(key)
                .ok_or_else(|| Error::Output { path: path.clone(), message: format!("entry {k} has no `{key}`") })
        };
        let seconds = field("seconds")?.as_f64().unwrap_or(f64::NAN);
        total += if seconds.is_finite() { seconds } else { 0.0 };
        rows.push(vec![
            esc(field("stage")?.as_str().unwrap_or("?")),
            esc(field("status")?.as_str().unwrap_or("?")),
            format!("{seconds:.3}"),
            esc(field("summary")?.as_str().unwrap_or("")),
        ]);
    }
    rows.push(vec!["<b>total</b>".into(), String::new(), format!("<b>{total:.3}</b>"), String::new()]);
    Ok(table(&["stage", "status", "wall s", "summary"], &rows)
        + "<p>Wall-clock seconds of the last pipeline invocation (0 for stages skipped as up to date).</p>\n")
}

const STYLE: &str = "body{font-family:system-ui,sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222}\
table{border-collapse:collapse;font-size:0.85em;margin:0.5em 0;display:block;overflow-x:auto}\
th,td{border:1px solid #ccc;padding:2px 6px;text-align:right}th{background:#f0f0f0}\
td:first-child,th:first-child{text-align:left}figure{margin:1.5em 0}img{max-width:100%;height:auto;border:1px solid #ddd}\
figcaption{font-size:0.9em}.note{color:#a33}pre{background:#f6f6f6;padding:0.5em;overflow-x:auto}";

/// The local (relative) targets of every `href` and `src` in `html`.
pub fn local_links(html: &str) -> Vec<String> {
    let mut out = Vec::new();
    for attr in ["href=\"", "src=\""] {
        let mut rest = html;
        while let Some(k) = rest.find(attr) {
            rest = &rest[k + attr.len()..];
            let end = rest.find('"').unwrap_or(rest.len());
            let target = rest[..end].replace("&amp;", "&");
            if !(target.starts_with('#') || target.contains("://") || target.starts_with("mailto:")) {
                out.push(target);
            }
            rest = &rest[end..];
        }
    }
    out
}

/// Renders the figures into `<dir>/figures/` and writes `<dir>/report.html`; returns its
/// path.
pub fn write_report(dir: &Path, options: &FigureOptions) -> Result<PathBuf> {
    let run = RunData::load(dir)?;
    let set = render(&run, options)?;
    let name = run.scene.as_ref().map_or_else(|| dir.display().to_string(), |s| s.name.clone());
    let epsilon = run.scene.as_ref().map_or(1e-4, |s| s.topology.epsilon);
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>activeforce report: {n}</title>\
         <style>{STYLE}</style></head><body>\n<h1>activeforce run report: {n}</h1>\n",
        n = esc(&name)
    );
    if let Some(s) = &run.scene {
        let _ = writeln!(
            h,
            "<p>{} particles in a periodic box of side {}, {} recorded steps{}; seed {}.</p>",
            s.particles.count,
            fmt_num(s.domain.side),
            run.steps().len(),
            if s.fluid.is_some() { ", with a lattice-Boltzmann fluid" } else { ", no fluid" },
            s.seed
        );
    }
    h += "<ul><li><a href=\"#table1\">Table 1: metrics</a></li><li><a href=\"#table2\">Table 2: descriptors</a></li>\
          <li><a href=\"#table3\">Table 3: persistence</a></li><li><a href=\"#ablation\">Ablation</a></li><li><a href=\"#figures\">Figures</a></li>\
          <li><a href=\"#scene\">Scene</a></li><li><a href=\"#provenance\">Provenance</a></li>\
          <li><a href=\"#components\">Components</a></li><li><a href=\"#timings\">Timings</a></li></ul>\n";
    h += "<h2 id=\"table1\">Table 1: regression and topology metrics (test split)</h2>\n";
    h += &table1(run.metrics.as_ref());
    h += "<h2 id=\"table2\">Table 2: network descriptors per step</h2>\n";
    h += &table2(run.descriptors.as_ref());
    h += "<h2 id=\"table3\">Table 3: persistence summary per step</h2>\n";
    h += &table3(&run, epsilon);
    h += "<h2 id=\"ablation\">Ablation</h2>\n";
    h += &ablation_html(dir);
    h += "<h2 id=\"figures\">Figures</h2>\n";
    h += &figures_html(dir, &set);
    h += "<h2 id=\"scene\">Scene</h2>\n";
    let scene_path = dir.join("scene.toml");
    match std::fs::read_to_string(&scene_path) {
        Ok(text) => {
            let _ = write!(
                h,
                "<p>The resolved scene (<a href=\"scene.toml\">scene.toml</a>):</p>\n<pre>{}</pre>\n",
                esc(&text)
            );
        }
        Err(_) => h += &note("Not available: no `scene.toml` in the run directory."),
    }
    h += "<h2 id=\"provenance\">Provenance</h2>\n";
    h += &provenance_html(dir)?;
    h += "<h2 id=\"components\">What ran, what was skipped, and why</h2>\n";
    h += &components_html(dir);
    h += "<h2 id=\"timings\">Per-stage timings</h2>\n";
    h += &timings_html(dir)?;
    h += "</body></html>\n";

    let path = dir.join(REPORT_FILE);
    for link in local_links(&h) {
        if !dir.join(&link).exists() {
            return Err(Error::Output {
                path,
                message: format!("the report would link `{link}`, which does not exist"),
            });
        }
    }
    let tmp = dir.join(format!(".{REPORT_FILE}.tmp"));
    std::fs::write(&tmp, &h).map_err(|e| Error::Output { path: tmp.clone(), message: e.to_string() })?;
    std::fs::rename(&tmp, &path).map_err(|e| Error::Output { path: path.clone(), message: e.to_string() })?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn local_links_skip_anchors_and_urls() {
        let html = r##"<a href="#x">a</a><img src="figures/a.png"><a href="https://e.org">b</a><a href="t.parquet">"##;
        assert_eq!(local_links(html), vec!["t.parquet".to_string(), "figures/a.png".to_string()]);
    }

    #[test]
    fn an_empty_run_directory_gives_a_report_of_notes_with_no_broken_links() {
        let dir = tempfile::tempdir().unwrap();
        let path = write_report(dir.path(), &FigureOptions::default()).unwrap();
        let html = std::fs::read_to_string(path).unwrap();
        for missing in ["no `metrics` table", "no `descriptors` table", "no `persistence` table", "no `ablation/`"] {
            assert!(html.contains(missing), "says {missing}");
        }
        assert!(html.contains("fig2a_snapshot") && html.contains("no `particles` table"));
        for link in local_links(&html) {
            assert!(dir.path().join(&link).exists(), "{link}");
        }
    }

    #[test]
    fn a_missing_run_directory_is_an_error_naming_it() {
        let e = write_report(Path::new("/nonexistent/run"), &FigureOptions::default()).unwrap_err().to_string();
        assert!(e.contains("/nonexistent/run"), "{e}");
    }

    #[test]
    fn escaping() {
        assert_eq!(esc("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
    }
}
