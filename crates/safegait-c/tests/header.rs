//! The checked-in header `include/safegait.h` is what cbindgen makes of `src/lib.rs` today
//! (a stale header fails here). `SAFEGAIT_BLESS=1 cargo test -p safegait-c --test header`
//! rewrites it.

use std::path::Path;

#[test]
fn the_header_is_up_to_date() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).expect("cbindgen.toml");
    let bindings = cbindgen::Builder::new()
        .with_crate(dir)
        .with_config(config)
        .generate()
        .expect("cbindgen generates the header");
    let mut fresh = Vec::new();
    bindings.write(&mut fresh);
    let fresh = String::from_utf8(fresh).expect("UTF-8 header");
    let path = dir.join("include/safegait.h");
    if std::env::var_os("SAFEGAIT_BLESS").is_some() {
        std::fs::write(&path, &fresh).expect("write the header");
        return;
    }
    let checked_in = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        checked_in == fresh,
        "include/safegait.h is stale: regenerate it with `SAFEGAIT_BLESS=1 cargo test -p safegait-c --test header`"
    );
}
