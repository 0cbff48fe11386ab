//! The output of a neighbour search: pairs i < j within the cutoff, with the
//! minimum-image displacement r_i − r_j and its square.
//!
//! A [`PairList`] keeps its buffers between searches: once it has held as many pairs as
//! a step produces, refilling it allocates nothing. It is stored as one or more
//! contiguous segments (one per parallel work chunk), concatenated in a fixed order, so
//! the sequence of pairs does not depend on the number of threads.

/// One neighbour pair: indices i < j, minimum-image r_i − r_j = (dx, dy), and r² = dx² + dy².
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pair {
    /// Lower particle index.
    pub i: u32,
    /// Higher particle index.
    pub j: u32,
    /// Minimum-image (r_i − r_j)·x̂.
    pub dx: f64,
    /// Minimum-image (r_i − r_j)·ŷ.
    pub dy: f64,
    /// dx² + dy² (computed in that order), strictly below the squared cutoff.
    pub r2: f64,
}

impl Pair {
    /// (i, j), the sort key.
    #[inline]
    pub fn key(&self) -> (u32, u32) {
        (self.i, self.j)
    }
}

/// A growable buffer whose length is tracked separately from its allocation, so that
/// refilling never zero-fills or frees memory.
#[derive(Debug, Clone, Default)]
pub(crate) struct Segment {
    buf: Vec<Pair>,
    len: usize,
}

impl Segment {
    #[inline]
    pub(crate) fn clear(&mut self) {
        self.len = 0;
    }

    /// Makes room for `extra` more pairs (geometric growth by 1.25: amortised O(1) per
    /// pair with less slack than doubling, which matters at 32 bytes a pair).
    #[inline]
    pub(crate) fn reserve(&mut self, extra: usize) {
        let need = self.len + extra;
        if need > self.buf.len() {
            let grow = need.max(self.buf.len() + self.buf.len() / 4).max(64);
            self.buf.resize(grow, Pair::default());
        }
    }

    /// Writes `p` at the end and keeps it only if `accept`: a branch-free filter. The
    /// caller has reserved room.
    #[inline(always)]
    pub(crate) fn offer(&mut self, p: Pair, accept: bool) {
        self.buf[self.len] = p;
        self.len += accept as usize;
    }

    #[inline]
    pub(crate) fn push(&mut self, p: Pair) {
        self.reserve(1);
        self.buf[self.len] = p;
        self.len += 1;
    }

    #[inline]
    pub(crate) fn as_slice(&self) -> &[Pair] {
        &self.buf[..self.len]
    }

    #[inline]
    pub(crate) fn as_mut_slice(&mut self) -> &mut [Pair] {
        &mut self.buf[..self.len]
    }

    pub(crate) fn capacity_bytes(&self) -> usize {
        self.buf.capacity() * std::mem::size_of::<Pair>()
    }
}

/// Neighbour pairs of one configuration, in the order documented by the search that
/// filled it. Reuse one list across steps to avoid allocation.
#[derive(Debug, Clone, Default)]
pub struct PairList {
    segments: Vec<Segment>,
    used: usize,
}

impl PairList {
    /// An empty list.
    pub fn new() -> Self {
        Self::default()
    }

    /// An empty list with room for `pairs` pairs in its first segment.
    pub fn with_capacity(pairs: usize) -> Self {
        let mut seg = Segment::default();
        seg.reserve(pairs);
        Self { segments: vec![seg], used: 0 }
    }

    /// Number of pairs.
    pub fn len(&self) -> usize {
        self.segments[..self.used].iter().map(|s| s.len).sum()
    }

    /// True when there are no pairs.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The pairs, in order.
    pub fn iter(&self) -> impl Iterator<Item = &Pair> + '_ {
        self.segments().flat_map(|s| s.iter())
    }

    /// The pairs as contiguous slices whose concatenation is [`PairList::iter`]'s order
    /// (for parallel consumers: each slice can go to a different thread).
    pub fn segments(&self) -> impl Iterator<Item = &[Pair]> + '_ {
        self.segments[..self.used].iter().map(|s| s.as_slice())
    }

    /// The pairs copied into a vector, in order.
    pub fn to_vec(&self) -> Vec<Pair> {
        let mut v = Vec::with_capacity(self.len());
        for s in self.segments() {
            v.extend_from_slice(s);
        }
        v
    }

    /// The pairs sorted by (i, j), copied into a vector.
    pub fn to_sorted_vec(&self) -> Vec<Pair> {
        let mut v = self.to_vec();
        v.sort_unstable_by_key(Pair::key);
        v
    }

    /// Bytes allocated by the list (capacity, not length).
    pub fn allocated_bytes(&self) -> usize {
        self.segments.iter().map(Segment::capacity_bytes).sum()
    }

    /// Empties the list and hands out `n` cleared segments to fill.
    pub(crate) fn reset(&mut self, n: usize) -> &mut [Segment] {
        if self.segments.len() < n {
            self.segments.resize_with(n, Segment::default);
        }
        for s in &mut self.segments[..n] {
            s.clear();
        }
        self.used = n;
        &mut self.segments[..n]
    }
}
