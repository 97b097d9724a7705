//! `include/ropebsp.h` is what cbindgen makes of this crate now. Regenerate it with
//! `ROPEBSP_UPDATE_HEADER=1 cargo test -p ropebsp-capi --test header`.

use std::path::Path;

#[test]
fn header_is_current() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).expect("cbindgen.toml reads");
    let mut generated = Vec::new();
    cbindgen::Builder::new()
        .with_crate(dir)
        .with_config(config)
        .generate()
        .expect("cbindgen generates the header")
        .write(&mut generated);
    let path = dir.join("include/ropebsp.h");
    if std::env::var_os("ROPEBSP_UPDATE_HEADER").is_some() {
        std::fs::write(&path, &generated).expect("the header is written");
    }
    let committed = std::fs::read(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "{} is not what cbindgen makes of the crate: regenerate it with \
         `ROPEBSP_UPDATE_HEADER=1 cargo test -p ropebsp-capi --test header`",
        path.display()
    );
}
