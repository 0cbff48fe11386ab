//! The `graph` stage end to end on small tables: edges equal the brute force per step,
//! rows sorted by (step, i, j), provenance written, and bad tables leave nothing behind.

use std::path::Path;

use graph::{Method, NeighbourSearch, Periodic, stage, wrap_angle};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use shared::Scene;
use shared::io::{read_provenance, read_table, write_table};
use shared::stage::table_path;
use shared::tables::{EdgesTable, ParticlesTable};

fn particles(steps: &[u64], n: u32, side: f64, seed: u64) -> ParticlesTable {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut t = ParticlesTable::default();
    for &s in steps {
        // Ids in reverse order: the stage must not rely on the row order.
        for id in (0..n).rev() {
            let x = rng.random::<f64>() * side;
            let y = rng.random::<f64>() * side;
            let theta = (rng.random::<f64>() - 0.5) * 20.0;
            t.push_pose(s, id, [x, y], theta);
        }
    }
    t
}

fn write_particles(dir: &Path, t: &ParticlesTable) {
    let prov = shared::Provenance::new("test", "0", "none", 0);
    write_table(&table_path(dir, "particles"), t, &prov).unwrap();
}

#[test]
fn stage_writes_brute_force_edges_sorted_with_angles() {
    let dir = tempfile::tempdir().unwrap();
    let scene = Scene::embedded_default();
    let side = scene.domain.side;
    let t = particles(&[50, 0, 100], 100, side, 1);
    write_particles(dir.path(), &t);
    let summary = stage::run(&scene, dir.path()).unwrap();
    assert!(summary.starts_with("graph: 3 steps, 300 particles"), "{summary}");

    let edges: EdgesTable = read_table(&table_path(dir.path(), "edges")).unwrap();
    let keys: Vec<(u64, u32, u32)> = (0..edges.step.len()).map(|r| (edges.step[r], edges.i[r], edges.j[r])).collect();
    assert!(keys.windows(2).all(|w| w[0] < w[1]), "rows sorted by (step, i, j), no duplicates");

    // Each step against the brute force on the particles in id order.
    let periodic = Periodic::new(side).unwrap();
    let mut brute = NeighbourSearch::new(periodic, scene.force.cutoff, 100, Method::Brute).unwrap();
    let mut expected = 0;
    for step in [0u64, 50, 100] {
        let mut rows: Vec<usize> = (0..t.step.len()).filter(|&r| t.step[r] == step).collect();
        rows.sort_by_key(|&r| t.id[r]);
        let xs: Vec<f64> = rows.iter().map(|&r| t.x[r]).collect();
        let ys: Vec<f64> = rows.iter().map(|&r| t.y[r]).collect();
        let want = brute.rebuild(&xs, &ys).unwrap().to_vec();
        let got: Vec<usize> = (0..edges.step.len()).filter(|&r| edges.step[r] == step).collect();
        assert_eq!(got.len(), want.len());
        for (&r, p) in got.iter().zip(&want) {
            assert_eq!((edges.i[r], edges.j[r], edges.dx[r], edges.dy[r], edges.r2[r]), (p.i, p.j, p.dx, p.dy, p.r2));
            let angle = wrap_angle(t.theta[rows[p.i as usize]] - t.theta[rows[p.j as usize]]);
            assert_eq!(edges.rel_angle[r], angle);
            assert!(angle > -std::f64::consts::PI && angle <= std::f64::consts::PI);
        }
        expected += want.len();
    }
    assert_eq!(edges.step.len(), expected);
    let prov = read_provenance(&table_path(dir.path(), "edges")).unwrap().unwrap();
    assert_eq!(prov.stage, "graph");
    assert_eq!(prov.scene_hash, scene.hash());
    assert!(prov.inputs.contains_key("particles.parquet"));

    // The petgraph view of one step has the same edges.
    let g = graph::to_petgraph(&edges, 50, 100).unwrap();
    assert_eq!(g.edge_count(), (0..edges.step.len()).filter(|&r| edges.step[r] == 50).count());
    assert!(graph::to_petgraph(&edges, 50, 10).is_err(), "ids beyond the node count are an error");
}

#[test]
fn bad_tables_are_errors_and_write_nothing() {
    let scene = Scene::embedded_default();
    // Duplicate id within a step.
    let dir = tempfile::tempdir().unwrap();
    let mut t = particles(&[0], 10, 10.0, 2);
    t.id[3] = t.id[4];
    write_particles(dir.path(), &t);
    let e = stage::run(&scene, dir.path()).unwrap_err().to_string();
    assert!(e.contains("appears twice at step 0"), "{e}");
    assert!(!table_path(dir.path(), "edges").exists());
    // NaN position: names the step and the id.
    let mut t = particles(&[7], 10, 10.0, 3);
    t.y[2] = f64::NAN;
    write_particles(dir.path(), &t);
    let e = stage::run(&scene, dir.path()).unwrap_err().to_string();
    assert!(e.contains("column `y`") && e.contains("step 7, id 7"), "{e}");
    assert!(!table_path(dir.path(), "edges").exists());
    // Empty table.
    write_particles(dir.path(), &ParticlesTable::default());
    let e = stage::run(&scene, dir.path()).unwrap_err().to_string();
    assert!(e.contains("has no rows"), "{e}");
    assert!(!table_path(dir.path(), "edges").exists());
    // Missing input.
    let empty = tempfile::tempdir().unwrap();
    assert!(stage::run(&scene, empty.path()).is_err());
}

#[test]
fn positions_outside_the_box_are_wrapped_and_reported() {
    let dir = tempfile::tempdir().unwrap();
    let scene = Scene::embedded_default();
    let mut t = particles(&[0], 2, 10.0, 4);
    (t.x[0], t.y[0], t.x[1], t.y[1]) = (10.5, 3.0, -1.0, 13.0);
    write_particles(dir.path(), &t);
    let summary = stage::run(&scene, dir.path()).unwrap();
    assert!(summary.contains("3 coordinates outside the box were wrapped"), "{summary}");
    let edges: EdgesTable = read_table(&table_path(dir.path(), "edges")).unwrap();
    // id 0 is row 1 (ids are written in reverse): r_0 = (9, 3), r_1 = (0.5, 3).
    assert_eq!((edges.i[0], edges.j[0], edges.dx[0], edges.dy[0]), (0, 1, -1.5, 0.0));
}
