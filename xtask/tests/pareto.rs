//! `cargo xtask pareto` on a tiny sweep: every group gets a table and a chart, the fronts
//! are marked, failed runs are kept as non-finite points off the front, and the steric
//! map classifies a step far beyond the core's bound as refused.

use xtask::pareto::{Settings, groups, sweep, time_neighbour_methods, write_all};

#[test]
fn a_tiny_sweep_writes_tables_charts_and_the_steric_map() {
    let scene = shared::Scene::from_toml_str(include_str!("../../data/scenes/tiny.toml"), "tiny").unwrap();
    let settings = Settings {
        taylor_green: vec![8, 16],
        lattice_factors: vec![0.5, 1.0],
        lattice_steps: 60,
        dt_factors: vec![40.0, 1.0, 0.5],
        dt_reference: 0.25,
        horizon: 0.04,
        diameter_factors: vec![1.0],
        map_dts: vec![1e-3, 5e-2],
        map_horizon: 0.1,
        learning_epochs: 0,
    };
    let (points, steric) = sweep(&scene, &settings).unwrap();
    let g = groups(&points);
    assert_eq!(g.len(), 5, "{g:?}");
    // Taylor–Green: the finer f64 lattice is more accurate and costs more bytes.
    let tg: Vec<_> = points.iter().filter(|p| p.family == "lattice (Taylor-Green)").collect();
    assert_eq!(tg.len(), 4);
    assert!(tg[3].error < tg[1].error && tg[3].cost_ops == 16.0 * tg[1].cost_ops, "{tg:#?}");
    assert!(tg.iter().any(|p| p.front_ops));
    // dt = 40 × 1e-3 is refused by the steric bound: kept, non-finite, never on a front.
    let bad: Vec<_> = points.iter().filter(|p| p.family == "particle time step" && p.value == "4.000e-2").collect();
    assert_eq!(bad.len(), 2);
    assert!(bad.iter().all(|p| p.error.is_nan() && !p.front_ops && p.note.contains("steric")), "{bad:#?}");
    let good: Vec<_> = points.iter().filter(|p| p.family == "particle time step" && p.error.is_finite()).collect();
    assert!(good.iter().all(|p| p.error > 0.0 && p.cost_ops > 0.0), "{good:#?}");
    assert_eq!(steric.len(), 2);
    assert_eq!(steric[0].outcome, "survived");
    assert_eq!(steric[1].outcome, "refused", "{:?}", steric[1]);
    assert!(steric[1].message.contains("exceeds the steric core's stability bound"), "{}", steric[1].message);

    let dir = tempfile::tempdir().unwrap();
    let search = time_neighbour_methods(&scene, 3).unwrap();
    assert_eq!(search.len(), 3);
    assert!(search.iter().all(|r| r.pairs > 0 && r.seconds > 0.0), "{search:?}");
    let files = write_all(&points, &steric, &search, dir.path()).unwrap();
    // pareto.csv, 5 × (csv, svg, png), steric csv + svg + png, neighbour_methods.csv.
    assert_eq!(files.len(), 1 + 5 * 3 + 3 + 1, "{files:?}");
    for f in &files {
        assert!(std::fs::metadata(f).unwrap().len() > 40, "{}", f.display());
    }
    let csv = std::fs::read_to_string(dir.path().join("pareto.csv")).unwrap();
    assert_eq!(csv.lines().count(), points.len() + 1);
    assert!(csv.starts_with("family,knob,value,cost_seconds,cost_ops,cost_ops_name,error,error_name"));
}
