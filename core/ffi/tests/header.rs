//! `include/lense.h` is what cbindgen generates from `src/lib.rs` with `cbindgen.toml`: this
//! test generates it and fails when the committed header differs (a function, constant or
//! doc comment changed without regenerating). `LENSE_UPDATE_HEADER=1` rewrites the header.
use std::{fs, path::Path};

#[test]
fn the_committed_header_is_what_cbindgen_generates() -> Result<(), Box<dyn std::error::Error>> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml"))?;
    let bindings = cbindgen::Builder::new()
        .with_config(config)
        .with_src(dir.join("src/lib.rs"))
        .generate()?;
    let mut generated = Vec::new();
    bindings.write(&mut generated);
    let path = dir.join("include/lense.h");
    if std::env::var_os("LENSE_UPDATE_HEADER").is_some() {
        fs::write(&path, &generated)?;
    }
    let committed = fs::read(&path)?;
    assert!(
        committed == generated,
        "{} is not what cbindgen generates from src/lib.rs; regenerate it with \
         LENSE_UPDATE_HEADER=1 cargo test -p lense-ffi --test header",
        path.display()
    );
    Ok(())
}
