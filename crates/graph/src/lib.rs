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
