//! Writes the paper controllers' tables as Rust source for firmware (and
//! their bytes beside, `.bin`) and prints their sizes; `ogsvalve4` is the
//! 4th-order OGS table holding a valve map (the test fixture
//! `tests/fixtures/cdc_valve.rs`), which commands a current too. Run:
//! `cargo run --release -p suspctl-design --example export_tables -- tests/embedded/generated`
use std::mem::size_of;
use suspctl_core::{Controller, Mode, State};
use suspctl_design::export::{observer_gain, rust_source, write_sensed_table, write_table, Float};
use suspctl_design::laws::empc::{design_empc, EmpcSettings, OnlineSettings, BENCHMARKS};
use suspctl_design::laws::{design_dvsc, design_ogs, DvscSettings, DvscTime, OgsSettings};
use suspctl_design::mpqp::{Leaves, TreeSettings};
use suspctl_design::{DesignError, Model, QuarterCar2, QuarterCar4, Result, Sensor};

include!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../tests/fixtures/cdc_valve.rs"
));

fn main() -> Result<()> {
    let dir = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "tests/embedded/generated".into());
    std::fs::create_dir_all(&dir).map_err(io)?;
    let models: [&dyn Model; 2] = [&QuarterCar2::default(), &QuarterCar4::default()];
    println!("| controller | float | table bytes (flash) |");
    println!("|---|---|---|");
    for model in models {
        let n = model.order();
        let l = observer_gain(model, None, None)?;
        let ogs = design_ogs(model, &OgsSettings::defaults(model))?;
        let dvsc = design_dvsc(model, &DvscSettings::paper(model, DvscTime::Discrete)?)?;
        for (law, tables) in [("ogs", ogs.tables()), ("dvsc", dvsc.tables())] {
            for float in [Float::F32, Float::F64] {
                let blob = write_table(model, tables, &l, Mode::Semiactive, float)?;
                let name = format!("{law}{n}_{}", float.name());
                write(&dir, &name, &blob, float)?;
                println!("| {law} order {n} | {} | {} |", float.name(), blob.len());
            }
        }
        if n == 4 {
            let valve = cdc_valve();
            for float in [Float::F32, Float::F64] {
                let (sensors, mode) = (&Sensor::PAPER, Mode::Semiactive);
                let blob = write_sensed_table(
                    model,
                    sensors,
                    ogs.tables(),
                    &l,
                    mode,
                    float,
                    Some(valve.map()),
                )?;
                let name = format!("ogsvalve{n}_{}", float.name());
                write(&dir, &name, &blob, float)?;
                println!(
                    "| ogs order {n}, valve map | {} | {} |",
                    float.name(),
                    blob.len()
                );
            }
        }
    }
    // Explicit MPC (table kind 3): the smallest 2nd-order and the
    // paper-sized 4th-order problem, and the smallest with law leaves.
    let law = OnlineSettings {
        tree: TreeSettings {
            leaves: Leaves::Law,
            ..TreeSettings::default()
        },
        ..OnlineSettings::default()
    };
    for (problem, kind, settings) in [
        ("B2-N5-T1", "empc", OnlineSettings::default()),
        ("B4-N5-T1", "empc", OnlineSettings::default()),
        ("B2-N5-T1", "empclaw", law),
    ] {
        let &(_, order, horizon, terminal) = BENCHMARKS
            .iter()
            .find(|b| b.0 == problem)
            .expect("a benchmark problem");
        let model = models[usize::from(order == 4)];
        let l = observer_gain(model, None, None)?;
        let online = design_empc(
            model,
            &EmpcSettings::benchmark(model, horizon, terminal),
            &mut |_| {},
        )?
        .online(&settings)?;
        for float in [Float::F32, Float::F64] {
            let blob = write_table(model, online.tables(), &l, Mode::Semiactive, float)?;
            let name = format!("{kind}{order}_{}", float.name());
            write(&dir, &name, &blob, float)?;
            println!("| {kind} {problem} ({} regions merged from {}, {} stored, tree of {} nodes) | {} | {} |", online.merge.after, online.merge.before, online.regions(), online.tree.nodes, float.name(), blob.len());
        }
    }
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

/// The table as Rust source (`name.rs`, what a firmware includes) and as its bytes (`name.bin`, for the host's checks).
fn write(dir: &str, name: &str, blob: &[u8], float: Float) -> Result<()> {
    std::fs::write(format!("{dir}/{name}.rs"), rust_source(blob, name, float)?).map_err(io)?;
    std::fs::write(format!("{dir}/{name}.bin"), blob).map_err(io)
}

/// A failed write into the output directory, as the design crate's error.
fn io(e: std::io::Error) -> DesignError {
    DesignError::Invalid {
        name: "dir",
        reason: e.to_string(),
    }
}
