//! End-to-end tests of activeforce live in this package's test targets (`pipeline.rs`);
//! the library is empty on purpose.
