//! Coboundary columns: triangle keys, short sorts, and the working column of the
//! reduction over keys with its merges mod 2 and its radix heap.
//!
//! A triangle's key is its latest edge's rank in the high half and its second-latest
//! edge's in the low half, so keys sort in filtration order. The working column is two
//! sorted lists whose sum mod 2 it is ([`WorkColumn`]): an added column is merged into
//! the short list of recent additions only, and that list into the bulk once it is more
//! than 1/[`RECENT_RATIO`] of it, so most additions do not pass over the whole column. A
//! merge is branch-free from both ends at once (two independent chains of compares), or
//! gallops through the longer list when it is at least [`GALLOP_RATIO`] times the other.
//! A column that grows past the heap switch (`reduce::HEAP_SWITCH_LEN`) is finished with a
//! [`RadixHeap`] (Ahuja, Mehlhorn, Orlin & Tarjan 1990), where an addition costs the added
//! column's length rather than the working column's.

use std::mem::MaybeUninit;

/// The recent additions of a working column are merged into its bulk once they are more
/// than this fraction of it (see [`WorkColumn`]); 2 and 4 did best, 8 and 16 less well.
const RECENT_RATIO: usize = 4;

/// A merge of a column at least this many times longer than the other finds the short
/// one's keys by galloping and copies the long one's runs between them.
const GALLOP_RATIO: usize = 8;

/// Triangle key: latest edge rank in the high half, second-latest in the low half.
#[inline]
pub(super) fn key(hi: u32, mid: u32) -> u64 {
    ((hi as u64) << 32) | mid as u64
}

/// The largest and the middle of three distinct ranks.
#[inline]
pub(super) fn max_mid(a: u32, b: u32, c: u32) -> (u32, u32) {
    let hi = a.max(b).max(c);
    let mid = a.min(b).max(a.max(b).min(c));
    (hi, mid)
}

/// Sorts items whose keys are distinct. Up to 32 of them (a coboundary of the benchmark
/// graphs has 16 keys on average) each is written at its rank, the count of keys below
/// its own: no comparison decides a jump, where an insertion sort mispredicts about once
/// an item. Fewer than two return at once (the bit-row pass sorts one kept triangle per
/// component of an edge's apices, most often just one).
pub(super) fn sort_distinct<T: Copy, K: Ord + Copy>(v: &mut [T], key: impl Fn(T) -> K) {
    const MAX: usize = 32;
    if v.len() > MAX {
        v.sort_unstable_by_key(|&t| key(t));
        return;
    }
    let &[first, _, ..] = &*v else { return };
    let mut out = [first; MAX];
    for &t in v.iter() {
        let k = key(t);
        let rank = v.iter().map(|&u| (key(u) < k) as usize).sum::<usize>();
        out[rank % MAX] = t;
    }
    v.copy_from_slice(&out[..v.len()]);
}

/// The working column of a reduction as two sorted lists whose sum mod 2 is the column:
/// the bulk, and the sum of the columns added since the bulk was last rebuilt. An added
/// column (a few to a few dozen keys) is merged into the short list only, and that list
/// into the bulk once it holds more than 1/[`RECENT_RATIO`] of the bulk's length, so an
/// addition no longer costs a pass over the whole working column. Both lists are read
/// from a moving head: the column's first key is the smaller head, equal heads cancelling.
#[derive(Debug, Default)]
pub(super) struct WorkColumn {
    /// The bulk of the column, sorted, read from `head`.
    bulk: Vec<u64>,
    /// The bulk's first key still in the column.
    head: usize,
    /// The sum of the recent additions, sorted, read from `recent_head`.
    recent: Vec<u64>,
    /// The recent list's first key still in the column.
    recent_head: usize,
    /// The merges' output buffer, swapped with the list it replaces.
    spare: Vec<u64>,
}

impl WorkColumn {
    /// Empties the column and returns the bulk, to be filled with a sorted column.
    #[inline]
    pub(super) fn start(&mut self) -> &mut Vec<u64> {
        self.head = 0;
        self.recent.clear();
        self.recent_head = 0;
        self.bulk.clear();
        &mut self.bulk
    }

    /// Number of keys held (pairs not yet cancelled counted twice).
    #[inline]
    pub(super) fn len(&self) -> usize {
        self.bulk.len() - self.head + self.recent.len() - self.recent_head
    }

    /// The column's first key, cancelling equal heads.
    #[inline]
    pub(super) fn first(&mut self) -> Option<u64> {
        loop {
            match (self.bulk.get(self.head), self.recent.get(self.recent_head)) {
                (Some(&x), Some(&y)) if x == y => {
                    self.head += 1;
                    self.recent_head += 1;
                }
                (Some(&x), Some(&y)) => return Some(x.min(y)),
                (Some(&x), None) => return Some(x),
                (None, Some(&y)) => return Some(y),
                (None, None) => return None,
            }
        }
    }

    /// The first key of this column plus `added` (which starts with this column's first
    /// key), looking at most 8 keys deep: the next pivot, for a prefetch.
    #[inline]
    pub(super) fn next_pivot(&self, added: &[u64]) -> u64 {
        let (b, r) = (&self.bulk[self.head..], &self.recent[self.recent_head..]);
        let at = |v: &[u64], i: usize| v.get(i).copied().unwrap_or(u64::MAX);
        let (mut i, mut j, mut k) = (0, 0, 0);
        for _ in 0..8 {
            let (x, y, z) = (at(b, i), at(r, j), at(added, k));
            let m = x.min(y).min(z);
            let (ex, ey, ez) = (x == m, y == m, z == m);
            i += ex as usize;
            j += ey as usize;
            k += ez as usize;
            if (ex as usize + ey as usize + ez as usize) & 1 == 1 || m == u64::MAX {
                return m;
            }
        }
        at(b, i).min(at(r, j)).min(at(added, k))
    }

    /// Adds (mod 2) a sorted column that starts with this column's first key, which
    /// cancels.
    #[inline]
    pub(super) fn add(&mut self, added: &[u64]) {
        let t = added[0];
        if self.bulk.get(self.head) == Some(&t) {
            self.head += 1;
        } else {
            self.recent_head += 1;
        }
        merge_mod2(&self.recent[self.recent_head..], &added[1..], &mut self.spare);
        std::mem::swap(&mut self.recent, &mut self.spare);
        self.recent_head = 0;
        if self.recent.len() * RECENT_RATIO > self.bulk.len() - self.head {
            merge_mod2(&self.bulk[self.head..], &self.recent, &mut self.spare);
            std::mem::swap(&mut self.bulk, &mut self.spare);
            self.head = 0;
            self.recent.clear();
        }
    }

    /// The column as one sorted list, pairs cancelled.
    #[inline]
    pub(super) fn finish(&mut self) -> &mut Vec<u64> {
        if self.head > 0 || self.recent_head < self.recent.len() {
            merge_mod2(&self.bulk[self.head..], &self.recent[self.recent_head..], &mut self.spare);
            std::mem::swap(&mut self.bulk, &mut self.spare);
            self.head = 0;
            self.recent.clear();
            self.recent_head = 0;
        }
        &mut self.bulk
    }
}

/// A radix heap of triangle keys (Ahuja, Mehlhorn, Orlin & Tarjan 1990). It relies on the
/// keys being monotone, which the reduction guarantees: every key pushed is at least the
/// last pivot popped (an added column starts at that pivot). Bucket b holds the keys whose
/// highest bit differing from `last` is bit b − 1, so bucket 0 holds the copies of `last`
/// and the mod-2 cancellation is the parity of its length. A push is O(1); a pop moves the
/// keys of one bucket into lower ones.
#[derive(Debug, Default)]
pub(super) struct RadixHeap {
    /// The last key popped (or the floor set by `reset`).
    last: u64,
    /// The 65 buckets.
    buckets: Vec<Vec<u64>>,
}

impl RadixHeap {
    /// Empties the heap for keys of at least `floor`.
    pub(super) fn reset(&mut self, floor: u64) {
        if self.buckets.is_empty() {
            self.buckets.resize_with(65, Vec::new);
        }
        for b in &mut self.buckets {
            b.clear();
        }
        self.last = floor;
    }

    #[inline]
    fn bucket(&self, x: u64) -> usize {
        (64 - (x ^ self.last).leading_zeros()) as usize
    }

    /// Adds a key, at least the last one popped.
    #[inline]
    pub(super) fn push(&mut self, x: u64) {
        debug_assert!(x >= self.last, "radix heap keys must not decrease");
        let b = self.bucket(x);
        self.buckets[b].push(x);
    }

    /// Removes the smallest key that occurs an odd number of times, with all its copies
    /// and every smaller key (those occur an even number of times), and returns it.
    #[inline]
    pub(super) fn pop_odd(&mut self) -> Option<u64> {
        loop {
            if self.buckets[0].is_empty() {
                let i = (1..self.buckets.len()).find(|&i| !self.buckets[i].is_empty())?;
                let mut keys = std::mem::take(&mut self.buckets[i]);
                self.last = keys.iter().copied().min().expect("bucket is not empty");
                // All of them share `last`'s bits from b − 1 up: they land below i.
                for &x in &keys {
                    let b = self.bucket(x);
                    self.buckets[b].push(x);
                }
                keys.clear();
                self.buckets[i] = keys;
            }
            let copies = self.buckets[0].len();
            self.buckets[0].clear();
            if copies % 2 == 1 {
                return Some(self.last);
            }
        }
    }

    /// Appends every remaining key that occurs an odd number of times to `out`, sorted,
    /// and empties the heap.
    pub(super) fn drain_mod2(&mut self, out: &mut Vec<u64>) {
        let from = out.len();
        for b in &mut self.buckets {
            out.append(b);
        }
        out[from..].sort_unstable();
        let mut k = from;
        let mut i = from;
        while i < out.len() {
            if i + 1 < out.len() && out[i] == out[i + 1] {
                i += 2;
            } else {
                out[k] = out[i];
                k += 1;
                i += 1;
            }
        }
        out.truncate(k);
    }
}

/// `out` = the sorted keys in exactly one of the sorted, duplicate-free `a` and `b` (their
/// sum mod 2). Branch-free: the smaller head is written every step, and kept unless the
/// heads were equal; from both ends at once while both inputs last.
fn merge_mod2(a: &[u64], b: &[u64], out: &mut Vec<u64>) {
    out.clear();
    let (long, short) = if a.len() >= b.len() { (a, b) } else { (b, a) };
    if long.len() >= GALLOP_RATIO * short.len() {
        // Each short key's place found by galloping, the runs between copied whole.
        let mut i = 0;
        for &y in short {
            let mut step = 1;
            while i + step < long.len() && long[i + step] < y {
                step *= 2;
            }
            let lo = i + step / 2;
            let hi = (i + step).min(long.len());
            let k = lo + long[lo..hi].partition_point(|&x| x < y);
            out.extend_from_slice(&long[i..k]);
            if k < long.len() && long[k] == y {
                i = k + 1;
            } else {
                out.push(y);
                i = k;
            }
        }
        out.extend_from_slice(&long[i..]);
        return;
    }
    // Into the buffer's spare capacity, not zero-filled first.
    let total = a.len() + b.len();
    out.reserve(total);
    let kept = merge_both_ends(a, b, &mut out.spare_capacity_mut()[..total]);
    // SAFETY: `merge_both_ends` has written the first `kept` items.
    unsafe { out.set_len(kept) };
}

/// The merge of [`merge_mod2`] into `out` (of the inputs' total length, uninitialised);
/// returns the number of keys kept, at the front, all of them written. From both ends at
/// once: the smallest remaining key goes to the front, the largest to the back, two
/// independent chains of loads and compares instead of one (each step of a branch-free
/// merge waits for the previous one's compare). While both inputs have two keys left the
/// two ends cannot take the same key, and the output written at either end is at most
/// what was read there, so the ends cannot meet. On a slice: written through the `&mut
/// Vec`, every step reloaded the vector's address and length. The two-ended loop indexes
/// without bounds checks: the six checks of a step and the lengths they compare with,
/// spilled to the stack, were much of the loop.
fn merge_both_ends(a: &[u64], b: &[u64], out: &mut [MaybeUninit<u64>]) -> usize {
    let total = out.len();
    let (mut i, mut j, mut k) = (0, 0, 0);
    let (mut ia, mut jb, mut kb) = (a.len(), b.len(), total);
    assert_eq!(out.len(), a.len() + b.len(), "the output holds both inputs");
    while i + 2 <= ia && j + 2 <= jb {
        // SAFETY: i + 2 <= ia <= a.len() and j + 2 <= jb <= b.len(), so i, ia − 1, j and
        // jb − 1 are in bounds. The front has written at most what it read (k <= i + j)
        // and so has the back (total − kb <= (a.len() − ia) + (b.len() − jb)); with total
        // = a.len() + b.len() (asserted), kb >= ia + jb > i + j >= k, so k and kb − 1 lie
        // in 0..total.
        let (x, y) = unsafe { (*a.get_unchecked(i), *b.get_unchecked(j)) };
        unsafe { *out.get_unchecked_mut(k) = MaybeUninit::new(x.min(y)) };
        k += (x != y) as usize;
        i += (x <= y) as usize;
        j += (y <= x) as usize;
        let (x, y) = unsafe { (*a.get_unchecked(ia - 1), *b.get_unchecked(jb - 1)) };
        unsafe { *out.get_unchecked_mut(kb - 1) = MaybeUninit::new(x.max(y)) };
        kb -= (x != y) as usize;
        ia -= (x >= y) as usize;
        jb -= (y >= x) as usize;
    }
    // The middle, then the back part moved down behind it.
    while i < ia && j < jb {
        let (x, y) = (a[i], b[j]);
        out[k] = MaybeUninit::new(x.min(y));
        k += (x != y) as usize;
        i += (x <= y) as usize;
        j += (y <= x) as usize;
    }
    for rest in [&a[i..ia], &b[j..jb]] {
        out[k..k + rest.len()].write_copy_of_slice(rest);
        k += rest.len();
    }
    out.copy_within(kb..total, k);
    k + total - kb
}

#[cfg(test)]
mod tests {
    use super::*;
    use shared::rng::SplitMix64;

    #[test]
    fn max_mid_of_every_order() {
        for (a, b, c) in [(1, 2, 3), (1, 3, 2), (2, 1, 3), (2, 3, 1), (3, 1, 2), (3, 2, 1)] {
            assert_eq!(max_mid(a, b, c), (3, 2));
        }
    }

    #[test]
    fn sort_distinct_orders_every_length_on_both_sides_of_the_rank_sort() {
        let mut rng = SplitMix64::new(11);
        for len in 0..=70 {
            // Keys close together (at most one gap) and far apart.
            for bound in [len as u64 + 1, 1 << 40] {
                let mut keys: Vec<u64> = Vec::new();
                while keys.len() < len {
                    let k = rng.below(bound);
                    if !keys.contains(&k) {
                        keys.push(k);
                    }
                }
                let mut expected = keys.clone();
                expected.sort_unstable();
                sort_distinct(&mut keys, |k| k);
                assert_eq!(keys, expected, "{len} keys below {bound}");
                // Items carried along with their key.
                let mut items: Vec<(u64, usize)> = expected.iter().rev().map(|&k| (k, k as usize % 7)).collect();
                sort_distinct(&mut items, |t| t.0);
                assert!(items.iter().map(|t| t.0).eq(expected.iter().copied()));
                assert!(items.iter().all(|t| t.1 == t.0 as usize % 7));
            }
        }
    }

    #[test]
    fn merge_mod2_drops_common_keys() {
        let mut out = Vec::new();
        merge_mod2(&[1, 3, 4, 8], &[2, 3, 8, 9, 10], &mut out);
        assert_eq!(out, vec![1, 2, 4, 9, 10]);
        merge_mod2(&[], &[5], &mut out);
        assert_eq!(out, vec![5]);
        merge_mod2(&[5, 6], &[5, 6], &mut out);
        assert!(out.is_empty());
        // Long against short (the galloping path) and alike (the merge from both ends),
        // against a set's symmetric difference.
        let mut rng = SplitMix64::new(5);
        let mut sizes = vec![(500, 3), (3, 500), (200, 25), (64, 1), (1000, 0), (40, 40)];
        // Every pair of short lengths, and lengths on both sides of the galloping ratio,
        // from a small range (many common keys) and a large one (few).
        sizes.extend((0..12).flat_map(|x| (0..12).map(move |y| (x, y))));
        sizes.extend([(56, 7), (57, 7), (63, 8), (100, 13), (13, 100), (300, 290)]);
        for (la, lb) in sizes {
            for range in [2000, (la + lb).max(1) as u64] {
                let mut set = |len: usize| {
                    let mut v: Vec<u64> = (0..len).map(|_| rng.below(range)).collect();
                    v.sort_unstable();
                    v.dedup();
                    v
                };
                let (a, b) = (set(la), set(lb));
                let (sa, sb): (std::collections::BTreeSet<u64>, std::collections::BTreeSet<u64>) =
                    (a.iter().copied().collect(), b.iter().copied().collect());
                let expected: Vec<u64> = sa.symmetric_difference(&sb).copied().collect();
                merge_mod2(&a, &b, &mut out);
                assert_eq!(out, expected, "lengths {la}, {lb}, keys below {range}");
            }
        }
    }

    #[test]
    fn work_column_adds_mod_2_like_a_set() {
        // Columns of many lengths, each reduced by additions that start at its first key
        // (as in a reduction); the first key is checked against a set after every step and
        // the whole column at the end: short additions stay in the recent list, long ones
        // make it flush into the bulk, and keys common to both lists cancel at the heads
        // and in the final merge. The next-pivot hint is checked against the set too.
        let mut rng = SplitMix64::new(11);
        let mut w = WorkColumn::default();
        let mut hints = [0usize; 2];
        for (len, range) in [(0, 10), (1, 10), (5, 40), (60, 200), (300, 400), (2000, 100_000)] {
            let mut v: Vec<u64> = (0..len).map(|_| rng.below(range)).collect();
            v.sort_unstable();
            v.dedup();
            let mut set: std::collections::BTreeSet<u64> = v.iter().copied().collect();
            w.start().extend_from_slice(&v);
            for step in 0..200 {
                assert_eq!(w.first(), set.first().copied(), "length {len}, step {step}");
                let Some(t) = w.first() else { break };
                let extra = [0, 1, 3, 12, 80][step % 5];
                let mut added: Vec<u64> = (0..extra).map(|_| t + 1 + rng.below(range)).collect();
                added.push(t);
                added.sort_unstable();
                added.dedup();
                // The prefetch hint: never past the true next pivot, and that pivot
                // unless more than 7 pairs cancel before it.
                let hint = w.next_pivot(&added);
                w.add(&added);
                for &x in &added {
                    if !set.remove(&x) {
                        set.insert(x);
                    }
                }
                let next = set.first().copied().unwrap_or(u64::MAX);
                assert!(hint <= next, "length {len}, step {step}");
                hints[(hint == next) as usize] += 1;
            }
            let expected: Vec<u64> = set.into_iter().collect();
            assert_eq!(*w.finish(), expected, "length {len}");
        }
        // (Here 800 of 801 hints are exact.)
        assert!(hints[0] * 100 <= hints[0] + hints[1], "exact hints {} of {}", hints[1], hints[0] + hints[1]);
    }

    #[test]
    fn radix_heap_pops_odd_keys_in_order_and_drains_mod_2() {
        let mut h = RadixHeap::default();
        h.reset(3);
        for x in [5u64, 3, 3, 3, 7, 5, 1 << 40, 9, 9, 9] {
            h.push(x);
        }
        assert_eq!(h.pop_odd(), Some(3));
        assert_eq!(h.pop_odd(), Some(7));
        h.push(8);
        h.push(1 << 40);
        let mut out = vec![1];
        h.drain_mod2(&mut out);
        assert_eq!(out, vec![1, 8, 9]);
        assert_eq!(h.pop_odd(), None);
    }
}
