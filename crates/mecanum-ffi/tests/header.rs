//! The committed header `include/mecanum.h` is what cbindgen generates
//! from the crate: this test fails when they differ (after a change to the
//! ABI, regenerate with `MECANUM_BLESS=1 cargo test -p mecanum-ffi --test header`).

use std::path::Path;

#[test]
fn committed_header_is_cbindgens() {
    let crate_dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config =
        cbindgen::Config::from_file(crate_dir.join("cbindgen.toml")).expect("cbindgen.toml");
    let generated = cbindgen::Builder::new()
        .with_crate(crate_dir)
        .with_config(config)
        .generate()
        .expect("cbindgen generates the header");
    let mut text = Vec::new();
    generated.write(&mut text);
    let text = String::from_utf8(text).expect("UTF-8 header");
    let committed_path = crate_dir.join("include/mecanum.h");
    if std::env::var_os("MECANUM_BLESS").is_some() {
        std::fs::write(&committed_path, &text).expect("write include/mecanum.h");
        return;
    }
    let committed = std::fs::read_to_string(&committed_path).unwrap_or_default();
    if committed != text {
        let line = committed
            .lines()
            .zip(text.lines())
            .position(|(a, b)| a != b)
            .unwrap_or_else(|| committed.lines().count().min(text.lines().count()));
        panic!(
            "include/mecanum.h differs from what cbindgen generates (first at line {}):\n  committed: {:?}\n  generated: {:?}\nRegenerate it with MECANUM_BLESS=1 cargo test -p mecanum-ffi --test header",
            line + 1,
            committed.lines().nth(line).unwrap_or(""),
            text.lines().nth(line).unwrap_or(""),
        );
    }
}
