//! What the benches share: the scenes of the reference data, `../shared` beside
//! the checkout (or `$ROPEBSP_SHARED`), found as the tests find it.

use ropebsp::scene::{Scene, load};
use std::path::PathBuf;

/// The scenes `names` (files `<name>.<ext>`) of the folder `sub` of the reference
/// data: `None`, with a printed reason, where the folder is absent (unless
/// `ROPEBSP_REQUIRE_SHARED=1`, when the bench stops). A file absent from the folder
/// is skipped with a printed reason; one that does not load stops the bench.
pub fn shared_scenes(bench: &str, sub: &str, names: &[&str], ext: &str) -> Option<Vec<Scene>> {
    let root = std::env::var_os("ROPEBSP_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared"));
    let dir = root.join(sub);
    if !dir.is_dir() {
        let reason = format!("{bench}: {} not found", dir.display());
        if std::env::var("ROPEBSP_REQUIRE_SHARED").as_deref() == Ok("1") {
            panic!("{reason} and ROPEBSP_REQUIRE_SHARED=1");
        }
        eprintln!("{reason}, skipped");
        return None;
    }
    let scenes = names.iter().filter_map(|name| {
        let path = dir.join(format!("{name}.{ext}"));
        if !path.exists() {
            eprintln!("{bench}: {} not found, skipped", path.display());
            return None;
        }
        Some(load(&path.to_string_lossy()).unwrap_or_else(|e| panic!("{bench}: {e}")))
    });
    Some(scenes.collect())
}

/// The built-in generators that stand in for the SPD scenes.
#[allow(dead_code)] // Not every bench falls back on them.
pub fn generated() -> Vec<Scene> {
    ["spd:balls:4", "spd:tetra:6"]
        .iter()
        .map(|s| load(s).expect("the generators take size 4 and 6"))
        .collect()
}
