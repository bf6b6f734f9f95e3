//! Writes the paper controllers' tables as Rust source for firmware and
//! prints their sizes. Run:
//! `cargo run --release -p suspctl-design --example export_tables -- tests/embedded/generated`
use suspctl_core::DamperMode;
use suspctl_design::*;

fn main() -> Result<()> {
    let dir = std::env::args().nth(1).unwrap_or_else(|| "tests/embedded/generated".into());
    std::fs::create_dir_all(&dir).map_err(|e| DesignError::Invalid { name: "dir", reason: e.to_string() })?;
    let models: [&dyn QuarterCar; 2] = [&QuarterCar2::default(), &QuarterCar4::default()];
    println!("| controller | float | table bytes (flash) |");
    println!("|---|---|---|");
    for model in models {
        let n = model.order();
        let l = kalman_gain(model, None, None)?;
        let ogs = design_ogs(model, &OgsSettings::paper(model))?;
        let dvsc = design_dvsc(model, &DvscSettings::paper(n, DvscTime::Discrete)?)?;
        for (law, tables) in [("ogs", ogs.tables()), ("dvsc", dvsc.tables())] {
            for (float, ty) in [(Float::F32, "f32"), (Float::F64, "f64")] {
                let blob = write_table(model, tables, &l, DamperMode::Semiactive, float)?;
                let name = format!("{law}{n}_{ty}");
                let path = format!("{dir}/{name}.rs");
                std::fs::write(&path, rust_source(&blob, &name, float)?).map_err(|e| DesignError::Invalid { name: "dir", reason: e.to_string() })?;
                println!("| {law} order {n} | {ty} | {} |", blob.len());
            }
        }
    }
    use std::mem::size_of;
    use suspctl_core::{Controller, State};
    println!();
    println!(
        "RAM: State<f32> {} bytes, State<f64> {} bytes; Controller<f32> (borrowing the table) {} bytes, Controller<f64> {} bytes",
        size_of::<State<f32>>(),
        size_of::<State<f64>>(),
        size_of::<Controller<'static, f32>>(),
        size_of::<Controller<'static, f64>>()
    );
    Ok(())
}
