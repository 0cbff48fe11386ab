//! `graph --trajectory` on the committed GSD and LAMMPS fixtures builds the same edges as
//! on the same poses given as CSV (the default scene: box 10, cutoff 3).

use std::path::{Path, PathBuf};

use clap::Parser;
use graph::cli::{Args, run};
use shared::io::read_table;
use shared::stage::table_path;
use shared::tables::EdgesTable;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/fixtures").join(name)
}

/// The `edges` table `graph --trajectory <trajectory>` writes, and its summary.
fn edges(trajectory: &Path) -> (EdgesTable, String) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let args = Args::try_parse_from(["graph", "--trajectory", trajectory.to_str().unwrap(), "--out", out]).unwrap();
    let summary = run(args).unwrap();
    (read_table(&table_path(dir.path(), "edges")).unwrap(), summary)
}

#[test]
fn gsd_and_lammps_trajectories_build_the_edges_of_their_csv() {
    for (trajectory, csv, steps) in [("small.gsd", "small_gsd.csv", 3), ("small.lammpstrj", "small_lammps.csv", 2)] {
        let (got, summary) = edges(&fixture(trajectory));
        let (want, _) = edges(&fixture(csv));
        assert!(summary.starts_with(&format!("graph: {steps} steps")), "{summary}");
        assert!(want.step.len() > 10, "{csv}: the fixture has edges");
        assert_eq!((&got.step, &got.i, &got.j), (&want.step, &want.i, &want.j), "{trajectory}");
        assert_eq!((&got.dx, &got.dy, &got.r2), (&want.dx, &want.dy, &want.r2), "{trajectory}");
        // θ is atan2 of the platform's libm on one side and Python's on the other.
        for (g, w) in got.rel_angle.iter().zip(&want.rel_angle) {
            assert!((g - w).abs() < 1e-12, "{trajectory}: rel_angle {g} vs {w}");
        }
    }
}

#[test]
fn a_trajectory_box_other_than_the_scenes_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    for name in ["small.gsd", "small.lammpstrj"] {
        let path = fixture(name);
        let args = ["graph", "--trajectory", path.to_str().unwrap(), "--box", "12", "--out", out];
        let e = run(Args::try_parse_from(args).unwrap()).unwrap_err().to_string();
        assert!(e.contains(name) && e.contains("box side 10 differs from the scene's box.side 12"), "{e}");
    }
}
