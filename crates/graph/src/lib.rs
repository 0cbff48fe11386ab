//! Periodic neighbour search and per-step interaction graphs (DESIGN §1, §4).
//!
//! # What it computes
//!
//! For N particles at positions r_i in the periodic square box [0, L)², the pairs
//! i < j with minimum-image distance r_ij = |r_i − r_j| below the cutoff r_c (the force
//! cutoff, so the graph's edges are exactly the interacting pairs):
//!
//! ```text
//! r_ij = r_i − r_j − L·round((r_i − r_j)/L)  per axis,     edge  ⇔  |r_ij|² < r_c²
//! ```
//!
//! with r_c < L/2 so that the nearest image is unique. Lengths are in the scene's
//! particle units.
//!
//! # The API used by the simulator
//!
//! * [`Periodic`] — the box: [`Periodic::displacement`] (minimum image r_a − r_b),
//!   [`Periodic::wrap`] (into [0, L)), [`Periodic::shift`] (move then wrap). This is the
//!   one implementation of the geometry in the workspace.
//! * [`NeighbourSearch`] — built once for (box, cutoff, capacity, [`Method`]);
//!   [`NeighbourSearch::rebuild`] (`&[f64]` x and y) or
//!   [`NeighbourSearch::rebuild_points`] (`&[[f64; 2]]`) validates, wraps, builds and
//!   returns the [`PairList`]. Each [`Pair`] carries `i < j`, the minimum-image
//!   `dx, dy` = r_i − r_j and `r2` = dx² + dy². Buffers are reused: after the first
//!   steps a rebuild with the cell list allocates nothing.
//!
//! ```
//! use graph::{Method, NeighbourSearch, Periodic};
//!
//! let periodic = Periodic::new(10.0)?;
//! let mut search = NeighbourSearch::new(periodic, 3.0, 3, Method::Cells)?;
//! // Particles 0 and 2 are neighbours across the x edge; 1 is far from both.
//! let xs = [0.5, 5.0, 9.5];
//! let ys = [1.0, 5.0, 1.0];
//! let pairs = search.rebuild(&xs, &ys)?.to_sorted_vec();
//! assert_eq!(pairs.len(), 1);
//! let p = pairs[0];
//! assert_eq!((p.i, p.j), (0, 2));
//! assert_eq!((p.dx, p.dy, p.r2), (1.0, 0.0, 1.0)); // r_0 − r_2 through the edge
//! // Bad input is an error, never a panic.
//! assert!(search.rebuild(&[f64::NAN], &[0.0]).is_err());
//! assert!(NeighbourSearch::new(periodic, 5.0, 3, Method::Cells).is_err());
//! # Ok::<(), graph::Error>(())
//! ```
//!
//! # Order of the pairs
//!
//! Deterministic for given positions, L, r_c and N, and independent of the number of
//! rayon threads (work is split in fixed chunks whose outputs are concatenated in
//! order):
//!
//! * [`Method::Cells`]: cell order (see the `cells` module): row-major cells, each
//!   cell's particles in ascending index, each followed by its candidates.
//! * [`Method::Kdtree`] and [`Method::Brute`]: sorted by (i, j).
//!
//! [`PairList::to_sorted_vec`] gives (i, j) order for any method. Every method computes
//! `dx, dy, r2` with the same arithmetic, so the methods agree bit for bit as sets.
//!
//! # Errors
//!
//! A cutoff that is not finite, not positive, or not below L/2 ("the minimum image is
//! ambiguous"); NaN or infinite positions; x and y of different lengths; more than
//! `u32::MAX` particles. Positions outside the box are wrapped into it and counted
//! ([`NeighbourSearch::wrapped`]).

//! # Methods, and which crate does what
//!
//! * Cell list (this crate): cells of width ≥ r_c, counting sort, half stencil,
//!   branch-free filtering into reused buffers. O(N) build and query at fixed density.
//! * k-d tree: [kiddo](https://docs.rs/kiddo) 6 (`ImmutableKdTree`), the maintained Rust
//!   k-d tree with SIMD leaves and allocation-free visiting queries; periodic images of
//!   the particles near the edges are added to the tree, as SciPy's cKDTree does with
//!   `boxsize`. It serves as the independent second method and cross-check.
//! * Brute force O(N²): the reference the tests compare both against, bit for bit.
//! * Graphs for analysis: [petgraph](https://docs.rs/petgraph) ([`to_petgraph`]).
//!
//! # Performance (measured)
//!
//! `cargo bench -p graph --bench search -- --warm-up-time 1 --measurement-time 3`: build
//! and query of uniform random positions at mean degree 28 (ρ = 28/(π r_c²), r_c = 3), on
//! the 2-core development machine while other sessions were compiling (load average
//! 9–15), run under `nice -n -15`. CPU time per rebuild from `/proc/self/stat` (the
//! bench's `cpu` lines; the measure least disturbed by the load) and criterion's wall
//! medians. SciPy 1.17.1 cKDTree (`boxsize`, `query_pairs(r, output_type="ndarray")`)
//! from `benches/reference/ckdtree.py` in the same session (CPU = `process_time`).
//!
//! | N | pairs | cells CPU | k-d tree CPU | cKDTree CPU | cells/cKDTree | cells wall 1 thr | cells wall 2 thr | k-d wall 1 / 2 thr |
//! |---|---|---|---|---|---|---|---|---|
//! | 10³ | 13,923 | 0.155 ms | 0.885 ms | 0.848 ms | 5.5× faster | 0.405 ms | 0.414 ms | 2.28 / 1.43 ms |
//! | 10⁴ | 140,115 | 1.60 ms | 10.3 ms | 8.61 ms | 5.4× | 4.19 ms | 2.73 ms | 28.0 / 26.2 ms |
//! | 10⁵ | 1,398,058 | 20.0 ms | 136 ms | 106 ms | 5.3× | 50.4 ms | 38.8 ms | 284 / 279 ms |
//! | 10⁶ | 13,991,084 | 200 ms | 2,455 ms | 1,256 ms | 6.3× | 408 ms | 342 ms | 4.84 / 4.55 s |
//!
//! Wall times are inflated by the other processes (wall ≈ 2× CPU even at one thread),
//! so the two-thread speed-up (1.2–1.5× here) is a lower bound; the total CPU time of a
//! two-thread rebuild equals the one-thread time (e.g. 200 ms at 10⁶), i.e. splitting
//! the query costs nothing extra. The cell build (counting sort) is serial.
//!
//! Memory per particle (cell list, exact capacities): 40.9 B for the structure
//! (wrapped positions 16, cell index 4, cell-sorted positions 16 and ids 4, cell heads
//! about 1) plus the pairs, 32 B each: 448 B at mean degree 28, allocated with 25 %
//! headroom. The k-d tree holds 65 B per particle outside kiddo's tree (points with
//! images, image map); the process grew by 621 B per particle at 10⁶ (tree and pairs).
//!
//! # The `auto` rule
//!
//! [`Method::Auto`] is the cell list. Measured (criterion wall medians, one thread,
//! same loaded session, `regime` group of the bench), cell list vs k-d tree at
//! N = 20,000: mean degree 0.5: 2.44 vs 9.68 ms; 4: 3.07 vs 17.7 ms; 28: 8.31 vs
//! 54.9 ms; 200: 50.8 vs 242 ms; and N = 5,000 clustered in 1 % of the box area (most
//! cells empty): 5.36 vs 12.2 ms. The cell list won every case by 2.3–6.6×; its grid is
//! capped at about 2N cells so sparse systems do not pay for empty cells.

#![warn(missing_docs)]

mod brute;
mod cells;
pub mod edges;
pub mod error;
mod kdtree;
mod pairs;
pub mod periodic;
mod search;
pub mod stage;

pub use edges::{BuildReport, EdgeWeight, build_edges, pairs_to_petgraph, to_petgraph, wrap_angle};
pub use error::{Error, Result};
pub use pairs::{Pair, PairList};
pub use periodic::Periodic;
pub use search::{Method, NeighbourSearch};
