//! No code: this crate's dependency list aligns the features that `cargo test
//! --workspace` and `cargo xtask` resolve (see its Cargo.toml).
