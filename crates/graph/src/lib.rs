//! Periodic neighbour search and per-step interaction graphs (model.md §1, §4).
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
//! # Inputs and outputs
//!
//! * [`Periodic`]: the box, with [`Periodic::displacement`] (minimum image r_a − r_b),
//!   [`Periodic::wrap`] and [`Periodic::shift`]; the one implementation of the geometry
//!   in the workspace.
//! * [`NeighbourSearch`]: built once for (box, cutoff, capacity, [`Method`]);
//!   [`NeighbourSearch::rebuild`] (x and y slices) or [`NeighbourSearch::rebuild_points`]
//!   validates, wraps, builds and returns the [`PairList`] of [`Pair`]s `i < j` with the
//!   minimum-image `dx, dy` = r_i − r_j and `r2` = dx² + dy². Buffers are reused: after
//!   the first steps a cell-list rebuild allocates nothing.
//! * The `graph` stage ([`stage`], [`build_edges`]): the `particles` table → the `edges`
//!   table, one row per pair per step with r_i − r_j, r² and θ_i − θ_j wrapped to (−π, π];
//!   [`to_petgraph`] turns a step's edges into a petgraph graph for analysis.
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
//! Errors: a cutoff that is not finite, not positive, or not below L/2; NaN or infinite
//! positions; x and y of different lengths; more than `u32::MAX` particles. Positions
//! outside the box are wrapped into it and counted ([`NeighbourSearch::wrapped`]).
//!
//! # Methods and modules
//!
//! * `cells`: the cell list, cells of width ≥ r_c, counting sort, half stencil,
//!   branch-free filtering; O(N) at fixed density. [`Method::Auto`] is the cell list,
//!   which was the fastest in every regime measured (sparse, dense, clustered); its grid
//!   is capped at about 2N cells. Measured figures: docs/performance.md.
//! * `kdtree`: [kiddo](https://docs.rs/kiddo)'s `ImmutableKdTree` over the particles plus
//!   their periodic images near the edges (as SciPy's cKDTree does with `boxsize`): the
//!   independent second method.
//! * `brute`: all N² pairs, the reference the tests compare both against.
//! * `search`, `pairs`, [`periodic`]: the reusable search, its output, the box geometry.
//! * [`edges`], [`stage`], [`error`]: the `edges` table and petgraph graphs, the pipeline
//!   stage, the error type; [`cli`]: the `graph` command (the binary calls it).
//!
//! # Invariants
//!
//! * Every method computes `dx, dy, r2` with the same arithmetic, so all three return the
//!   same pairs bit for bit (as sets; [`PairList::to_sorted_vec`] gives (i, j) order).
//! * The pair order is deterministic for given positions, L, r_c and N, and does not
//!   depend on the rayon thread count (fixed chunks, concatenated in order): cell order
//!   for [`Method::Cells`] (row-major cells, each cell's particles ascending, each
//!   followed by its candidates), (i, j) for [`Method::Kdtree`] and [`Method::Brute`].
//!
//! References: Allen & Tildesley, *Computer Simulation of Liquids* (2nd ed., OUP 2017)
//! for cell lists and the minimum image; Bentley, Commun. ACM 18, 509 (1975) for k-d trees.

#![warn(missing_docs)]

mod brute;
mod cells;
pub mod cli;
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
