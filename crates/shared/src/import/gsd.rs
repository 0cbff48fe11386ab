//! HOOMD-blue GSD trajectories (GSD file layer 1.x and 2.x, `hoomd` schema), read
//! against the published GSD specification.
//!
//! The file is a 256-byte header (magic `0x65DF65DF65DF65DF`, the index's and the
//! namelist's locations and sizes, the versions and the schema name), a namelist of
//! chunk names, and an index of 32-byte entries `{frame u64, N u64, location i64, M u32,
//! id u16, type u8, flags u8}`, sorted by frame, that point to N×M arrays of data. This
//! reader uses `configuration/step`, `configuration/dimensions`, `configuration/box`
//! (Lx Ly Lz xy xz yz), `particles/N`, `particles/position` (N×3) and
//! `particles/orientation` (N×4 quaternions w, x, y, z); see the [module docs](super)
//! for the conventions. Lz is ignored: HOOMD's 2D frames are marked by dimensions = 2
//! and z = 0, and older HOOMD versions wrote Lz = 1 in 2D.
//!
//! The bytes are untrusted. Every location, count and size is checked against the
//! file's length (with overflow-checked arithmetic) before it is used, and the rows
//! built are at most one per [`BYTES_PER_ROW`] bytes of the file, so memory stays a
//! small multiple of the file's size whatever the index says. (Frames that take frame
//! 0's positions add rows without adding bytes: a file that repeats one configuration
//! in many frames is refused past that bound.)

use std::ops::Range;
use std::path::Path;

use super::{BOX_TOLERANCE, ImportReport, Poses, check_side, same_length};
use crate::error::{Error, Result};
use crate::tables::ParticlesTable;

/// The GSD magic number, the file's first 8 bytes (little-endian).
pub const MAGIC: u64 = 0x65DF_65DF_65DF_65DF;

/// File bytes per imported row, at least: a stored float32 position is 12 bytes. Bounds
/// the rows of frames that share a position chunk or take frame 0's.
pub const BYTES_PER_ROW: usize = 12;

const HEADER_BYTES: usize = 256;
const ENTRY_BYTES: u64 = 32;
const NAME_BYTES: u64 = 64;
/// Names an index entry can refer to (its name id is a u16).
const MAX_NAMES: usize = 1 << 16;
const TYPE_FLOAT: u8 = 9;
const TYPE_DOUBLE: u8 = 10;
/// Out-of-plane quaternion components tolerated, relative to the quaternion's norm.
const PLANAR_TOLERANCE: f64 = 1e-6;

/// The chunks this reader uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Chunk {
    Step,
    Dimensions,
    Box,
    N,
    Position,
    Orientation,
}

const CHUNKS: [Chunk; 6] = [Chunk::Step, Chunk::Dimensions, Chunk::Box, Chunk::N, Chunk::Position, Chunk::Orientation];

impl Chunk {
    fn name(self) -> &'static str {
        match self {
            Chunk::Step => "configuration/step",
            Chunk::Dimensions => "configuration/dimensions",
            Chunk::Box => "configuration/box",
            Chunk::N => "particles/N",
            Chunk::Position => "particles/position",
            Chunk::Orientation => "particles/orientation",
        }
    }
}

/// The name and byte size of a GSD element type.
fn gsd_type(ty: u8) -> Option<(&'static str, u64)> {
    Some(match ty {
        1 => ("uint8", 1),
        2 => ("uint16", 2),
        3 => ("uint32", 4),
        4 => ("uint64", 8),
        5 => ("int8", 1),
        6 => ("int16", 2),
        7 => ("int32", 4),
        8 => ("int64", 8),
        TYPE_FLOAT => ("float32", 4),
        TYPE_DOUBLE => ("float64", 8),
        11 => ("character", 1),
        _ => return None,
    })
}

/// One index entry of a chunk this reader uses, its data range checked.
#[derive(Debug, Clone)]
struct Entry {
    n: u64,
    m: u32,
    ty: u8,
    data: Range<usize>,
}

/// Where the header says the index and the namelist are.
#[derive(Debug)]
struct Layout {
    index: Range<usize>,
    index_entries: u64,
    names: Range<usize>,
    /// GSD 1.x files store each name in a 64-byte segment.
    v1: bool,
}

/// The entries of the chunks used, in index order (sorted by frame), and the frame count.
#[derive(Debug)]
struct Index {
    chunks: Vec<(u64, Chunk, Entry)>,
    frames: u64,
}

/// Reads a GSD file's bytes (named `path` in errors) into a `particles` table for a box
/// of side `side` (which the file's box must equal). The entry point for in-memory data
/// and fuzzing; [`super::import_trajectory`] reads the file and calls it.
pub fn import_bytes(path: &Path, bytes: &[u8], side: f64) -> Result<(ParticlesTable, ImportReport)> {
    let fail = |place: &str, problem: String| Error::format(path, format!("GSD {place}: {problem}"));
    let layout = layout(bytes).map_err(|p| fail("header", p))?;
    let (ids, names) = chunk_ids(bytes, &layout).map_err(|p| fail("namelist", p))?;
    let index = index(bytes, &layout, &ids, names).map_err(|(k, p)| fail(&format!("index entry {k}"), p))?;
    if index.frames == 0 {
        return Err(fail("index", "holds no frame".into()));
    }
    let mut poses = Poses::new(side);
    read_frames(bytes, &index, side, &mut poses).map_err(|e| {
        let step = e.step.map_or(String::new(), |s| format!(" (step {s})"));
        fail(&format!("frame {}{step}, chunk `{}`", e.frame, e.chunk.name()), e.problem)
    })?;
    poses.finish(path)
}

/// Little-endian integers at `at`; 0 past the end (callers read within checked ranges).
fn le64(bytes: &[u8], at: usize) -> u64 {
    bytes.get(at..).and_then(|b| b.first_chunk::<8>()).map_or(0, |b| u64::from_le_bytes(*b))
}

fn le32(bytes: &[u8], at: usize) -> u32 {
    bytes.get(at..).and_then(|b| b.first_chunk::<4>()).map_or(0, |b| u32::from_le_bytes(*b))
}

fn le16(bytes: &[u8], at: usize) -> u16 {
    bytes.get(at..).and_then(|b| b.first_chunk::<2>()).map_or(0, |b| u16::from_le_bytes(*b))
}

/// The byte range `[location, location + count × size)` if it lies inside the file.
fn block(location: u64, count: u64, size: u64, file: usize) -> Option<Range<usize>> {
    let end = count.checked_mul(size)?.checked_add(location)?;
    if end > file as u64 {
        return None;
    }
    Some(usize::try_from(location).ok()?..usize::try_from(end).ok()?)
}

fn layout(bytes: &[u8]) -> std::result::Result<Layout, String> {
    let Some(header) = bytes.first_chunk::<HEADER_BYTES>() else {
        return Err(format!("not a GSD file: {} bytes, shorter than the {HEADER_BYTES}-byte header", bytes.len()));
    };
    let magic = le64(header, 0);
    if magic != MAGIC {
        return Err(format!("not a GSD file: magic {magic:#018x}, expected {MAGIC:#018x}"));
    }
    let version = le32(header, 44);
    let (major, minor) = (version >> 16, version & 0xffff);
    if !(1..3).contains(&major) {
        return Err(format!("GSD file layer version {major}.{minor}: this reader reads 1.x and 2.x"));
    }
    let schema = header.get(112..176).unwrap_or_default();
    let schema = schema.split(|&b| b == 0).next().unwrap_or_default();
    if schema != b"hoomd" {
        return Err(format!("schema `{}`: this reader reads the `hoomd` schema", schema.escape_ascii()));
    }
    let file = bytes.len();
    let (index_at, index_entries) = (le64(header, 8), le64(header, 16));
    let index = block(index_at, index_entries, ENTRY_BYTES, file).ok_or_else(|| {
        format!("an index of {index_entries} entries at byte {index_at} runs past the end of the file ({file} bytes)")
    })?;
    let (names_at, name_blocks) = (le64(header, 24), le64(header, 32));
    let names = block(names_at, name_blocks, NAME_BYTES, file).ok_or_else(|| {
        format!("a namelist of {name_blocks} × {NAME_BYTES} bytes at byte {names_at} runs past the end of the file ({file} bytes)")
    })?;
    Ok(Layout { index, index_entries, names, v1: major == 1 })
}

/// The name ids of the chunks used (`None` for those the file never names) and the
/// number of names.
fn chunk_ids(bytes: &[u8], layout: &Layout) -> std::result::Result<([Option<u16>; 6], usize), String> {
    let mut rest = bytes.get(layout.names.clone()).unwrap_or_default();
    let mut ids = [None; 6];
    let mut count = 0;
    while count < MAX_NAMES {
        let name = if layout.v1 {
            let Some((segment, after)) = rest.split_at_checked(NAME_BYTES as usize) else { break };
            rest = after;
            segment.split(|&b| b == 0).next().unwrap_or_default()
        } else {
            let Some(end) = rest.iter().position(|&b| b == 0) else {
                if rest.is_empty() {
                    break;
                }
                return Err(format!("name {count} has no NUL terminator before the end of the namelist"));
            };
            let (name, after) = rest.split_at(end);
            rest = after.get(1..).unwrap_or_default();
            name
        };
        if name.is_empty() {
            break;
        }
        for (id, chunk) in ids.iter_mut().zip(CHUNKS) {
            if id.is_none() && name == chunk.name().as_bytes() {
                *id = u16::try_from(count).ok();
            }
        }
        count += 1;
    }
    Ok((ids, count))
}

/// Validates every index entry up to the first with location 0 (the end of the list)
/// and keeps those of the chunks used. Errors carry the entry's position.
fn index(
    bytes: &[u8],
    layout: &Layout,
    ids: &[Option<u16>; 6],
    names: usize,
) -> std::result::Result<Index, (u64, String)> {
    let raw = bytes.get(layout.index.clone()).unwrap_or_default();
    let (entries, _) = raw.as_chunks::<{ ENTRY_BYTES as usize }>();
    let mut chunks = Vec::new();
    let mut last: Option<u64> = None;
    for (k, e) in (0u64..).zip(entries) {
        let (frame, n, location, m) = (le64(e, 0), le64(e, 8), le64(e, 16) as i64, le32(e, 24));
        let (id, ty, flags) = (le16(e, 28), e[30], e[31]);
        if location == 0 {
            break;
        }
        let Some((type_name, size)) = gsd_type(ty) else {
            return Err((k, format!("type {ty} is not a GSD type (1 to 11)")));
        };
        if flags != 0 {
            return Err((k, format!("flags {flags} are not 0: the entry is corrupt")));
        }
        if frame >= layout.index_entries {
            return Err((
                k,
                format!("frame {frame} is not below the {} index entries allocated", layout.index_entries),
            ));
        }
        if let Some(prev) = last.filter(|&p| frame < p) {
            return Err((k, format!("frame {frame} follows frame {prev}: the index must be sorted by frame")));
        }
        if usize::from(id) >= names {
            return Err((k, format!("name id {id} is not below the {names} names of the namelist")));
        }
        let data = u64::try_from(location).ok().and_then(|at| block(at, n, u64::from(m) * size, bytes.len()));
        let Some(data) = data else {
            return Err((
                k,
                format!(
                    "{n}×{m} {type_name} values at byte {location} run past the end of the file ({} bytes)",
                    bytes.len()
                ),
            ));
        };
        last = Some(frame);
        if let Some((_, chunk)) = ids.iter().zip(CHUNKS).find(|(i, _)| **i == Some(id)) {
            chunks.push((frame, chunk, Entry { n, m, ty, data }));
        }
    }
    Ok(Index { chunks, frames: last.map_or(0, |f| f + 1) })
}

/// A problem in one frame's chunk.
#[derive(Debug)]
struct FrameError {
    frame: u64,
    step: Option<u64>,
    chunk: Chunk,
    problem: String,
}

/// The entries of one frame, by [`Chunk`] order.
type Chunks<'a> = [Option<&'a Entry>; 6];

/// Walks frames 0..frames, resolving each chunk from the frame, else frame 0, else the
/// schema's default, and appends every particle to `poses`.
fn read_frames(bytes: &[u8], index: &Index, side: f64, poses: &mut Poses) -> std::result::Result<(), FrameError> {
    let max_rows = bytes.len() / BYTES_PER_ROW;
    let mut cursor = index.chunks.iter().peekable();
    let mut first: Chunks = [None; 6];
    let mut first_n = 0;
    for frame in 0..index.frames {
        let mut own: Chunks = [None; 6];
        while let Some((_, chunk, entry)) = cursor.next_if(|(f, _, _)| *f == frame) {
            if own[*chunk as usize].replace(entry).is_some() {
                let problem = "appears twice in the frame".into();
                return Err(FrameError { frame, step: None, chunk: *chunk, problem });
            }
        }
        if frame == 0 {
            first = own;
        }
        let at = |chunk: Chunk, step: Option<u64>| move |problem: String| FrameError { frame, step, chunk, problem };
        let config = |c: Chunk| own[c as usize].or(first[c as usize]);

        let step = config(Chunk::Step).map_or(Ok(0), |e| scalar(bytes, e)).map_err(at(Chunk::Step, None))?;
        if !poses.start_step(step) {
            let problem = format!("step {step} repeats an earlier frame's (an absent step is frame 0's)");
            return Err(at(Chunk::Step, Some(step))(problem));
        }
        let dimensions = config(Chunk::Dimensions).map_or(Ok(3), |e| scalar(bytes, e));
        let dimensions = dimensions.map_err(at(Chunk::Dimensions, Some(step)))?;
        if dimensions != 2 {
            let default = if config(Chunk::Dimensions).is_none() { " (the default: the chunk is absent)" } else { "" };
            let problem =
                format!("dimensions = {dimensions}{default}: only 2D frames (dimensions = 2, z = 0) are read");
            return Err(at(Chunk::Dimensions, Some(step))(problem));
        }
        let length = match config(Chunk::Box) {
            Some(e) => box_values(bytes, e).and_then(|b| square_side(&b)).and_then(|l| check_side(l, side).map(|()| l)),
            None => Err("absent (the default box is 1 × 1 × 1)".into()),
        };
        let length = length.map_err(at(Chunk::Box, Some(step)))?;
        let n = config(Chunk::N).map_or(Ok(0), |e| scalar(bytes, e)).map_err(at(Chunk::N, Some(step)))?;
        let n = u32::try_from(n).map_err(|_| at(Chunk::N, Some(step))(format!("N = {n} exceeds {}", u32::MAX)))?;
        if frame == 0 {
            first_n = n;
        }
        // Per-particle chunks come from frame 0 only when the particle count is the same.
        let particle = |c: Chunk| own[c as usize].or(first[c as usize].filter(|_| n == first_n));
        let Some(position) = particle(Chunk::Position) else {
            if n == 0 {
                continue;
            }
            let problem = match first[Chunk::Position as usize] {
                Some(_) => format!("absent, and frame 0's is for {first_n} particles, not N = {n}"),
                None => format!("absent: the frame has N = {n} particles and no positions"),
            };
            return Err(at(Chunk::Position, Some(step))(problem));
        };
        if poses.rows().saturating_add(n as usize) > max_rows {
            let problem = format!(
                "N = {n} would bring the import past {max_rows} rows, one per {BYTES_PER_ROW} bytes of the file \
                 (frames that store no positions of their own count too)"
            );
            return Err(at(Chunk::N, Some(step))(problem));
        }
        let position = array(bytes, position, n, 3).map_err(at(Chunk::Position, Some(step)))?;
        let orientation = particle(Chunk::Orientation).map(|e| array(bytes, e, n, 4)).transpose();
        let orientation = orientation.map_err(at(Chunk::Orientation, Some(step)))?;
        let quaternions = orientation.as_deref().map(|o| o.as_chunks::<4>().0);
        for (id, &[x, y, z]) in (0u32..).zip(position.as_chunks::<3>().0) {
            let shifted = [x + length / 2.0, y + length / 2.0];
            if !(shifted[0].is_finite() && shifted[1].is_finite() && z.is_finite()) {
                return Err(at(Chunk::Position, Some(step))(format!("particle {id} at ({x}, {y}, {z}) is not finite")));
            }
            if z != 0.0 {
                let problem = format!("particle {id} has z = {z}: a 3D frame (2D frames have z = 0)");
                return Err(at(Chunk::Position, Some(step))(problem));
            }
            let q = quaternions.and_then(|q| q.get(id as usize));
            let theta = q.map_or(Ok(0.0), |&q| in_plane_angle(q));
            let theta = theta.map_err(|p| at(Chunk::Orientation, Some(step))(format!("particle {id}: {p}")))?;
            poses.push(step, id, shifted, theta, None);
        }
    }
    Ok(())
}

/// The data bytes of an entry (inside the file: checked when the index was read).
fn data<'a>(bytes: &'a [u8], e: &Entry) -> &'a [u8] {
    bytes.get(e.data.clone()).unwrap_or_default()
}

fn type_name(ty: u8) -> &'static str {
    gsd_type(ty).map_or("unknown", |(name, _)| name)
}

/// A 1×1 chunk of an unsigned integer type.
fn scalar(bytes: &[u8], e: &Entry) -> std::result::Result<u64, String> {
    if e.n.checked_mul(u64::from(e.m)) != Some(1) {
        return Err(format!("has {}×{} values, expected 1×1", e.n, e.m));
    }
    let d = data(bytes, e);
    let value = match e.ty {
        1 => d.first().map(|&b| u64::from(b)),
        2 => d.first_chunk::<2>().map(|b| u64::from(u16::from_le_bytes(*b))),
        3 => d.first_chunk::<4>().map(|b| u64::from(u32::from_le_bytes(*b))),
        4 => d.first_chunk::<8>().map(|b| u64::from_le_bytes(*b)),
        _ => None,
    };
    value.ok_or_else(|| format!("has type {}, expected an unsigned integer", type_name(e.ty)))
}

/// A chunk of float32 or float64 values, as f64.
fn floats(bytes: &[u8], e: &Entry) -> std::result::Result<Vec<f64>, String> {
    let d = data(bytes, e);
    match e.ty {
        TYPE_FLOAT => Ok(d.as_chunks::<4>().0.iter().map(|b| f64::from(f32::from_le_bytes(*b))).collect()),
        TYPE_DOUBLE => Ok(d.as_chunks::<8>().0.iter().map(|b| f64::from_le_bytes(*b)).collect()),
        ty => Err(format!("has type {}, expected float32", type_name(ty))),
    }
}

/// The 6 values of a box chunk (checked before decoding: a frame may reuse frame 0's).
fn box_values(bytes: &[u8], e: &Entry) -> std::result::Result<Vec<f64>, String> {
    if e.n.checked_mul(u64::from(e.m)) != Some(6) {
        return Err(format!("has {}×{} values, expected 6 (Lx Ly Lz xy xz yz)", e.n, e.m));
    }
    floats(bytes, e)
}

/// A per-particle N×`columns` float chunk.
fn array(bytes: &[u8], e: &Entry, n: u32, columns: u32) -> std::result::Result<Vec<f64>, String> {
    if e.n != u64::from(n) || e.m != columns {
        return Err(format!("has {}×{} values, expected N×{columns} = {n}×{columns}", e.n, e.m));
    }
    floats(bytes, e)
}

/// The side of a square, untilted box `[Lx, Ly, Lz, xy, xz, yz]`.
fn square_side(b: &[f64]) -> std::result::Result<f64, String> {
    let &[lx, ly, _, xy, xz, yz] = b else {
        return Err(format!("{} values, expected 6 (Lx Ly Lz xy xz yz)", b.len()));
    };
    if !(lx.is_finite() && ly.is_finite() && lx > 0.0 && ly > 0.0) {
        return Err(format!("Lx = {lx}, Ly = {ly}: lengths must be finite and > 0"));
    }
    if [xy, xz, yz] != [0.0; 3] {
        return Err(format!("tilt factors (xy, xz, yz) = ({xy}, {xz}, {yz}): only untilted boxes are read"));
    }
    if !same_length(lx, ly) {
        return Err(format!("Lx = {lx}, Ly = {ly}: the box must be square (tolerance {BOX_TOLERANCE:e} relative)"));
    }
    Ok(lx)
}

/// θ = 2·atan2(q_z, q_w) of a quaternion (w, x, y, z) that rotates about z.
fn in_plane_angle([w, x, y, z]: [f64; 4]) -> std::result::Result<f64, String> {
    let norm = (w * w + x * x + y * y + z * z).sqrt();
    if !(norm.is_finite() && norm > 0.0) {
        return Err(format!("quaternion ({w}, {x}, {y}, {z}) is not a rotation"));
    }
    if x.abs().max(y.abs()) > PLANAR_TOLERANCE * norm {
        return Err(format!("quaternion ({w}, {x}, {y}, {z}) turns out of the plane (a 2D one has x = y = 0)"));
    }
    Ok(2.0 * z.atan2(w))
}
