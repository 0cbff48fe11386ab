//! The LAMMPS text-dump reader: the committed dump reads back exactly as its generator
//! computed it, and bad boxes, columns, counts and ids fail with one line naming the
//! file, the line, the timestep and the field.

use std::io::Cursor;
use std::path::{Path, PathBuf};

use shared::import::import_trajectory;
use shared::import::lammps::import_reader;
use shared::tables::ParticlesTable;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/fixtures").join(name)
}

#[test]
fn fixture_reads_back_exactly() {
    let (t, report) = import_trajectory(&fixture("small.lammpstrj"), 10.0).unwrap();
    // Atom 3 lies at x = 5.2 in frame 1: wrapped to 0.2.
    assert_eq!((report.rows, report.steps, report.wrapped), (20, 2, 1));
    let mut got: Vec<_> =
        (0..t.step.len()).map(|k| (t.step[k], t.id[k], [t.x[k], t.y[k], t.theta[k], t.f_x[k], t.f_y[k]])).collect();
    assert!(got.windows(2).any(|w| w[0].1 > w[1].1), "rows come in the file's (shuffled) order");
    got.sort_by_key(|r| (r.0, r.1));
    let text = std::fs::read_to_string(fixture("small_lammps.csv")).unwrap();
    let want: Vec<(u64, u32, [f64; 5])> = text
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            let f = |k: usize| v[k].parse::<f64>().unwrap();
            (v[0].parse().unwrap(), v[1].parse().unwrap(), [f(2), f(3), f(4), f(5), f(6)])
        })
        .collect();
    assert_eq!(got.len(), want.len());
    for (g, w) in got.iter().zip(&want) {
        // Ids 1-based → 0-based, positions − xlo (wrapped), forces: exact. θ: atan2 of
        // the platform's libm (the CSV's is Python's), to a few ulp.
        assert_eq!((g.0, g.1, g.2[0], g.2[1], g.2[3], g.2[4]), (w.0, w.1, w.2[0], w.2[1], w.2[3], w.2[4]));
        assert!((g.2[2] - w.2[2]).abs() <= 4.0 * f64::EPSILON, "{g:?} vs {w:?}");
    }
    assert!(t.vx.iter().all(|v| v.is_nan()), "what the dump does not carry is null");
}

const BOX: &str = "ITEM: BOX BOUNDS pp pp pp\n0 10\n0 10\n-0.5 0.5\n";

fn dump(header: &str, boxed: &str, columns: &str, rows: &[&str]) -> String {
    format!("ITEM: TIMESTEP\n7\n{header}{boxed}ITEM: ATOMS {columns}\n{}\n", rows.join("\n"))
}

fn read(text: &str) -> Result<ParticlesTable, String> {
    import_reader(Path::new("made.lammpstrj"), Cursor::new(text.as_bytes()), 10.0)
        .map(|r| r.0)
        .map_err(|e| e.to_string())
}

fn error(text: &str, parts: &[&str]) {
    let e = read(text).expect_err("a bad dump");
    assert!(e.starts_with("made.lammpstrj: LAMMPS dump line ") && !e.contains('\n'), "{e}");
    for p in parts {
        assert!(e.contains(p), "`{p}` not in: {e}");
    }
}

const N2: &str = "ITEM: NUMBER OF ATOMS\n2\n";

#[test]
fn other_columns_and_items_are_read() {
    // theta instead of mu, scaled positions, units and time items, no forces.
    let text = format!(
        "ITEM: UNITS\nlj\nITEM: TIME\n0.5\n{}",
        dump(
            N2,
            "ITEM: BOX BOUNDS pp pp ff\n-5 5\n-5 5\n-1 1\n",
            "id xs ys zs theta",
            &["2 0.25 0.5 0.5 1.5", "1 0 0.75 0.5 -3"]
        )
    );
    let t = read(&text).unwrap();
    assert_eq!((t.step.clone(), t.id.clone()), (vec![7, 7], vec![1, 0]));
    assert_eq!((t.x.clone(), t.y.clone(), t.theta.clone()), (vec![2.5, 0.0], vec![5.0, 7.5], vec![1.5, -3.0]));
    assert!(t.f_x.iter().all(|f| f.is_nan()), "no force columns: null labels");
    // Unwrapped positions, two frames, a trailing blank line.
    let one = dump("ITEM: NUMBER OF ATOMS\n1\n", BOX, "id xu yu mux muy", &["1 -1 12 0 2"]);
    let t = read(&format!("{one}{}\n", one.replace("TIMESTEP\n7", "TIMESTEP\n8"))).unwrap();
    assert_eq!((t.step.clone(), t.x.clone(), t.y.clone()), (vec![7, 8], vec![9.0, 9.0], vec![2.0, 2.0]));
    assert_eq!(t.theta[0], std::f64::consts::FRAC_PI_2);
    // An empty frame is allowed, a dump with no atoms at all is not.
    let e = read(&dump("ITEM: NUMBER OF ATOMS\n0\n", BOX, "id x y theta", &[]).replace("\n\n", "\n")).unwrap_err();
    assert!(e.contains("no rows"), "{e}");
}

#[test]
fn boxes_that_are_tilted_open_rectangular_or_not_the_scenes_are_errors() {
    let row = ["1 1 1 0"];
    let tilted = "ITEM: BOX BOUNDS xy xz yz pp pp pp\n0 10 0.5\n0 10 0\n-0.5 0.5 0\n";
    error(&dump(N2, tilted, "id x y theta", &row), &["line 5 (timestep 7)", "box", "tilted"]);
    error(
        &dump(N2, "ITEM: BOX BOUNDS pp pp pp\n0 10 0.5\n0 10\n-0.5 0.5\n", "id x y theta", &row),
        &["x bounds", "tilt"],
    );
    error(
        &dump(N2, "ITEM: BOX BOUNDS ff pp pp\n0 10\n0 10\n-0.5 0.5\n", "id x y theta", &row),
        &["line 5", "x boundary is `ff`"],
    );
    error(
        &dump(N2, "ITEM: BOX BOUNDS pp fs pp\n0 10\n0 10\n-0.5 0.5\n", "id x y theta", &row),
        &["y boundary is `fs`"],
    );
    error(&dump(N2, "ITEM: BOX BOUNDS pp pp pp\n0 10\n0 12\n-0.5 0.5\n", "id x y theta", &row), &["10 × 12", "square"]);
    error(&dump(N2, "ITEM: BOX BOUNDS pp pp pp\n0 12\n0 12\n-0.5 0.5\n", "id x y theta", &row), &["12", "box.side 10"]);
    error(&dump(N2, "ITEM: BOX BOUNDS pp pp pp\n0 10\n0 ten\n", "id x y theta", &row), &["line 7", "y bounds `0 ten`"]);
    error(&dump(N2, "ITEM: BOX BOUNDS\n0 10\n0 10\n-0.5 0.5\n", "id x y theta", &row), &["three boundary flags"]);
}

#[test]
fn missing_columns_and_bad_values_are_errors() {
    let rows = ["1 1 1", "2 2 2"];
    error(&dump(N2, BOX, "id x y", &rows), &["line 9 (timestep 7)", "no `theta` column and no `mux muy`"]);
    error(&dump(N2, BOX, "id x y mux", &rows), &["orientation is unknown"]);
    error(&dump(N2, BOX, "x y theta", &rows), &["no `id` column"]);
    error(&dump(N2, BOX, "id x z theta", &rows), &["no position columns"]);
    error(&dump(N2, BOX, "id x y theta fx", &["1 1 1 0 0", "2 2 2 0 0"]), &["only one of the force columns"]);
    error(&dump(N2, BOX, "id x y theta", &["1 1 1 0", "2 2 two 0"]), &["line 11 (timestep 7)", "column `y`: `two`"]);
    error(&dump(N2, BOX, "id x y theta", &["1 1 1 0", "2 2 nan 0"]), &["column `y`: NaN is not finite"]);
    error(&dump(N2, BOX, "id x y theta", &["1 1 1 0", "2 2 2"]), &["line 11", "3 values for the 4 columns"]);
    error(&dump(N2, BOX, "id x y theta", &["0 1 1 0", "2 2 2 0"]), &["column `id`: `0` is not a LAMMPS atom id"]);
    error(&dump(N2, BOX, "id x y theta", &["2 1 1 0", "2 2 2 0"]), &["line 11", "atom 2 appears twice"]);
    error(&dump(N2, BOX, "id x y z theta", &["1 1 1 0 0", "2 2 2 0.25 0"]), &["column `z`: z = 0.25", "3D"]);
    error(&dump(N2, BOX, "id x y mux muy", &["1 1 1 0 0", "2 2 2 1 0"]), &["line 10", "dipole (0, 0)"]);
    error(&dump(N2, BOX, "id x x theta", &rows), &["column `x` twice"]);
}

#[test]
fn counts_that_the_rows_do_not_match_are_errors() {
    let rows = ["1 1 1 0", "2 2 2 0"];
    let three = "ITEM: NUMBER OF ATOMS\n3\n";
    error(&dump(three, BOX, "id x y theta", &rows), &["the file ends", "only 2 atom rows follow NUMBER OF ATOMS = 3"]);
    let next = format!("{}{}", dump(three, BOX, "id x y theta", &rows), dump(N2, BOX, "id x y theta", &rows));
    error(&next, &["line 12 (timestep 7)", "`ITEM: TIMESTEP`", "only 2 atom rows"]);
    error(
        &dump("ITEM: NUMBER OF ATOMS\n1\n", BOX, "id x y theta", &rows),
        &["line 11", "more atom rows than NUMBER OF ATOMS = 1"],
    );
    // A count no memory could hold, backed by two rows: an error, at once.
    let huge = "ITEM: NUMBER OF ATOMS\n18446744073709551615\n";
    error(&dump(huge, BOX, "id x y theta", &rows), &["only 2 atom rows follow NUMBER OF ATOMS = 18446744073709551615"]);
    error(&dump("ITEM: NUMBER OF ATOMS\n-1\n", BOX, "id x y theta", &rows), &["line 4", "`-1` is not an integer"]);
}

#[test]
fn headers_out_of_order_or_repeated_are_errors() {
    let rows = ["1 1 1 0", "2 2 2 0"];
    error(&dump("", BOX, "id x y theta", &rows), &["`ITEM: ATOMS` before `ITEM: NUMBER OF ATOMS`"]);
    error(&dump(N2, "", "id x y theta", &rows), &["before `ITEM: BOX BOUNDS`"]);
    let twice = format!("{}{}", dump(N2, BOX, "id x y theta", &rows), dump(N2, BOX, "id x y theta", &rows));
    error(&twice, &["line 13 (timestep 7)", "repeats an earlier frame's"]);
    error(&dump(&format!("{N2}{N2}"), BOX, "id x y theta", &rows), &["NUMBER OF ATOMS` twice"]);
    error(&dump(N2, BOX, "id x y theta", &rows).replace("ITEM: BOX", "ITEM: BOXES"), &["unknown item `ITEM: BOXES"]);
    error("hello\n", &["line 1", "expected an `ITEM:` line, found `hello`"]);
    error("ITEM: TIMESTEP\n", &["the file ends before the value of `ITEM: TIMESTEP`"]);
    error("ITEM: TIMESTEP\n1\nITEM: NUMBER OF ATOMS\n2\n", &["(timestep 1)", "ends before `ITEM: ATOMS`"]);
    let e = import_reader(Path::new("made.lammpstrj"), Cursor::new(b"ITEM: TIMESTEP\n\xff\n"), 10.0).unwrap_err();
    assert!(e.to_string().contains("line 2: the line is not UTF-8"), "{e}");
}

#[test]
fn every_prefix_of_the_fixture_is_read_or_refused_without_a_panic() {
    let bytes = std::fs::read(fixture("small.lammpstrj")).unwrap();
    let mut whole_frames = 0;
    for len in 0..=bytes.len() {
        let result = import_reader(Path::new("cut.lammpstrj"), Cursor::new(&bytes[..len]), 10.0);
        match result {
            Ok((t, _)) => {
                whole_frames += 1;
                assert!(t.step.len() == 10 || t.step.len() == 20, "prefix {len}: whole frames only");
            }
            Err(e) => assert!(!e.to_string().contains('\n'), "{e}"),
        }
    }
    // A cut inside a line leaves it without its line ending: only the cuts after frame
    // 0's last line and after the file's read.
    assert_eq!(whole_frames, 2);
    let e = read(dump(N2, BOX, "id x y theta", &["1 1 1 0", "2 2 2 0"]).trim_end()).unwrap_err();
    assert!(e.contains("line 11: the last line has no line ending: the file is truncated"), "{e}");
}

#[test]
fn extensions_choose_the_reader() {
    let dir = tempfile::tempdir().unwrap();
    let text = dump(N2, BOX, "id x y theta", &["1 1 1 0", "2 2 2 0"]);
    for name in ["a.dump", "b.lammps", "c.LAMMPSTRJ"] {
        let path = dir.path().join(name);
        std::fs::write(&path, &text).unwrap();
        assert_eq!(import_trajectory(&path, 10.0).unwrap().1.rows, 2, "{name}");
    }
    let path = dir.path().join("d.gsd");
    std::fs::write(&path, &text).unwrap();
    let e = import_trajectory(&path, 10.0).unwrap_err().to_string();
    assert!(e.contains("d.gsd: GSD header: not a GSD file"), "{e}");
}
