//! Network descriptors of the force network over time (DESIGN §7): per step, on any
//! weighted graph, the graph-level descriptors, per-node centralities and per-edge
//! Ollivier–Ricci curvature, with NetworkX's conventions unless stated.
//!
//! PLACEHOLDER-DOCS
#![warn(missing_docs)]

pub mod centrality;
pub mod clustering;
pub mod community;
pub mod degree;
pub mod descriptors;
pub mod error;
pub mod graph;
pub mod paths;
pub mod ricci;
pub mod spectral;
pub mod stage;
pub mod summary;
pub mod transport;

pub use descriptors::{Analysis, AnalysisConfig, Descriptors, NodeData, NodeMetrics, analyse};
pub use error::{Error, Result};
pub use graph::Graph;
pub use spectral::Solver;
