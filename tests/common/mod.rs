//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

/// The reference data folder `../shared` beside the checkout (or `$ROPEBSP_SHARED`).
///
/// When it is absent the calling test is skipped with a printed reason, unless
/// `ROPEBSP_REQUIRE_SHARED=1`, when the test fails.
pub fn shared_dir(test: &str) -> Option<PathBuf> {
    let dir = std::env::var_os("ROPEBSP_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared"));
    if dir.join("spd").is_dir() {
        return Some(dir);
    }
    let reason = format!("{test}: skipped, reference data not found at {}", dir.display());
    if std::env::var("ROPEBSP_REQUIRE_SHARED").as_deref() == Ok("1") {
        panic!("{reason} and ROPEBSP_REQUIRE_SHARED=1");
    }
    eprintln!("{reason}");
    None
}
