//! LAMMPS text dumps (`dump custom`, `dump atom`): frames of
//!
//! ```text
//! ITEM: TIMESTEP
//! 1000
//! ITEM: NUMBER OF ATOMS
//! 10
//! ITEM: BOX BOUNDS pp pp pp
//! -5 5
//! -5 5
//! -0.5 0.5
//! ITEM: ATOMS id type x y z mux muy fx fy
//! 3 1 -0.759 -1.938 0 -0.829 -0.560 -0.578 -0.043
//! ...
//! ```
//!
//! `ITEM: UNITS` and `ITEM: TIME` (from `dump_modify units/time yes`) are skipped. The
//! ATOMS columns used are `id`, one position pair (`x y`, `xu yu`, `xs ys` or `xsu ysu`,
//! in that order of preference; scaled ones are multiplied by the box length), the
//! orientation (`theta`, else `mux muy`), `fx fy` when present, and the matching z
//! column when present; other columns are ignored. See the [module docs](super) for the
//! conventions. The box must be orthogonal (no `xy xz yz` tilt), periodic (`pp`) in x
//! and y, and square. NUMBER OF ATOMS must equal the rows that follow, and no memory is
//! reserved from it: a count the rows do not back is an error, not an allocation. Every
//! line must end in a line ending, as LAMMPS writes them, so that a file cut inside its
//! last number is refused rather than read with that number shortened.

use std::collections::HashSet;
use std::io::BufRead;
use std::path::Path;

use super::{BOX_TOLERANCE, ImportReport, Poses, check_side, same_length};
use crate::error::{Error, Result};
use crate::tables::ParticlesTable;

/// Position column triples (x, y, z) in order of preference, and whether they are
/// scaled by the box length.
const POSITIONS: [([&str; 3], bool); 4] =
    [(["x", "y", "z"], false), (["xu", "yu", "zu"], false), (["xs", "ys", "zs"], true), (["xsu", "ysu", "zsu"], true)];

/// Reads a LAMMPS text dump from `reader` (named `path` in errors) into a `particles`
/// table for a box of side `side` (which the dump's box must equal).
pub fn import_reader(path: &Path, reader: impl BufRead, side: f64) -> Result<(ParticlesTable, ImportReport)> {
    let mut dump = Dump { path, lines: Lines { path, reader, buf: String::new(), number: 0, held: false }, side };
    let mut poses = Poses::new(side);
    while dump.frame(&mut poses)? {}
    poses.finish(path)
}

/// Lines of the dump, numbered from 1, with one line of look-ahead.
struct Lines<'a, R> {
    path: &'a Path,
    reader: R,
    buf: String,
    number: usize,
    held: bool,
}

impl<R: BufRead> Lines<'_, R> {
    /// The next line's number and text (without its line ending), or `None` at the end.
    fn next(&mut self) -> Result<Option<(usize, &str)>> {
        if !self.held {
            self.buf.clear();
            let read = self.reader.read_line(&mut self.buf).map_err(|e| match e.kind() {
                std::io::ErrorKind::InvalidData => Error::format(
                    self.path,
                    format!("LAMMPS dump line {}: the line is not UTF-8 text", self.number + 1),
                ),
                _ => Error::io(self.path, e),
            })?;
            if read == 0 {
                return Ok(None);
            }
            if !self.buf.ends_with('\n') {
                // LAMMPS ends every line; a cut file could end in a shortened number.
                let problem = "the last line has no line ending: the file is truncated";
                return Err(Error::format(self.path, format!("LAMMPS dump line {}: {problem}", self.number + 1)));
            }
            self.number += 1;
        }
        self.held = false;
        Ok(Some((self.number, self.buf.trim_end_matches(['\n', '\r']))))
    }

    /// Makes the line just read the next one again.
    fn hold(&mut self) {
        self.held = true;
    }
}

/// The box: lower bounds and lengths in x, y, z.
#[derive(Debug, Clone, Copy)]
struct Bounds {
    lo: [f64; 3],
    len: [f64; 3],
}

/// How a row's orientation is read.
#[derive(Debug, Clone, Copy)]
enum Orientation {
    Theta(usize),
    Dipole(usize, usize),
}

/// Where the used columns are in an ATOMS row.
#[derive(Debug)]
struct Columns {
    names: Vec<String>,
    id: usize,
    position: [usize; 2],
    z: Option<usize>,
    scaled: bool,
    orientation: Orientation,
    force: Option<[usize; 2]>,
}

impl Columns {
    /// The columns of `ITEM: ATOMS <names>`.
    fn new(names: &str) -> std::result::Result<Self, String> {
        let names: Vec<String> = names.split_whitespace().map(str::to_owned).collect();
        let mut seen = HashSet::new();
        if let Some(twice) = names.iter().find(|n| !seen.insert(n.as_str())) {
            return Err(format!("`ITEM: ATOMS` names column `{twice}` twice"));
        }
        let find = |name: &str| names.iter().position(|n| n == name);
        let id = find("id").ok_or("`ITEM: ATOMS` has no `id` column")?;
        let Some((position, z, scaled)) =
            POSITIONS.iter().find_map(|&([x, y, z], scaled)| Some(([find(x)?, find(y)?], find(z), scaled)))
        else {
            return Err("`ITEM: ATOMS` has no position columns (`x y`, `xu yu`, `xs ys` or `xsu ysu`)".into());
        };
        let orientation = match (find("theta"), find("mux"), find("muy")) {
            (Some(t), _, _) => Orientation::Theta(t),
            (None, Some(mx), Some(my)) => Orientation::Dipole(mx, my),
            _ => {
                let problem =
                    "`ITEM: ATOMS` has no `theta` column and no `mux muy` columns: the orientation is unknown";
                return Err(problem.into());
            }
        };
        let force = match (find("fx"), find("fy")) {
            (Some(fx), Some(fy)) => Some([fx, fy]),
            (None, None) => None,
            _ => return Err("`ITEM: ATOMS` has only one of the force columns `fx fy`".into()),
        };
        Ok(Columns { names, id, position, z, scaled, orientation, force })
    }
}

/// One atom row.
#[derive(Debug)]
struct Row {
    id: u32,
    position: [f64; 2],
    theta: f64,
    force: Option<[f64; 2]>,
}

/// Parses one atom row in a box `bounds`; the problem names the column.
fn row(line: &str, columns: &Columns, bounds: &Bounds) -> std::result::Result<Row, String> {
    let tokens: Vec<&str> = line.split_ascii_whitespace().take(columns.names.len() + 1).collect();
    if tokens.len() != columns.names.len() {
        let values = line.split_ascii_whitespace().count();
        return Err(format!("the row has {values} values for the {} columns of `ITEM: ATOMS`", columns.names.len()));
    }
    let value = |k: usize| -> std::result::Result<f64, String> {
        let (name, token) = (&columns.names[k], tokens[k]);
        let v: f64 = token.parse().map_err(|_| format!("column `{name}`: `{token}` is not a number"))?;
        if v.is_finite() { Ok(v) } else { Err(format!("column `{name}`: {v} is not finite")) }
    };
    let token = tokens[columns.id];
    let id = token
        .parse::<u64>()
        .ok()
        .filter(|&id| id >= 1)
        .ok_or_else(|| format!("column `id`: `{token}` is not a LAMMPS atom id (an integer ≥ 1)"))?;
    let id = u32::try_from(id - 1).map_err(|_| format!("column `id`: {id} exceeds {}", u64::from(u32::MAX) + 1))?;
    let mut position = [0.0; 2];
    for (axis, p) in position.iter_mut().enumerate() {
        let v = value(columns.position[axis])?;
        *p = if columns.scaled { v * bounds.len[axis] } else { v - bounds.lo[axis] };
        if !p.is_finite() {
            return Err(format!("column `{}`: {v} is too large for the box", columns.names[columns.position[axis]]));
        }
    }
    if let Some(k) = columns.z {
        let v = value(k)?;
        let z = if columns.scaled { bounds.lo[2] + v * bounds.len[2] } else { v };
        if z.abs() > BOX_TOLERANCE * bounds.len[0] {
            return Err(format!("column `{}`: z = {z}: a 3D frame (2D dumps have z = 0)", columns.names[k]));
        }
    }
    let theta = match columns.orientation {
        Orientation::Theta(k) => value(k)?,
        Orientation::Dipole(kx, ky) => {
            let (mx, my) = (value(kx)?, value(ky)?);
            if mx == 0.0 && my == 0.0 {
                return Err("columns `mux muy`: the dipole (0, 0) has no direction".into());
            }
            my.atan2(mx)
        }
    };
    let force = columns.force.map(|[kx, ky]| Ok::<_, String>([value(kx)?, value(ky)?])).transpose()?;
    Ok(Row { id, position, theta, force })
}

/// Checks the boundary flags of `ITEM: BOX BOUNDS <flags>`: three, untilted, x and y
/// periodic.
fn check_flags(flags: &str) -> std::result::Result<(), String> {
    let flags: Vec<&str> = flags.split_whitespace().collect();
    let item = format!("`ITEM: BOX BOUNDS {}`", flags.join(" "));
    if flags.iter().any(|f| matches!(*f, "xy" | "xz" | "yz" | "abc" | "origin")) {
        return Err(format!("{item}: a tilted (triclinic) box; only orthogonal boxes are read"));
    }
    let [x, y, _] = flags[..] else {
        return Err(format!("{item}: expected three boundary flags such as `pp pp pp`"));
    };
    for (axis, flag) in [("x", x), ("y", y)] {
        if flag != "pp" {
            return Err(format!("{item}: the {axis} boundary is `{flag}`, not periodic (`pp`)"));
        }
    }
    Ok(())
}

/// The `lo hi` of one bounds line.
fn bound(axis: &str, line: &str) -> std::result::Result<(f64, f64), String> {
    let expected = format!("{axis} bounds `{line}`: expected two finite numbers lo < hi");
    let values: Vec<f64> = line
        .split_whitespace()
        .map(|v| v.parse().map_err(|_| expected.clone()))
        .collect::<std::result::Result<_, _>>()?;
    let &[lo, hi] = &values[..] else {
        let tilt = if values.len() == 3 { " (a third one is a tilt factor: tilted boxes are not read)" } else { "" };
        return Err(format!("{expected}{tilt}"));
    };
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return Err(expected);
    }
    Ok((lo, hi))
}

/// The reader's state: the input, its name, the scene's side.
struct Dump<'a, R> {
    path: &'a Path,
    lines: Lines<'a, R>,
    side: f64,
}

impl<R: BufRead> Dump<'_, R> {
    /// The error at `line` of the frame at `timestep`.
    fn fail(&self, line: usize, timestep: Option<u64>, problem: impl std::fmt::Display) -> Error {
        let at = timestep.map_or(String::new(), |t| format!(" (timestep {t})"));
        Error::format(self.path, format!("LAMMPS dump line {line}{at}: {problem}"))
    }

    /// The next line, owned, or an error naming what was expected at the end of the file.
    fn line(&mut self, timestep: Option<u64>, expected: &str) -> Result<(usize, String)> {
        let next = self.lines.next()?;
        match next {
            Some((n, text)) => Ok((n, text.to_owned())),
            None => Err(self.fail(self.lines.number, timestep, format!("the file ends before {expected}"))),
        }
    }

    /// The integer on the line after `ITEM: <item>`.
    fn integer(&mut self, timestep: Option<u64>, item: &str) -> Result<u64> {
        let (n, text) = self.line(timestep, &format!("the value of `ITEM: {item}`"))?;
        text.trim()
            .parse()
            .map_err(|_| self.fail(n, timestep, format!("`ITEM: {item}`: `{text}` is not an integer ≥ 0")))
    }

    /// Reads one frame into `poses`; false at the end of the file.
    fn frame(&mut self, poses: &mut Poses) -> Result<bool> {
        let (mut timestep, mut atoms, mut bounds_seen) = (None, None, None);
        let columns = loop {
            let next = self.lines.next()?;
            let Some((n, text)) = next else {
                if timestep.is_none() && atoms.is_none() && bounds_seen.is_none() {
                    return Ok(false);
                }
                return Err(self.fail(self.lines.number, timestep, "the file ends before `ITEM: ATOMS`"));
            };
            let text = text.trim().to_owned();
            if text.is_empty() {
                continue;
            }
            let Some(item) = text.strip_prefix("ITEM:").map(str::trim) else {
                return Err(self.fail(n, timestep, format!("expected an `ITEM:` line, found `{text}`")));
            };
            let twice = |seen: bool| match seen {
                true => Err(self.fail(n, timestep, format!("`ITEM: {item}` twice in a frame"))),
                false => Ok(()),
            };
            if item == "TIMESTEP" {
                twice(timestep.is_some())?;
                let t = self.integer(None, item)?;
                if !poses.start_step(t) {
                    return Err(self.fail(self.lines.number, Some(t), "the timestep repeats an earlier frame's"));
                }
                timestep = Some(t);
            } else if item == "NUMBER OF ATOMS" {
                twice(atoms.is_some())?;
                atoms = Some(self.integer(timestep, item)?);
            } else if item == "UNITS" || item == "TIME" {
                self.line(timestep, &format!("the value of `ITEM: {item}`"))?;
            } else if let Some(flags) = item.strip_prefix("BOX BOUNDS") {
                twice(bounds_seen.is_some())?;
                bounds_seen = Some(self.box_bounds(n, flags, timestep)?);
            } else if let Some(names) = item.strip_prefix("ATOMS").filter(|r| r.is_empty() || r.starts_with(' ')) {
                break Columns::new(names).map_err(|p| self.fail(n, timestep, p))?;
            } else {
                return Err(self.fail(n, timestep, format!("unknown item `ITEM: {item}`")));
            }
        };
        let header_line = self.lines.number;
        let (Some(step), Some(atoms), Some(b)) = (timestep, atoms, bounds_seen) else {
            let missing = [
                ("TIMESTEP", timestep.is_none()),
                ("NUMBER OF ATOMS", atoms.is_none()),
                ("BOX BOUNDS", bounds_seen.is_none()),
            ];
            let missing: Vec<&str> = missing.iter().filter(|m| m.1).map(|m| m.0).collect();
            return Err(self.fail(
                header_line,
                timestep,
                format!("`ITEM: ATOMS` before `ITEM: {}`", missing.join("`, `ITEM: ")),
            ));
        };
        self.atoms(step, atoms, &columns, &b, poses)?;
        Ok(true)
    }

    /// The box of `ITEM: BOX BOUNDS <flags>` (at line `header`) and its three bound
    /// lines: square, and of the scene's side.
    fn box_bounds(&mut self, header: usize, flags: &str, timestep: Option<u64>) -> Result<Bounds> {
        check_flags(flags).map_err(|p| self.fail(header, timestep, format!("box: {p}")))?;
        let mut b = Bounds { lo: [0.0; 3], len: [0.0; 3] };
        for (k, axis) in ["x", "y", "z"].into_iter().enumerate() {
            let (n, text) = self.line(timestep, &format!("the {axis} bounds"))?;
            let (lo, hi) = bound(axis, &text).map_err(|p| self.fail(n, timestep, format!("box: {p}")))?;
            (b.lo[k], b.len[k]) = (lo, hi - lo);
        }
        let [lx, ly, _] = b.len;
        let square = match same_length(lx, ly) {
            true => Ok(lx),
            false => Err(format!("box {lx} × {ly}: the box must be square (tolerance {BOX_TOLERANCE:e} relative)")),
        };
        square.and_then(|l| check_side(l, self.side)).map_err(|p| self.fail(header, timestep, format!("box: {p}")))?;
        Ok(b)
    }

    /// Reads the `count` atom rows of the frame at `step`, and checks that no more follow.
    fn atoms(&mut self, step: u64, count: u64, columns: &Columns, b: &Bounds, poses: &mut Poses) -> Result<()> {
        let mut ids = HashSet::new();
        let short = |read: u64| format!("only {read} atom rows follow NUMBER OF ATOMS = {count}");
        for read in 0..count {
            let next = self.lines.next()?;
            let Some((n, text)) = next else {
                return Err(self.fail(self.lines.number, Some(step), format!("the file ends: {}", short(read))));
            };
            if text.trim_start().starts_with("ITEM:") {
                let problem = format!("`{}`: {}", text.trim(), short(read));
                return Err(self.fail(n, Some(step), problem));
            }
            let r = row(text, columns, b).map_err(|p| self.fail(n, Some(step), p))?;
            if !ids.insert(r.id) {
                let problem = format!("column `id`: atom {} appears twice in the frame", u64::from(r.id) + 1);
                return Err(self.fail(n, Some(step), problem));
            }
            poses.push(step, r.id, r.position, r.theta, r.force);
        }
        let next = self.lines.next()?;
        if let Some((n, text)) = next {
            let text = text.trim();
            if !text.is_empty() && !text.starts_with("ITEM:") {
                let problem = format!("`{text}`: more atom rows than NUMBER OF ATOMS = {count}");
                return Err(self.fail(n, Some(step), problem));
            }
            self.lines.hold();
        }
        Ok(())
    }
}
