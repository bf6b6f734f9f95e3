//! Puts `memory.x` where cortex-m-rt's `link.x` finds it, and selects the
//! table: `SUSPCTL_FW_TABLE` names one of `tests/embedded/generated/*.rs`
//! (default `ogs4_f32`), written by the design crate's `export_tables`.
use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    let dir = PathBuf::from(env::var_os("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    fs::copy(dir.join("memory.x"), out.join("memory.x")).expect("memory.x");
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-env-changed=SUSPCTL_FW_TABLE");

    let name = env::var("SUSPCTL_FW_TABLE").unwrap_or_else(|_| "ogs4_f32".into());
    let ok = name.len() < 16 && name.bytes().all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'_');
    let float = name.rsplit('_').next().filter(|f| *f == "f32" || *f == "f64");
    let (true, Some(float)) = (ok, float) else { panic!("SUSPCTL_FW_TABLE={name}: expected a name like ogs4_f32 (kind, order, _f32 or _f64)") };
    let source = dir.join("../embedded/generated").join(format!("{name}.rs"));
    assert!(source.exists(), "{} missing: run `cargo run --release -p suspctl-design --example export_tables -- tests/embedded/generated`", source.display());
    println!("cargo:rerun-if-changed={}", source.display());
    let code = format!(
        "include!({source:?});\n\
         /// The table's float type.\npub type T = {float};\n\
         /// The table's name.\npub const NAME: &str = {name:?};\n\
         /// The table's bytes (flash).\npub fn bytes() -> &'static [u8] {{ &{upper}.0 }}\n\
         /// The controller over them, the generated function's way.\n\
         pub fn controller() -> Result<suspctl_core::Controller<'static, T>, suspctl_core::table::TableError> {{ {name}() }}\n",
        upper = name.to_uppercase()
    );
    fs::write(out.join("table.rs"), code).expect("table.rs");
}
