//! The coboundary of an edge from the adjacency rows, and the walk for the apparent
//! pairs, with AVX2, for x86-64 processors that have it (detected at run time, so one
//! binary still runs on every x86-64).
//!
//! The scalar path merges the two rows one neighbour at a time; here eight neighbours of
//! one row are compared with eight of the other in one step (the second block in eight
//! lane rotations), the partner arc's rank carried along by the same rotations, the keys
//! of the common neighbours computed eight at a time and compacted through a table. The
//! coboundary also gets a 32-bit order key per triangle, which lets the sort rank eight
//! keys per compare. Both give exactly the scalar path's keys (a unit test compares them
//! on every edge of two graphs). The walk takes its steps eight at a time, the marks of
//! the eight neighbours loaded into one vector; it finds the scalar walk's partners (a
//! unit test compares them on four graphs).

use std::arch::x86_64::*;

use super::apparent::{clear_marks, mark_arcs};

/// Lanes of a step: a step loads eight entries from anywhere in a row (the lanes past the
/// row's end are masked), so a row needs that many readable entries past its end, which
/// the rows' padding gives.
const LANES: usize = 8;
const _: () = assert!(super::adjacency::ROW_PAD >= LANES);

/// Whether this processor has the instructions used here.
pub(super) fn available() -> bool {
    is_x86_feature_detected!("avx2") && is_x86_feature_detected!("popcnt")
}

/// For each 4-bit mask of kept 64-bit lanes, the 32-bit lane indices that move the kept
/// lanes to the front (for `vpermd`).
static KEEP_64: [[u32; 8]; 16] = keep_tables().0;

/// For each 4-bit mask of kept 32-bit lanes, the lane indices that move them to the front
/// (for `vpermilps`).
static KEEP_32: [[u32; 4]; 16] = keep_tables().1;

const fn keep_tables() -> ([[u32; 8]; 16], [[u32; 4]; 16]) {
    let (mut wide, mut narrow) = ([[0u32; 8]; 16], [[0u32; 4]; 16]);
    let mut mask = 0;
    while mask < 16 {
        let (mut kept, mut lane) = (0, 0);
        while lane < 4 {
            if mask >> lane & 1 == 1 {
                wide[mask][2 * kept] = 2 * lane as u32;
                wide[mask][2 * kept + 1] = 2 * lane as u32 + 1;
                narrow[mask][kept] = lane as u32;
                kept += 1;
            }
            lane += 1;
        }
        mask += 1;
    }
    (wide, narrow)
}

/// Appends to `keys` the keys of the triangles on edge `r` whose other ends are the
/// common neighbours of rows `a` and `b` (ranges of `nbr` and `rank`, each sorted by
/// neighbour, without repeats), in neighbour order, and sets `order` to their 32-bit
/// order keys (see [`sort_by_order`]). `nbr` and `rank` hold [`LANES`] entries past the
/// end of either row.
#[target_feature(enable = "avx2,popcnt")]
pub(super) fn cofacets(
    r: u32,
    nbr: &[u32],
    rank: &[u32],
    a: std::ops::Range<usize>,
    b: std::ops::Range<usize>,
    keys: &mut Vec<u64>,
    order: &mut Vec<u32>,
) {
    assert!(a.start <= a.end && b.start <= b.end);
    assert!(a.end.max(b.end) + LANES <= nbr.len().min(rank.len()), "rows need {LANES} entries of padding");
    // A step writes four keys at the count so far and four more at the count plus the
    // first half's matches, never past the final count plus four.
    let room = a.len().min(b.len()) + LANES;
    let base = keys.len();
    keys.reserve(room);
    order.clear();
    order.reserve(room);
    let (mut i, mut j, mut len) = (a.start, b.start, 0usize);
    let lanes = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    let edge = _mm256_set1_epi32(r as i32);
    // Lanes past a row's end get a value no neighbour has, different in the two rows.
    let (past_a, past_b) = (_mm256_set1_epi32(-2), _mm256_set1_epi32(-1));
    let (nbr_at, rank_at) = (nbr.as_ptr(), rank.as_ptr());
    let (keys_at, order_at) = (keys.as_mut_ptr(), order.as_mut_ptr());
    while i < a.end && j < b.end {
        // SAFETY: i < a.end and j < b.end, so the eight lanes read from i and from j end
        // within the padding asserted above.
        let (va, ra, vb, rb) = unsafe {
            (
                _mm256_loadu_si256(nbr_at.add(i).cast()),
                _mm256_loadu_si256(rank_at.add(i).cast()),
                _mm256_loadu_si256(nbr_at.add(j).cast()),
                _mm256_loadu_si256(rank_at.add(j).cast()),
            )
        };
        let in_a = _mm256_cmpgt_epi32(_mm256_set1_epi32((a.end - i).min(8) as i32), lanes);
        let in_b = _mm256_cmpgt_epi32(_mm256_set1_epi32((b.end - j).min(8) as i32), lanes);
        let va = _mm256_blendv_epi8(past_a, va, in_a);
        let vb = _mm256_blendv_epi8(past_b, vb, in_b);
        // Every lane of b meets every lane of a once: four rotations within each half,
        // of b and of b with its halves swapped; the partner's rank rides along.
        let (sb, srb) = (_mm256_permute2x128_si256(vb, vb, 1), _mm256_permute2x128_si256(rb, rb, 1));
        let (mut hit, mut partner) = (_mm256_setzero_si256(), _mm256_setzero_si256());
        macro_rules! meet {
            ($imm:literal) => {
                for (x, y) in [(vb, rb), (sb, srb)] {
                    let eq = _mm256_cmpeq_epi32(va, _mm256_shuffle_epi32(x, $imm));
                    hit = _mm256_or_si256(hit, eq);
                    partner = _mm256_or_si256(partner, _mm256_and_si256(eq, _mm256_shuffle_epi32(y, $imm)));
                }
            };
        }
        meet!(0b11_10_01_00);
        meet!(0b00_11_10_01);
        meet!(0b01_00_11_10);
        meet!(0b10_01_00_11);
        // The triangle's latest and middle ranks among r, ra and the partner's.
        let (lo, up) = (_mm256_min_epu32(ra, partner), _mm256_max_epu32(ra, partner));
        let hi = _mm256_max_epu32(edge, up);
        let mid = _mm256_max_epu32(_mm256_min_epu32(edge, up), lo);
        let ord = _mm256_blendv_epi8(hi, mid, _mm256_cmpeq_epi32(hi, edge));
        let kept = _mm256_movemask_ps(_mm256_castsi256_ps(hit)) as usize;
        for half in 0..2 {
            let (h, m, o) = if half == 0 {
                (_mm256_castsi256_si128(hi), _mm256_castsi256_si128(mid), _mm256_castsi256_si128(ord))
            } else {
                (_mm256_extracti128_si256(hi, 1), _mm256_extracti128_si256(mid, 1), _mm256_extracti128_si256(ord, 1))
            };
            let mask = kept >> (4 * half) & 15;
            let key = _mm256_or_si256(_mm256_slli_epi64(_mm256_cvtepu32_epi64(h), 32), _mm256_cvtepu32_epi64(m));
            // SAFETY: the tables have 16 rows of 8 and 4 lanes; `mask` < 16.
            let (wide, narrow) = unsafe {
                (_mm256_loadu_si256(KEEP_64[mask].as_ptr().cast()), _mm_loadu_si128(KEEP_32[mask].as_ptr().cast()))
            };
            let key = _mm256_permutevar8x32_epi32(key, wide);
            let o = _mm_castps_si128(_mm_permutevar_ps(_mm_castsi128_ps(o), narrow));
            // SAFETY: len + 4 <= the final count + 4 < room, reserved above.
            unsafe {
                _mm256_storeu_si256(keys_at.add(base + len).cast(), key);
                _mm_storeu_si128(order_at.add(len).cast(), o);
            }
            len += mask.count_ones() as usize;
        }
        let (last_a, last_b) = (nbr[(i + 8).min(a.end) - 1], nbr[(j + 8).min(b.end) - 1]);
        i += 8 * (last_a <= last_b) as usize;
        j += 8 * (last_b <= last_a) as usize;
    }
    // SAFETY: the first `len` entries from `base` (and of `order`) were written above,
    // within the reserved room.
    unsafe {
        keys.set_len(base + len);
        order.set_len(len);
    }
}

/// Sorts `keys`, the coboundary of edge r as [`cofacets`] wrote it, by their order keys
/// (`order[k]`: the middle rank of a triangle whose latest edge is r, else its latest
/// edge; distinct, and in the order of the keys, since a triangle other than r's lower
/// ones is fixed by its latest edge, and each rank is below 2^31). Each key's place is
/// the count of order keys below its own, eight counted per compare.
#[target_feature(enable = "avx2,popcnt")]
pub(super) fn sort_by_order(keys: &mut [u64], order: &mut Vec<u32>) {
    const MAX: usize = 64;
    let n = keys.len();
    debug_assert_eq!(order.len(), n);
    if n > MAX {
        keys.sort_unstable();
        return;
    }
    if n < 2 {
        return;
    }
    let blocks = n.div_ceil(8);
    order.resize(8 * blocks, i32::MAX as u32);
    let (mut places, mut sorted) = ([0u32; MAX], [0u64; MAX]);
    for (block, place) in order.chunks_exact(8).zip(places.chunks_exact_mut(8)) {
        // SAFETY: chunks of exactly eight u32.
        let mine = unsafe { _mm256_loadu_si256(block.as_ptr().cast()) };
        let mut below = _mm256_setzero_si256();
        for &o in &order[..n] {
            below = _mm256_sub_epi32(below, _mm256_cmpgt_epi32(mine, _mm256_set1_epi32(o as i32)));
        }
        // SAFETY: chunks of exactly eight u32.
        unsafe { _mm256_storeu_si256(place.as_mut_ptr().cast(), below) };
    }
    for (&key, &place) in keys.iter().zip(&places[..n]) {
        sorted[place as usize % MAX] = key;
    }
    keys.copy_from_slice(&sorted[..n]);
}

/// The walk for the apparent pairs (`super::apparent`) over every edge, its steps taken
/// eight at a time: the arcs' ranks split into a vector, the neighbours' marks loaded
/// into another (eight scalar loads, which beat a gather, microcoded on some processors),
/// the smallest maximum found across the lanes. A block of steps
/// may take arcs whose rank is past the point where the scalar walk stops (at or after the
/// best maximum so far, or r); their maxima are no smaller than that point, so the result
/// is the same. Sets `by_rank_best[r]` for every edge r and returns the number of apparent
/// pairs; `mark` (all NONE) is left as it was.
///
/// # Safety
///
/// The processor has AVX2, and every neighbour in `packed`, its padding included, is
/// below `mark.len()`.
#[target_feature(enable = "avx2")]
pub(super) unsafe fn apparent_walk(
    packed: &[u64],
    start: &[u32],
    nbr: &[u32],
    arank: &[u32],
    fwd: &[u32],
    mark: &mut [u32],
    by_rank_best: &mut [u32],
) -> usize {
    const _: () = assert!(super::apparent::WALK_STEPS == LANES);
    // The arcs' order in the lanes after the split below.
    let lane_arc = _mm256_setr_epi32(0, 1, 4, 5, 2, 3, 6, 7);
    let sign = _mm256_set1_epi32(i32::MIN);
    // The smallest max(rank px, rank qx) over the eight arcs from `at` (of which `left`
    // are the row's) with both ranks below r; NONE if none.
    let block = |at: usize, left: usize, r: u32, mark: &[u32]| -> u32 {
        let arcs = &packed[at..at + LANES];
        debug_assert!(arcs.iter().all(|&arc| ((arc >> 32) as usize) < mark.len()));
        // SAFETY: `arcs` holds eight entries; each neighbour indexes `mark` (the caller's
        // promise).
        let (lo, hi, rq) = unsafe {
            let (lo, hi) = (_mm256_loadu_ps(arcs.as_ptr().cast()), _mm256_loadu_ps(arcs.as_ptr().add(4).cast()));
            let m = |k: usize| *mark.get_unchecked((arcs[k] >> 32) as usize) as i32;
            (lo, hi, _mm256_setr_epi32(m(0), m(1), m(4), m(5), m(2), m(3), m(6), m(7)))
        };
        let rp = _mm256_castps_si256(_mm256_shuffle_ps(lo, hi, 0b10_00_10_00));
        // Unsigned "below r" as a signed compare with the sign bits flipped.
        let limit = _mm256_xor_si256(_mm256_set1_epi32(r as i32), sign);
        let below = |v| _mm256_cmpgt_epi32(limit, _mm256_xor_si256(v, sign));
        let inside = _mm256_cmpgt_epi32(_mm256_set1_epi32(left.min(LANES) as i32), lane_arc);
        let apex = _mm256_and_si256(_mm256_and_si256(below(rp), below(rq)), inside);
        // All ones (NONE) where there is no apex.
        let v = _mm256_or_si256(_mm256_max_epu32(rp, rq), _mm256_cmpeq_epi32(apex, _mm256_setzero_si256()));
        let v = _mm256_min_epu32(v, _mm256_permute2x128_si256(v, v, 1));
        let v = _mm256_min_epu32(v, _mm256_shuffle_epi32(v, 0b01_00_11_10));
        let v = _mm256_min_epu32(v, _mm256_shuffle_epi32(v, 0b10_11_00_01));
        _mm256_cvtsi256_si32(v) as u32
    };
    // The frame of this loop repeats the scalar walk's, which ran slower in a function
    // shared with this one.
    let mut apparent_pairs = 0;
    for q in 0..start.len() - 1 {
        let (sq, eq) = (start[q] as usize, start[q + 1] as usize);
        mark_arcs(mark, &packed[sq..eq]);
        for a in sq..fwd[q] as usize {
            let (p, r) = (nbr[a] as usize, arank[a]);
            let (row, len) = (start[p] as usize, (start[p + 1] - start[p]) as usize);
            let (mut best, mut k) = (super::NONE, 0usize);
            loop {
                best = best.min(block(row + k, len - k, r, mark));
                k += LANES;
                if len <= k || packed[row + k - 1] as u32 >= r.min(best) {
                    break;
                }
            }
            by_rank_best[r as usize] = best;
            apparent_pairs += (best != super::NONE) as usize;
        }
        clear_marks(mark, &packed[sq..eq]);
    }
    apparent_pairs
}
