//! The stage on tables in a temporary run directory, edge-list reading, and the CLI.

use std::process::Command;

use shared::io::{read_table, write_table};
use shared::stage::table_path;
use shared::tables::{EdgesTable, PairsTable, PersistenceTable};
use shared::{Provenance, Scene};
use topology::io::read_edge_list;
use topology::stage;

fn edges_table(rows: &[(u64, u32, u32)]) -> EdgesTable {
    let mut t = EdgesTable::default();
    for &(s, i, j) in rows {
        t.step.push(s);
        t.i.push(i);
        t.j.push(j);
        t.dx.push(0.0);
        t.dy.push(0.0);
        t.r2.push(1.0);
        t.rel_angle.push(f64::NAN);
    }
    t
}

fn pairs_table(rows: &[(u64, u32, u32, f64)]) -> PairsTable {
    let mut t = PairsTable::default();
    for &(s, i, j, f) in rows {
        t.step.push(s);
        t.i.push(i);
        t.j.push(j);
        t.fx.push(0.6 * f);
        t.fy.push(-0.8 * f);
    }
    t
}

fn scene(count: usize) -> Scene {
    let mut s = Scene::embedded_default();
    s.particles.count = count;
    s
}

#[test]
fn stage_writes_ground_truth_bars_with_edge_ids() {
    let dir = tempfile::tempdir().unwrap();
    let prov = Provenance::new("test", "0", "x", 1);
    // Step 0: a 4-cycle with |f| = 4, 3, 2, 1 (normalised 1, 2/3, 1/3, 0) and a pair off
    // the graph; step 5: a path 0-1-2 whose second edge has no force (weight 0).
    let e = edges_table(&[(0, 0, 1), (0, 1, 2), (0, 2, 3), (0, 0, 3), (5, 0, 1), (5, 1, 2)]);
    let p =
        pairs_table(&[(0, 0, 1, 4.0), (0, 1, 2, 3.0), (0, 2, 3, 2.0), (0, 0, 3, 1.0), (0, 0, 2, 9.0), (5, 0, 1, 1.0)]);
    write_table(&table_path(dir.path(), "edges"), &e, &prov).unwrap();
    write_table(&table_path(dir.path(), "pairs"), &p, &prov).unwrap();
    let line = stage::run(&scene(4), dir.path()).unwrap();
    assert!(line.contains("2 steps") && line.contains("5 of 6 pairs"), "{line}");
    let t: PersistenceTable = read_table(&table_path(dir.path(), "persistence")).unwrap();
    assert!(t.run.iter().all(|r| r == "ground_truth"));
    let rows: Vec<_> = (0..t.step.len())
        .map(|k| (t.step[k], t.dim[k], t.birth[k], t.death[k], t.essential[k], t.birth_edge[k], t.death_edge[k]))
        .collect();
    let third = 1.0 / 3.0;
    assert_eq!(
        rows,
        vec![
            (0, 0, 1.0, 2.0 / 3.0, false, -1, 1),
            (0, 0, 1.0, third, false, -1, 2),
            (0, 0, 1.0, 0.0, true, -1, -1),
            (0, 1, 0.0, 0.0, true, 3, -1),
            // Step 5 (node 3 isolated): edge 0 has weight 1 (zero length, dropped).
            (5, 0, 1.0, 0.0, false, -1, 1),
            (5, 0, 1.0, 0.0, true, -1, -1),
            (5, 0, 1.0, 0.0, true, -1, -1),
        ]
    );
}

#[test]
fn stage_error_names_the_step_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let prov = Provenance::new("test", "0", "x", 1);
    write_table(&table_path(dir.path(), "edges"), &edges_table(&[(3, 0, 1), (7, 0, 9)]), &prov).unwrap();
    write_table(&table_path(dir.path(), "pairs"), &pairs_table(&[(3, 0, 1, 1.0)]), &prov).unwrap();
    let e = stage::run(&scene(4), dir.path()).unwrap_err();
    assert_eq!(e.to_string(), "step 7: edge 0: node 9 is outside 0..4");
    assert!(!table_path(dir.path(), "persistence").exists());
    let e = stage::run(&scene(4), &dir.path().join("missing")).unwrap_err();
    assert!(e.to_string().contains("pairs.parquet"), "{e}");
}

#[test]
fn edge_lists_group_by_step_and_take_node_counts() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("g.csv");
    std::fs::write(&path, "step,i,j,w,nodes\n2,0,1,0.5,5\n1,1,2,1,3\n2,1,2,0.25,5\n").unwrap();
    let g = read_edge_list(&path, None).unwrap();
    assert_eq!(g.len(), 2);
    assert_eq!((g[0].step, g[0].nodes, g[0].w.clone()), (1, 3, vec![1.0]));
    assert_eq!((g[1].step, g[1].nodes, g[1].i.clone(), g[1].j.clone()), (2, 5, vec![0, 1], vec![1, 2]));
    std::fs::write(&path, "i,j,w\n0,-1,0.5\n").unwrap();
    let e = read_edge_list(&path, None).unwrap_err().to_string();
    assert!(e.contains("column `j`") && e.contains("negative"), "{e}");
    std::fs::write(&path, "i,j\n0,1\n").unwrap();
    assert!(read_edge_list(&path, None).unwrap_err().to_string().contains("column `w`: is missing"));
    std::fs::write(&path, "step,i,j,w,nodes\n0,0,1,0.5,5\n0,1,2,0.5,6\n").unwrap();
    assert!(read_edge_list(&path, None).unwrap_err().to_string().contains("node counts 5 and 6"));
}

#[test]
fn cli_writes_the_table_and_prints_summary_and_loss() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cycle.csv");
    std::fs::write(&path, "i,j,w\n0,1,4\n1,2,3\n2,3,2\n3,0,1\n").unwrap();
    let out = dir.path().join("run");
    let exe = env!("CARGO_BIN_EXE_topology");
    let run = |extra: &[&str]| {
        Command::new(exe).arg("--edges").arg(&path).arg("--out").arg(&out).args(extra).output().unwrap()
    };
    // Weights above 1 without --normalise: one-line error, non-zero exit, no file.
    let o = run(&[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.starts_with("error: step 0: edge 0: weight 4") && err.lines().count() == 1,
        "{err}"
    );
    assert!(!table_path(&out, "persistence").exists());
    let o = run(&["--normalise", "--summary", "--loss"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    let lines: Vec<serde_json::Value> = stdout.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines[0]["summary"]["essential_h1"], 1);
    assert_eq!(lines[0]["summary"]["betti0"][0], 1);
    // H0 bars of length 1/3 and 2/3, the loop born at 0: L = 1/9 + 4/9.
    assert!((lines[1]["loss"].as_f64().unwrap() - 5.0 / 9.0).abs() < 1e-12);
    let t: PersistenceTable = read_table(&table_path(&out, "persistence")).unwrap();
    assert_eq!(t.step.len(), 4);
    assert!(t.run.iter().all(|r| r == "input"));
}

#[test]
fn an_edge_list_implying_too_much_memory_is_refused_before_allocating() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("e.csv");
    std::fs::write(&path, "i,j,w\n0,4000000000,0.5\n").unwrap();
    let exe = env!("CARGO_BIN_EXE_topology");
    let out = dir.path().join("run");
    let run = |limit: &str| {
        Command::new(exe)
            .arg("--edges")
            .arg(&path)
            .arg("--out")
            .arg(&out)
            .env("ACTIVEFORCE_MAX_MEMORY", limit)
            .output()
            .unwrap()
    };
    let o = run("12G");
    let err = String::from_utf8_lossy(&o.stderr);
    let expected = format!(
        "error: {}: node id 4000000000 implies 4.0e9 nodes (≈ 704 GB, over the 12.0 GB limit set by \
         ACTIVEFORCE_MAX_MEMORY) for 1 edge; pass --nodes or check the ids\n",
        path.display()
    );
    assert!(!o.status.success());
    assert_eq!(err, expected);
    assert!(!out.exists(), "a refused input leaves no run directory");
    // The limit is the user's to raise: 10^6 nodes fit in 1 GB.
    std::fs::write(&path, "i,j,w\n0,999999,0.5\n").unwrap();
    let o = run("1G");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = run("100M");
    assert!(String::from_utf8_lossy(&o.stderr).contains("(≈ 176 MB, over the 100 MB limit"));
    // Counts from the `nodes` column are checked the same way.
    std::fs::write(&path, "i,j,w,nodes\n0,1,0.5,3000000000\n").unwrap();
    let err = String::from_utf8_lossy(&run("12G").stderr).to_string();
    assert!(err.contains(": column `nodes` = 3000000000 implies 3.0e9 nodes"), "{err}");
    let o = run("lots");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.starts_with("error: ACTIVEFORCE_MAX_MEMORY = \"lots\": unknown unit `lots`"), "{err}");
}

/// Found by the `edges` fuzz target: a Parquet page header claiming 2,130,575,335
/// uncompressed bytes, which the parquet crate reserves (virtual memory, never touched)
/// before it finds 88. The reader's answer is one error line naming the file.
#[test]
fn fuzz_edges_page_size_2gb_is_an_error() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/regressions/edges/page-size-2gb.parquet");
    let e = read_edge_list(&path, None).unwrap_err().to_string();
    assert!(e.contains("page-size-2gb.parquet: ") && e.contains("decompressed size") && !e.contains('\n'), "{e}");
}

/// Found by the `edges` fuzz target: a Parquet file whose schema names a field with a
/// newline and control characters, which Arrow's error quotes. The error escapes them
/// and stays on one line.
#[test]
fn fuzz_edges_field_name_newline_is_a_one_line_error() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fuzz/regressions/edges/field-name-newline.parquet");
    let e = read_edge_list(&path, None).unwrap_err().to_string();
    assert!(e.contains("field-name-newline.parquet: ") && e.contains("\\n") && !e.contains('\n'), "{e}");
}
