//! The shared crate of activeforce: the scene config, every table's Arrow schema, atomic
//! Parquet IO, provenance, and the import of external trajectories.
//!
//! Every stage depends on this crate and on nothing heavier: it carries no numerics and
//! no machine-learning stack, so editing it rebuilds only what reads tables.
//!
//! * [`Scene`] — the TOML scene (model.md §2), validated, with errors naming the key.
//! * [`tables`] — the tables of model.md §4 as struct-of-arrays with Arrow conversion.
//! * [`io`] — atomic writes (temporary file, fsync, rename) and schema-checked reads.
//! * [`lock`] — one writer per run directory (an advisory file lock).
//! * [`budget`] — the memory an input implies, checked against a limit before allocating.
//! * [`provenance`] — the `activeforce.provenance` footer JSON.
//! * [`stage`] — run-directory layout, stage provenance and the up-to-date check.
//! * [`cli`] — the binaries' shared arguments, error line and progress bars.
//! * [`rng`] — SplitMix64 for seeded test inputs, generators and shuffles.
//! * [`columns`] — typed columns of user CSV/Parquet tables, for the import readers.
//! * [`import`] — external trajectories (CSV, Parquet, HOOMD GSD, LAMMPS dumps) into `particles`.
//!
//! arrow and parquet are the Apache reference implementations in Rust, so every table
//! opens unchanged in pandas, polars and DuckDB; serde + toml give the scene its
//! `deny_unknown_fields` checking for free.

#![warn(missing_docs)]

pub mod budget;
pub mod cli;
pub mod columns;
pub mod error;
pub mod import;
pub mod io;
pub mod lock;
pub mod provenance;
pub mod rng;
pub mod scene;
pub mod stage;
pub mod tables;

pub use error::{Error, Result};
pub use provenance::Provenance;
pub use scene::Scene;
pub use tables::Table;
