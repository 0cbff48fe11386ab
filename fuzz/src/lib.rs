//! What the fuzz targets share: the readers' memory budget, scratch files (the readers
//! take paths), and the checks every target makes of what a reader returns.
//!
//! Every target asserts that a reader neither panics nor aborts, that its memory stays
//! bounded (libFuzzer's `-rss_limit_mb` and `-malloc_limit_mb`, set by `cargo xtask
//! fuzz`, turn oversized memory use into a crash), and that an error is one line.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The memory budget the readers see inside a fuzzer: an input implying more is refused
/// by `shared::budget`, well under the 2 GB RSS limit `cargo xtask fuzz` sets.
pub const BUDGET: u64 = 256_000_000;

/// Sets the budget (once per process).
pub fn init() {
    static DONE: OnceLock<()> = OnceLock::new();
    DONE.get_or_init(|| shared::budget::set_limit(BUDGET));
}

/// This process's scratch folder (in `/dev/shm` where it exists).
pub fn scratch_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let base = Path::new("/dev/shm");
        let base = if base.is_dir() { base.to_path_buf() } else { std::env::temp_dir() };
        let dir = base.join(format!("activeforce-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("creating the scratch folder");
        dir
    })
}

/// Writes `bytes` to the scratch file `name` and returns its path.
pub fn scratch(name: &str, bytes: &[u8]) -> PathBuf {
    let path = scratch_dir().join(name);
    std::fs::write(&path, bytes).expect("writing a scratch file");
    path
}

/// An error message must fit on one line (the binaries print it after `error: `).
pub fn one_line(e: &dyn std::fmt::Display) {
    let text = e.to_string();
    assert!(!text.contains('\n'), "an error message spans lines: {text:?}");
    assert!(!text.is_empty(), "an empty error message");
}
