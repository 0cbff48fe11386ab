//! Step 1: validate the graph and sort its edges into filtration order.
//!
//! An edge's *rank* is its position in that order: weight largest first, equal weights by
//! edge id. The sort is a stable least-significant-digit radix sort of 8-byte items (the
//! weight in 32-bit fixed point, negated, and the edge id), then a sort of each run of
//! items equal on the sorted bits by the whole weight and the id. The fixed-point key
//! resolves weights in [0, 1] much more finely than a float's high 32 bits (20 bits of
//! mantissa), so such runs are few and short. The weights are sorted before they are
//! checked (any bit pattern sorts), so that the check can write each edge straight to its
//! rank; larger graphs pack the checked edges into 16-byte records and gather them into
//! rank order instead.

use super::GraphRef;
use super::Simplex;
use super::memory::{make_room, prefetch};
use crate::error::{Error, Result};

/// Below this many edges the sort makes two passes of 12-bit digits on the top 24 bits of
/// its coarse key instead of three of 11 bits on all 32: one pass fewer, and the runs of
/// equal top bits left to the final sort stay short at these sizes.
const SORT_TOP_MAX: usize = 1 << 19;

/// Below this many edges each edge is written to its rank as it is checked (the ranks'
/// inverse is in cache); larger graphs gather the packed edges in rank order instead, as
/// their random writes cost more than the gather's random reads, which are prefetched.
const SCATTER_MAX_EDGES: usize = 1 << 18;

/// The edges in rank order: the sort's result, read by every later step.
#[derive(Debug, Default)]
pub(super) struct RankedEdges {
    /// Input edge id (row) of the edge of each rank.
    pub(super) id: Vec<u32>,
    /// Ends of the edge of each rank, input node ids, the smaller first.
    pub(super) ends: Vec<[u32; 2]>,
    /// Weight of the edge of each rank (−0 stored as +0).
    pub(super) weight: Vec<f64>,
}

/// The sort's scratch.
#[derive(Debug, Default)]
pub(super) struct SortScratch {
    /// The items `coarse key << 32 | edge id`, in rank order once sorted.
    items: Vec<u64>,
    /// The radix sort's second buffer.
    spare: Vec<u64>,
    /// The digit counts of every pass.
    counts: Vec<u32>,
    /// The rank of each edge id (graphs below [`SCATTER_MAX_EDGES`]).
    rank_of: Vec<u32>,
    /// Each edge's ends and weight, checked, by edge id: the records gathered into rank
    /// order (graphs from [`SCATTER_MAX_EDGES`] on).
    checked: Vec<([u32; 2], f64)>,
}

impl RankedEdges {
    /// Number of edges.
    pub(super) fn len(&self) -> usize {
        self.ends.len()
    }

    /// Validates the graph and sorts the edges into ranks (ends and weights in rank order).
    pub(super) fn load(&mut self, g: GraphRef<'_>, scratch: &mut SortScratch) -> Result<()> {
        let m = g.w.len();
        if g.i.len() != m || g.j.len() != m {
            return Err(Error::LengthMismatch { i: g.i.len(), j: g.j.len(), w: m });
        }
        if g.nodes == 0 {
            return Err(Error::NoNodes);
        }
        // Ranks and node ids are u32 with u32::MAX reserved; triangle keys pack two ranks.
        let limit = (u32::MAX - 1) as usize;
        if g.nodes > limit {
            return Err(Error::TooLarge { what: "nodes", value: g.nodes, limit });
        }
        if m > limit / 2 {
            return Err(Error::TooLarge { what: "edges", value: m, limit: limit / 2 });
        }
        // Largest weight first: the key is the negated bit pattern (`+ 0.0` turns −0.0
        // into +0.0, so the pattern is monotone in the value); ties in id order. The coarse
        // key is the weight in 32-bit fixed point (negated).
        let fixed = |k: usize| !(fixed_point(g.w[k]));
        sort_ids(m, fixed, |k| !(g.w[k] + 0.0).to_bits(), scratch);
        // One edge checked: its ends (smaller id first) and weight.
        let check = |k: usize| -> Result<([u32; 2], f64)> {
            let (a, b) = (g.i[k], g.j[k]);
            for node in [a, b] {
                if node as usize >= g.nodes {
                    return Err(Error::NodeOutOfRange { edge: k, node: node as u64, nodes: g.nodes });
                }
            }
            if a == b {
                return Err(Error::SelfLoop { edge: k, node: a });
            }
            let w = g.w[k];
            if !w.is_finite() {
                return Err(Error::BadWeight { edge: k, value: w, limit: "is not finite" });
            }
            if !(0.0..=1.0).contains(&w) {
                return Err(Error::BadWeight { edge: k, value: w, limit: "is outside the filtration range [0, 1]" });
            }
            Ok(([a.min(b), a.max(b)], w + 0.0))
        };
        if m < SCATTER_MAX_EDGES {
            // Each edge written to its rank as it is checked, the ranks in cache.
            let rank_of = make_room(&mut scratch.rank_of, m);
            rank_of.resize(m, 0);
            let rank_of = &mut rank_of[..];
            for (s, &x) in scratch.items.iter().enumerate() {
                rank_of[x as u32 as usize] = s as u32;
            }
            make_room(&mut self.id, m).resize(m, 0);
            make_room(&mut self.ends, m).resize(m, [0, 0]);
            make_room(&mut self.weight, m).resize(m, 0.0);
            let (rank_edge, ends, wr) = (&mut self.id[..], &mut self.ends[..], &mut self.weight[..]);
            for k in 0..m {
                let (e, w) = check(k)?;
                let r = rank_of[k] as usize;
                rank_edge[r] = k as u32;
                ends[r] = e;
                wr[r] = w;
            }
            return Ok(());
        }
        // Locals, not the fields: a push through a `&mut Vec` reloads the vector every step.
        let mut input = std::mem::take(&mut scratch.checked);
        make_room(&mut input, m);
        for k in 0..m {
            match check(k) {
                Ok(x) => input.push(x),
                Err(e) => {
                    scratch.checked = input;
                    return Err(e);
                }
            }
        }
        let (mut rank_edge, mut ends, mut wr) =
            (std::mem::take(&mut self.id), std::mem::take(&mut self.ends), std::mem::take(&mut self.weight));
        make_room(&mut rank_edge, m);
        make_room(&mut ends, m);
        make_room(&mut wr, m);
        // A gather in random order, from the edges packed while they were checked (one
        // cache line per edge instead of one per input column), each fetched 16 edges
        // ahead.
        let sorted = &scratch.items;
        for (s, &x) in sorted.iter().enumerate() {
            if let Some(&y) = sorted.get(s + 16) {
                prefetch(&input[y as u32 as usize]);
            }
            let k = x as u32 as usize;
            let (e, w) = input[k];
            rank_edge.push(k as u32);
            ends.push(e);
            wr.push(w);
        }
        (scratch.checked, self.id, self.ends, self.weight) = (input, rank_edge, ends, wr);
        Ok(())
    }

    /// The triangle with key `t` (latest and middle rank, see `column::key`), by its node
    /// ids.
    #[inline]
    pub(super) fn triangle(&self, t: u64) -> Simplex {
        let [a, b] = self.ends[(t >> 32) as usize];
        let [c, e] = self.ends[(t as u32) as usize];
        let x = if c != a && c != b { c } else { e };
        let mut v = [a, b, x];
        v.sort_unstable();
        Simplex::Triangle(v)
    }
}

/// Sorts the ids `0..len` into `scratch.items` (as `coarse << 32 | id`) by `key(id)`,
/// equal keys in id order, given a coarse 32-bit key that never decreases as the key grows
/// (`key(a) < key(b)` implies `coarse(a) <= coarse(b)`). A least-significant-digit radix
/// sort of 8-byte items (four 8-bit digits below 65,536 items, two 12-bit digits on the
/// top 24 bits below [`SORT_TOP_MAX`], three 11-bit digits above; digits on which all
/// items agree are skipped), then a sort of each run of items equal on the sorted bits by
/// the whole key. With a coarse key that resolves the values finely the runs are few and
/// short, and the sort costs two to four passes instead of the five or six of a full
/// 64-bit radix sort.
fn sort_ids(len: usize, coarse: impl Fn(usize) -> u32, key: impl Fn(usize) -> u64, scratch: &mut SortScratch) {
    // Digit width and count as constants, so that the counting loop is unrolled.
    if len < 1 << 16 {
        radix_ids::<8, 4>(len, coarse, key, scratch);
    } else if len < SORT_TOP_MAX {
        radix_ids::<12, 2>(len, coarse, key, scratch);
    } else {
        radix_ids::<11, 3>(len, coarse, key, scratch);
    }
}

/// [`sort_ids`] with `PASSES` digits of `BITS` bits, the lowest `32 − BITS · PASSES`
/// bits of the coarse key (if any) left to the sort of the runs.
fn radix_ids<const BITS: usize, const PASSES: usize>(
    len: usize,
    coarse: impl Fn(usize) -> u32,
    key: impl Fn(usize) -> u64,
    scratch: &mut SortScratch,
) {
    let SortScratch { items: out, spare: tmp, counts, .. } = scratch;
    let buckets = 1usize << BITS;
    let low = 32usize.saturating_sub(BITS * PASSES);
    let digit = |x: u64, p: usize| ((x >> 32) >> (low + p * BITS)) as usize & (buckets - 1);
    counts.clear();
    counts.resize(buckets * PASSES, 0);
    // Slices in the loops: written through a `&mut Vec`, every step reloads its address.
    let counts = &mut counts[..];
    // The items and the counts of every digit in one pass.
    make_room(out, len).resize(len, 0);
    for (id, o) in out.iter_mut().enumerate() {
        let x = (coarse(id) as u64) << 32 | id as u64;
        *o = x;
        for p in 0..PASSES {
            counts[p * buckets + digit(x, p)] += 1;
        }
    }
    make_room(tmp, len).resize(len, 0);
    for p in 0..PASSES {
        let c = &mut counts[p * buckets..(p + 1) * buckets];
        if c.iter().any(|&x| x as usize == len) {
            continue;
        }
        let mut sum = 0;
        for x in c.iter_mut() {
            let k = *x;
            *x = sum;
            sum += k;
        }
        let to = &mut tmp[..];
        for &x in out.iter() {
            let d = digit(x, p);
            to[c[d] as usize] = x;
            c[d] += 1;
        }
        std::mem::swap(out, tmp);
    }
    // Runs of items equal on the sorted bits (in id order, the passes being stable): order
    // by the whole key, then id. Runs are rare, so the scan tests each neighbour pair and
    // only a pair found equal looks further.
    let sorted = |x: u64| x >> 32 >> low;
    let mut i = 1;
    while i < out.len() {
        if sorted(out[i]) != sorted(out[i - 1]) {
            i += 1;
            continue;
        }
        let (from, hi) = (i - 1, sorted(out[i]));
        let mut j = i + 1;
        while j < out.len() && sorted(out[j]) == hi {
            j += 1;
        }
        out[from..j].sort_unstable_by_key(|&x| (key(x as u32 as usize), x as u32));
        i = j + 1;
    }
}

/// A weight in [0, 1] as 32-bit fixed point, rounded down (1 maps to the largest value):
/// never decreasing in the weight.
fn fixed_point(w: f64) -> u32 {
    // Through i64 (one conversion instruction on x86-64, against a longer sequence for
    // u64); the clamp gives what the u64 route gave for every input, NaN included (0).
    ((w * 4_294_967_296.0) as i64).clamp(0, u32::MAX as i64) as u32
}

#[cfg(test)]
mod tests {
    use super::*;
    use shared::rng::SplitMix64;

    #[test]
    fn sort_ids_is_stable_and_sorts_by_key() {
        let mut rng = SplitMix64::new(3);
        // Lengths for every digit width: 8 bits, 12 bits (top 24), 11 bits.
        for len in [0, 1, 5, 300, 70_000, 600_000] {
            // Few distinct keys at every bit position; long runs of equal high halves with
            // random low halves; negated weight bits with the coarse key of `load`, for
            // weights with many ties and for weights closer than the fixed point resolves.
            for family in 0..4 {
                let mut key = || match family {
                    0 => rng.below(50) << (rng.below(4) * 16),
                    1 => (rng.below(8) << 32) | rng.below(1 << 32),
                    2 => !((rng.below(1000) as f64 / 999.0 + 0.0).to_bits()),
                    _ => !((0.5 + rng.below(1 << 12) as f64 * 2f64.powi(-40) + 0.0).to_bits()),
                };
                let keys: Vec<u64> = (0..len).map(|_| key()).collect();
                let coarse = |k: usize| match family {
                    0 | 1 => (keys[k] >> 32) as u32,
                    _ => !fixed_point(f64::from_bits(!keys[k])),
                };
                let mut expected: Vec<(u64, u32)> = keys.iter().enumerate().map(|(k, &x)| (x, k as u32)).collect();
                expected.sort_unstable();
                let mut scratch = SortScratch::default();
                sort_ids(len, coarse, |k| keys[k], &mut scratch);
                let got: Vec<(u64, u32)> = scratch.items.iter().map(|&x| (keys[x as u32 as usize], x as u32)).collect();
                assert_eq!(got, expected, "length {len}, family {family}");
            }
        }
    }
}
