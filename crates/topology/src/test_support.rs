//! Helpers for the crate's unit tests.

/// The environment variable that allows the tests of the AVX2 paths to be skipped on an
/// x86-64 processor without AVX2.
const ALLOW_NO_AVX2: &str = "ACTIVEFORCE_ALLOW_NO_AVX2";

/// Whether a test that compares the AVX2 paths with the scalar ones can run here (the
/// processor has AVX2 and POPCNT). On an x86-64 processor without them the test fails,
/// unless `ACTIVEFORCE_ALLOW_NO_AVX2=1` allows the skip; off x86-64 there are no AVX2
/// paths. A skip prints a line saying why.
pub(crate) fn avx2_or_allowed_skip(test: &str) -> bool {
    if crate::persistence::simd_available() {
        return true;
    }
    if !cfg!(target_arch = "x86_64") {
        println!("{test}: skipped: the AVX2 paths exist only on x86-64, not on {}", std::env::consts::ARCH);
        return false;
    }
    let allowed = std::env::var(ALLOW_NO_AVX2).is_ok_and(|v| v == "1");
    assert!(
        allowed,
        "{test}: this x86-64 processor lacks AVX2 or POPCNT, so the AVX2 paths cannot be checked \
         against the scalar ones; set {ALLOW_NO_AVX2}=1 to allow skipping"
    );
    println!("{test}: skipped: no AVX2 or POPCNT on this processor, and {ALLOW_NO_AVX2}=1");
    false
}
