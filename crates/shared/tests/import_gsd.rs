//! The GSD reader: the committed fixture written by the `gsd` package reads back as that
//! package reads it; bad frames fail with one line naming the file, frame and chunk; and
//! no truncated or corrupted file makes it panic.

use std::path::{Path, PathBuf};

use shared::import::gsd::{BYTES_PER_ROW, MAGIC, import_bytes};
use shared::import::import_trajectory;
use shared::rng::SplitMix64;
use shared::tables::ParticlesTable;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/fixtures").join(name)
}

/// Rows as (step, id, x, y, theta), sorted by (step, id).
fn rows(t: &ParticlesTable) -> Vec<(u64, u32, f64, f64, f64)> {
    let mut r: Vec<_> = (0..t.step.len()).map(|k| (t.step[k], t.id[k], t.x[k], t.y[k], t.theta[k])).collect();
    r.sort_by_key(|r| (r.0, r.1));
    r
}

/// Whether two angles computed by different libms' atan2 agree (to a few ulp).
fn same_angle(a: f64, b: f64) -> bool {
    (a - b).abs() <= 4.0 * f64::EPSILON * b.abs().max(1.0)
}

#[test]
fn fixture_reads_back_as_the_gsd_package_reads_it() {
    let (gsd, report) = import_trajectory(&fixture("small.gsd"), 10.0).unwrap();
    let (csv, _) = import_trajectory(&fixture("small_gsd.csv"), 10.0).unwrap();
    // 3 frames of 20; particle 0 at x = +L/2 and particle 1 at x = -L/2 - 0.25 (frame 0)
    // wrap into the box.
    assert_eq!((report.rows, report.steps, report.wrapped), (60, 3, 2));
    let (got, want) = (rows(&gsd), rows(&csv));
    assert_eq!(got.len(), want.len());
    for (g, w) in got.iter().zip(&want) {
        // Positions: float32 → float64, + L/2, wrapped: exactly the CSV's.
        assert_eq!((g.0, g.1, g.2, g.3), (w.0, w.1, w.2, w.3), "row {g:?} vs {w:?}");
        assert!(same_angle(g.4, w.4), "theta {g:?} vs {w:?}");
    }
    assert_eq!(got.iter().map(|r| r.0).collect::<std::collections::BTreeSet<_>>(), [0, 100, 200].into());
    // Frame 1 stores no orientation: it takes frame 0's; frame 2 has its own.
    let theta = |step, id| got.iter().find(|r| (r.0, r.1) == (step, id)).unwrap().4;
    assert!((0..20).all(|i| theta(100, i) == theta(0, i)));
    assert!((0..20).any(|i| theta(200, i) != theta(0, i)));
    assert!(gsd.vx[0].is_nan() && gsd.f_x[0].is_nan(), "what GSD does not carry is null");
}

#[test]
fn every_prefix_of_the_fixture_is_an_error_not_a_panic() {
    let path = fixture("small.gsd");
    let bytes = std::fs::read(&path).unwrap();
    assert!(import_bytes(&path, &bytes, 10.0).is_ok());
    for len in 0..bytes.len() {
        let e = import_bytes(&path, &bytes[..len], 10.0).expect_err("a truncated file").to_string();
        assert!(e.contains("small.gsd") && e.contains("GSD") && !e.contains('\n'), "prefix {len}: {e}");
    }
}

#[test]
fn corrupted_headers_indexes_and_data_never_panic() {
    let path = fixture("small.gsd");
    let bytes = std::fs::read(&path).unwrap();
    let len = bytes.len() as u64;
    // Every 8-byte word of the header and the index set to extremes.
    let index_end = (256 + 4096).min(bytes.len());
    for at in (0..index_end - 8).step_by(4) {
        for v in [0, 1, 31, 32, len - 1, len, len + 1, 1 << 32, 1 << 63, u64::MAX] {
            let mut b = bytes.clone();
            b[at..at + 8].copy_from_slice(&v.to_le_bytes());
            bounded(import_bytes(&path, &b, 10.0), b.len());
        }
    }
    // Random byte flips anywhere.
    let mut rng = SplitMix64::new(34);
    for _ in 0..3000 {
        let mut b = bytes.clone();
        for _ in 0..1 + rng.below(4) {
            let at = rng.below(len) as usize;
            b[at] = rng.next_u64() as u8;
        }
        bounded(import_bytes(&path, &b, 10.0), b.len());
    }
}

/// What a corrupted file may give: a one-line error, or at most one row per
/// `BYTES_PER_ROW` with every position in the box.
fn bounded(result: shared::Result<(ParticlesTable, shared::import::ImportReport)>, file: usize) {
    match result {
        Ok((t, _)) => {
            assert!(t.step.len() <= file / BYTES_PER_ROW);
            assert!(t.x.iter().chain(&t.y).all(|p| (0.0..10.0).contains(p)));
        }
        Err(e) => assert!(!e.to_string().contains('\n'), "{e}"),
    }
}

/// A minimal GSD writer for hand-made files: `chunk` adds a chunk to a frame (frames in
/// order), `bytes` lays out header, data, index and namelist.
#[derive(Default)]
struct Writer {
    names: Vec<String>,
    entries: Vec<(u64, u16, u8, u64, u32, Vec<u8>)>,
    v1: bool,
    schema: Option<&'static str>,
}

const FLOAT: u8 = 9;

impl Writer {
    fn chunk(&mut self, frame: u64, name: &str, ty: u8, n: u64, m: u32, data: Vec<u8>) -> &mut Self {
        let id = match self.names.iter().position(|x| x == name) {
            Some(id) => id,
            None => {
                self.names.push(name.into());
                self.names.len() - 1
            }
        };
        self.entries.push((frame, id as u16, ty, n, m, data));
        self
    }

    fn floats(&mut self, frame: u64, name: &str, m: u32, values: &[f32]) -> &mut Self {
        let data = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        self.chunk(frame, name, FLOAT, (values.len() as u32 / m) as u64, m, data)
    }

    /// A frame: step, dimensions, box, N and positions.
    fn frame(&mut self, frame: u64, step: u64, dimensions: u8, boxed: [f32; 6], positions: &[[f32; 3]]) -> &mut Self {
        self.chunk(frame, "configuration/step", 4, 1, 1, step.to_le_bytes().to_vec());
        self.chunk(frame, "configuration/dimensions", 1, 1, 1, vec![dimensions]);
        self.floats(frame, "configuration/box", 1, &boxed);
        self.chunk(frame, "particles/N", 3, 1, 1, (positions.len() as u32).to_le_bytes().to_vec());
        self.floats(frame, "particles/position", 3, positions.as_flattened())
    }

    /// A 2D frame in a box side × side.
    fn frame2d(&mut self, frame: u64, step: u64, side: f32, positions: &[[f32; 3]]) -> &mut Self {
        self.frame(frame, step, 2, [side, side, 0.0, 0.0, 0.0, 0.0], positions)
    }

    fn step(&mut self, frame: u64, step: u64) -> &mut Self {
        self.chunk(frame, "configuration/step", 4, 1, 1, step.to_le_bytes().to_vec())
    }

    fn bytes(&self) -> Vec<u8> {
        let mut out = vec![0u8; 256];
        let mut index = Vec::new();
        for (frame, id, ty, n, m, data) in &self.entries {
            let location = out.len() as u64;
            out.extend_from_slice(data);
            index.extend_from_slice(&frame.to_le_bytes());
            index.extend_from_slice(&n.to_le_bytes());
            index.extend_from_slice(&location.to_le_bytes());
            index.extend_from_slice(&m.to_le_bytes());
            index.extend_from_slice(&id.to_le_bytes());
            index.extend_from_slice(&[*ty, 0]);
        }
        index.extend_from_slice(&[0; 32]); // the end of the list
        let index_at = out.len() as u64;
        out.extend_from_slice(&index);
        let mut names = Vec::new();
        for name in &self.names {
            names.extend_from_slice(name.as_bytes());
            names.push(0);
            if self.v1 {
                names.resize(names.len().next_multiple_of(64), 0);
            }
        }
        names.resize((names.len() + 1).next_multiple_of(64), 0);
        let names_at = out.len() as u64;
        out.extend_from_slice(&names);
        let version: u32 = if self.v1 { 1 << 16 } else { 2 << 16 | 1 };
        let header = [MAGIC, index_at, index.len() as u64 / 32, names_at, names.len() as u64 / 64];
        for (k, v) in header.iter().enumerate() {
            out[8 * k..8 * k + 8].copy_from_slice(&v.to_le_bytes());
        }
        out[44..48].copy_from_slice(&version.to_le_bytes());
        out[48..53].copy_from_slice(b"tests");
        let schema = self.schema.unwrap_or("hoomd").as_bytes();
        out[112..112 + schema.len()].copy_from_slice(schema);
        out
    }
}

fn read(w: &Writer) -> Result<(ParticlesTable, shared::import::ImportReport), String> {
    import_bytes(Path::new("made.gsd"), &w.bytes(), 10.0).map_err(|e| e.to_string())
}

fn error(w: &Writer, parts: &[&str]) {
    let e = read(w).expect_err("a bad file");
    assert!(!e.contains('\n') && e.starts_with("made.gsd: GSD "), "{e}");
    for p in parts {
        assert!(e.contains(p), "`{p}` not in: {e}");
    }
}

const TWO: [[f32; 3]; 2] = [[-4.5, 0.0, 0.0], [1.0, 4.0, 0.0]];

#[test]
fn hand_made_files_follow_the_hoomd_defaults() {
    let mut w = Writer::default();
    w.frame2d(0, 7, 10.0, &TWO);
    w.floats(0, "particles/orientation", 4, &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
    // Frame 1: only a step and positions; box, dimensions, N, orientation from frame 0.
    w.step(1, 8).floats(1, "particles/position", 3, &[0.0, 0.0, 0.0, 2.0, 2.0, 0.0]);
    // Frame 2: one particle, so frame 0's orientation does not apply (identity).
    w.frame2d(2, 9, 10.0, &[[3.0, 3.0, 0.0]]);
    let (t, report) = read(&w).unwrap();
    assert_eq!((report.rows, report.steps), (5, 3));
    assert_eq!(t.step, [7, 7, 8, 8, 9]);
    assert_eq!(t.id, [0, 1, 0, 1, 0]);
    assert_eq!(t.x, [0.5, 6.0, 5.0, 7.0, 8.0]);
    assert_eq!(t.y, [5.0, 9.0, 5.0, 7.0, 8.0]);
    assert_eq!(t.theta[0], 0.0);
    assert!((t.theta[1] - std::f64::consts::PI).abs() < 1e-15, "2 atan2(1, 0) = π");
    assert_eq!(t.theta[3], t.theta[1], "frame 1 takes frame 0's orientation");
    assert_eq!(t.theta[4], 0.0, "N differs from frame 0's: the default orientation");

    // GSD 1.x: names in 64-byte segments.
    let mut v1 = Writer { v1: true, ..Writer::default() };
    v1.frame2d(0, 0, 10.0, &TWO);
    assert_eq!(read(&v1).unwrap().0.x, [0.5, 6.0]);
}

#[test]
fn frames_that_are_not_2d_square_and_complete_are_errors() {
    // Dimensions 3, or absent (the default is 3).
    let mut w = Writer::default();
    w.frame(0, 0, 3, [10.0, 10.0, 10.0, 0.0, 0.0, 0.0], &TWO);
    error(&w, &["frame 0 (step 0), chunk `configuration/dimensions`", "dimensions = 3", "2D"]);
    let mut w = Writer::default();
    w.floats(0, "configuration/box", 1, &[10.0, 10.0, 0.0, 0.0, 0.0, 0.0]);
    w.floats(0, "particles/position", 3, TWO.as_flattened());
    error(&w, &["configuration/dimensions", "default"]);
    // z ≠ 0 in frame 1.
    let mut w = Writer::default();
    w.frame2d(0, 0, 10.0, &TWO);
    w.frame2d(1, 5, 10.0, &[[1.0, 1.0, 0.0], [1.0, 1.0, 0.5]]);
    error(&w, &["frame 1 (step 5), chunk `particles/position`", "particle 1", "z = 0.5", "3D"]);
    // A rectangular, a tilted box, a box other than the scene's.
    let mut w = Writer::default();
    w.frame2d(0, 0, 10.0, &TWO);
    w.step(1, 1).floats(1, "configuration/box", 1, &[10.0, 12.0, 0.0, 0.0, 0.0, 0.0]);
    error(&w, &["frame 1 (step 1), chunk `configuration/box`", "Ly = 12", "square"]);
    let mut w = Writer::default();
    w.frame(0, 0, 2, [10.0, 10.0, 0.0, 0.5, 0.0, 0.0], &TWO);
    error(&w, &["configuration/box", "tilt", "0.5"]);
    let mut w = Writer::default();
    w.frame2d(0, 0, 12.0, &TWO);
    error(&w, &["configuration/box", "12", "box.side 10"]);
    // No box in any frame.
    let mut w = Writer::default();
    w.chunk(0, "configuration/dimensions", 1, 1, 1, vec![2]);
    w.floats(0, "particles/position", 3, TWO.as_flattened());
    error(&w, &["frame 0 (step 0), chunk `configuration/box`", "absent"]);
    // Positions absent; or frame 0's, for another particle count.
    let mut w = Writer::default();
    w.floats(0, "configuration/box", 1, &[10.0, 10.0, 0.0, 0.0, 0.0, 0.0]);
    w.chunk(0, "configuration/dimensions", 1, 1, 1, vec![2]);
    w.chunk(0, "particles/N", 3, 1, 1, 2u32.to_le_bytes().to_vec());
    error(&w, &["frame 0 (step 0), chunk `particles/position`", "absent", "N = 2"]);
    let mut w = Writer::default();
    w.frame2d(0, 0, 10.0, &TWO);
    w.step(1, 1).chunk(1, "particles/N", 3, 1, 1, 3u32.to_le_bytes().to_vec());
    error(&w, &["frame 1 (step 1), chunk `particles/position`", "frame 0's is for 2 particles"]);
    // A position chunk of the wrong shape or type; an orientation out of the plane.
    let mut w = Writer::default();
    w.frame2d(0, 0, 10.0, &TWO);
    w.step(1, 1).floats(1, "particles/position", 3, &[1.0, 1.0, 0.0]);
    error(&w, &["frame 1 (step 1)", "particles/position", "1×3", "expected N×3 = 2×3"]);
    let mut w = Writer::default();
    w.frame2d(0, 0, 10.0, &TWO);
    w.floats(0, "particles/orientation", 4, &[1.0, 0.0, 0.0, 0.0, 0.6, 0.8, 0.0, 0.0]);
    error(&w, &["particles/orientation", "particle 1", "plane"]);
    // A frame without a step repeats frame 0's step.
    let mut w = Writer::default();
    w.frame2d(0, 4, 10.0, &TWO);
    w.floats(1, "particles/position", 3, TWO.as_flattened());
    error(&w, &["frame 1 (step 4), chunk `configuration/step`", "repeats"]);
}

#[test]
fn corrupt_headers_and_indexes_are_named() {
    let mut w = Writer::default();
    w.frame2d(0, 0, 10.0, &TWO);
    let good = w.bytes();
    let check = |bytes: &[u8], parts: &[&str]| {
        let e = import_bytes(Path::new("made.gsd"), bytes, 10.0).unwrap_err().to_string();
        assert!(parts.iter().all(|p| e.contains(p)) && !e.contains('\n'), "{e}");
    };
    let mut b = good.clone();
    b[0] ^= 1;
    check(&b, &["GSD header", "not a GSD file", "magic"]);
    let mut b = good.clone();
    b[44..48].copy_from_slice(&(3u32 << 16).to_le_bytes());
    check(&b, &["GSD header", "version 3.0"]);
    check(&Writer { schema: Some("other"), ..Writer::default() }.bytes(), &["schema `other`"]);
    let mut b = good.clone();
    b[16..24].copy_from_slice(&(u64::MAX / 2).to_le_bytes());
    check(&b, &["GSD header", "index of", "past the end of the file"]);
    // Index entry 4 (the positions): data past the end, a huge N, an unknown type,
    // non-zero flags, a frame out of order.
    let index_at = u64::from_le_bytes(good[8..16].try_into().unwrap()) as usize;
    let entry = |k: usize, field: usize| index_at + 32 * k + field;
    let mut b = good.clone();
    b[entry(4, 16)..entry(4, 24)].copy_from_slice(&(good.len() as u64 - 4).to_le_bytes());
    check(&b, &["GSD index entry 4", "2×3 float32", "past the end"]);
    let mut b = good.clone();
    b[entry(4, 8)..entry(4, 16)].copy_from_slice(&(u64::MAX / 3).to_le_bytes());
    check(&b, &["GSD index entry 4", "past the end"]);
    let mut b = good.clone();
    b[entry(4, 30)] = 42;
    check(&b, &["GSD index entry 4", "type 42"]);
    let mut b = good.clone();
    b[entry(4, 31)] = 1;
    check(&b, &["GSD index entry 4", "flags"]);
    let mut w2 = Writer::default();
    w2.frame2d(1, 1, 10.0, &TWO).frame2d(0, 0, 10.0, &TWO);
    check(&w2.bytes(), &["GSD index entry 5", "sorted by frame"]);
}

#[test]
fn frames_that_reuse_positions_are_bounded_by_the_file_size() {
    // 200 particles in frame 0, then frames that store only a step (40 bytes each) and
    // take frame 0's 200 positions: rows would grow far faster than the file.
    let positions: Vec<[f32; 3]> = (0..200).map(|i| [(i % 10) as f32, (i / 10) as f32 * 0.5 - 5.0, 0.0]).collect();
    let mut w = Writer::default();
    w.frame2d(0, 0, 10.0, &positions);
    for f in 1..500u64 {
        w.step(f, f);
    }
    let file = w.bytes().len();
    let e = read(&w).unwrap_err();
    assert!(e.contains("chunk `particles/N`") && e.contains(&format!("{} rows", file / BYTES_PER_ROW)), "{e}");
    // Within the bound, a frame may take frame 0's positions.
    let mut w = Writer::default();
    w.frame2d(0, 0, 10.0, &positions[..20]).step(1, 1);
    let (t, report) = read(&w).unwrap();
    assert_eq!((report.rows, &t.x[..20]), (40, &t.x[20..]));
}
