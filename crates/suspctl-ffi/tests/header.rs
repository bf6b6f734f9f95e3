//! The committed C header is cbindgen's output for this crate: regenerate
//! it with `SUSPCTL_WRITE_HEADER=1 cargo test -p suspctl-ffi --test header`.

use std::path::Path;

fn generate(crate_dir: &Path) -> String {
    let config =
        cbindgen::Config::from_file(crate_dir.join("cbindgen.toml")).expect("cbindgen.toml");
    let mut out = Vec::new();
    cbindgen::Builder::new()
        .with_crate(crate_dir)
        .with_config(config)
        .generate()
        .expect("cbindgen")
        .write(&mut out);
    String::from_utf8(out).expect("utf-8 header")
}

/// Whether `committed` is `fresh` (line endings aside).
fn is_current(committed: &str, fresh: &str) -> bool {
    committed.replace("\r\n", "\n") == fresh
}

#[test]
fn committed_header_is_cbindgens_output_and_a_stale_one_is_caught() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let path = dir.join("include/suspctl.h");
    let fresh = generate(dir);
    if std::env::var_os("SUSPCTL_WRITE_HEADER").is_some() {
        std::fs::write(&path, &fresh).expect("write the header");
    }
    let committed = std::fs::read_to_string(&path).expect("include/suspctl.h");
    assert!(is_current(&committed, &fresh), "include/suspctl.h is stale: SUSPCTL_WRITE_HEADER=1 cargo test -p suspctl-ffi --test header");
    // The check catches a header made stale on purpose: a renamed function, a dropped field.
    for stale in [
        committed.replacen("suspctl_step_f32", "suspctl_step_f32_v0", 1),
        committed.replacen("  uint32_t region;\n", "", 1),
    ] {
        assert_ne!(stale, committed, "the edit must change the header");
        assert!(!is_current(&stale, &fresh));
    }
}
