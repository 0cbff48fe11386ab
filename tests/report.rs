//! Figures and report of a tiny-scene pipeline run: every figure is drawn at its size
//! and is not blank, the report links only files that exist, and a figure whose table
//! is missing is reported as left out with the reason.

use std::path::Path;

use analysis::figures::{FigureOptions, RunData, render};
use shared::Scene;
use shared::tables::MetricsTable;

fn tiny() -> Scene {
    Scene::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/scenes/tiny.toml")).unwrap()
}

/// Decodes a PNG and returns (width, height, variance of the grey levels).
fn png_stats(path: &Path) -> (u32, u32, f64) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    let grey: Vec<f64> = buf[..info.buffer_size()]
        .chunks(channels)
        .map(|p| p.iter().take(3).map(|&c| c as f64).sum::<f64>() / 3.0)
        .collect();
    let mean = grey.iter().sum::<f64>() / grey.len() as f64;
    let var = grey.iter().map(|g| (g - mean).powi(2)).sum::<f64>() / grey.len() as f64;
    (info.width, info.height, var)
}

/// A synthetic ablation table (test input only): two conditions, two λ for `full`,
/// two seeds each, with made-up metric values.
fn synthetic_ablation() -> MetricsTable {
    let mut t = MetricsTable::default();
    for (condition, lambda) in [("full", 0.0), ("full", 0.05), ("egnn", 0.0)] {
        for seed in 0..2u64 {
            let v = 1.0 + lambda + 0.1 * seed as f64;
            t.run.push(format!("{condition}-{lambda}-{seed}"));
            t.condition.push(condition.into());
            t.seed.push(seed);
            t.lambda.push(lambda);
            t.split.push("test".into());
            for col in [
                &mut t.mse,
                &mut t.rmse,
                &mut t.mae,
                &mut t.median_ae,
                &mut t.mape,
                &mut t.max_error,
                &mut t.max_error_x,
                &mut t.max_error_y,
                &mut t.r2,
                &mut t.pair_r2,
                &mut t.h0_dominant_lifetime,
                &mut t.h1_mean_lifetime,
                &mut t.h1_median_lifetime,
                &mut t.h1_bars_above_eps,
                &mut t.spectral_gap,
                &mut t.triangles,
                &mut t.bottleneck_h0,
                &mut t.bottleneck_h1,
                &mut t.wasserstein_h0,
                &mut t.wasserstein_h1,
                &mut t.validation_loss,
            ] {
                col.push(v);
            }
        }
    }
    t
}

#[test]
fn figures_and_report_of_the_tiny_scene() {
    // AF_REPORT_DIR=/some/dir keeps the run, its figures and report there to look at.
    let keep = std::env::var_os("AF_REPORT_DIR").map(std::path::PathBuf::from);
    let tmp = tempfile::tempdir().unwrap();
    let dir = keep.as_deref().unwrap_or(tmp.path());
    let _ = std::fs::remove_dir_all(dir.join("ablation"));
    xtask::pipeline::run_scene(&tiny(), dir, false).unwrap();

    let report = xtask::report::write(dir, None).unwrap();
    let html = std::fs::read_to_string(&report).unwrap();
    let links = analysis::report::local_links(&html);
    assert!(links.iter().any(|l| l.ends_with(".png")), "the report shows figures");
    for link in &links {
        assert!(dir.join(link).exists(), "report links {link}, which does not exist");
    }
    for table in ["Table 1", "Table 2", "Table 3", "Provenance", "Per-stage timings", "What ran, what was skipped"] {
        assert!(html.contains(table), "report has {table}");
    }
    // The tiny scene has a fluid: the plan says the lattice runs, and why.
    assert!(html.contains("runs    lattice-Boltzmann fluid"), "the component plan is listed");
    // No learning stages and no ablation in this run: said so, not drawn.
    if !shared::stage::table_path(dir, "metrics").exists() {
        assert!(html.contains("no `metrics` table"), "Table 1 says why it is missing");
    }
    assert!(html.contains("ablation_bars") && html.contains("ablation/metrics.parquet"));

    // Now with an ablation table: every figure is drawn.
    let ablation = dir.join("ablation");
    std::fs::create_dir_all(&ablation).unwrap();
    let prov = shared::Provenance::new("test", "0", "synthetic", 0);
    shared::io::write_table(&shared::stage::table_path(&ablation, "metrics"), &synthetic_ablation(), &prov).unwrap();
    let set = render(&RunData::load(dir).unwrap(), &FigureOptions::default()).unwrap();
    assert!(set.omitted.is_empty(), "{:?}", set.omitted);
    let stems: Vec<&str> = set.figures.iter().map(|f| f.stem).collect();
    for stem in [
        "fig1_descriptors",
        "fig2a_snapshot",
        "fig2b_graph",
        "persistence_diagrams",
        "persistence_barcodes",
        "persistence_lifetimes",
        "ablation_bars",
        "ablation_lambda",
    ] {
        assert!(stems.contains(&stem), "{stem} drawn: {stems:?}");
    }
    for f in &set.figures {
        let (w, h, var) = png_stats(&f.png);
        assert_eq!((w, h), f.size, "{}", f.png.display());
        assert!(var > 50.0, "{} is nearly blank (grey variance {var})", f.png.display());
        let svg = std::fs::read_to_string(&f.svg).unwrap();
        assert!(svg.starts_with("<svg") && svg.len() > 10_000, "{} is a drawn SVG", f.svg.display());
    }

    // A step that was not recorded is an error naming it.
    let e = render(&RunData::load(dir).unwrap(), &FigureOptions { step: Some(201) }).unwrap_err();
    assert!(e.to_string().contains("201"), "{e}");
}
