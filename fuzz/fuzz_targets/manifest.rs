//! The ablation manifest reader (`manifest.csv`).
#![no_main]

use activeforce_fuzz::{init, one_line, scratch};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    init();
    match shared::scene::read_manifest(&scratch("manifest.csv", data)) {
        Err(e) => one_line(&e),
        // What reads back is what the manifest writer writes.
        Ok(runs) => assert_eq!(
            shared::scene::read_manifest(&scratch("again.csv", shared::scene::manifest_csv(&runs).as_bytes())).unwrap(),
            runs
        ),
    }
});
