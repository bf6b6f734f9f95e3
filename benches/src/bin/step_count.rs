//! Runs `Controller::step` of one paper controller over seeded states, one
//! call per state through `step_once`, for `scripts/instruction_counts.sh`
//! (valgrind callgrind counts the instructions of each call).
//!
//! Usage: `step_count <ogs|dvsc><2|4>_<f32|f64> [states]`
use std::hint::black_box;
use suspctl_core::{Command, Controller, Mode, Real, State};
use suspctl_design::export::{observer_gain, write_table, AlignedBytes, Float};
use suspctl_design::laws::{design_dvsc, design_ogs, DvscSettings, DvscTime, OgsSettings};
use suspctl_design::{Model, QuarterCar2, QuarterCar4, Result, Rng};

/// One controller step; never inlined so callgrind can isolate it.
#[inline(never)]
fn step_once<T: Real>(ctl: &Controller<'_, T>, st: &mut State<T>, y: [T; 2]) -> Command<T> {
    ctl.step(st, y)
}

fn run<T: Real>(blob: &AlignedBytes, model: &dyn Model, count: usize) {
    let ctl = Controller::<T>::from_bytes(blob).expect("valid table");
    let c = model.c();
    let x0 = model.x0();
    let mut rng = Rng::new(0x5eed);
    for _ in 0..count {
        // Seeded states: the paper's x0 scaled and perturbed.
        let s = rng.range(-1.0, 1.0);
        let x: Vec<f64> = x0.iter().map(|v| v * s + 0.01 * rng.range(-1.0, 1.0)).collect();
        let y = &c * nalgebra::DVector::from_column_slice(&x);
        let mut st = State::<T>::default();
        for (d, v) in st.x_hat.iter_mut().zip(&x) {
            *d = T::of(*v);
        }
        black_box(step_once(&ctl, &mut st, [T::of(y[0]), T::of(y[1])]));
    }
}

fn main() -> Result<()> {
    let which = std::env::args().nth(1).unwrap_or_else(|| "ogs4_f32".into());
    let count: usize = std::env::args().nth(2).and_then(|s| s.parse().ok()).unwrap_or(256);
    let order4 = which.trim_start_matches(|c: char| c.is_ascii_alphabetic()).starts_with('4');
    let model: Box<dyn Model> = if order4 { Box::new(QuarterCar4::default()) } else { Box::new(QuarterCar2::default()) };
    let model = model.as_ref();
    let l = observer_gain(model, None, None)?;
    let float = if which.ends_with("f32") { Float::F32 } else { Float::F64 };
    let tables_of = |law: &str| -> Result<Vec<u8>> {
        if law.starts_with("ogs") {
            write_table(model, design_ogs(model, &OgsSettings::defaults(model))?.tables(), &l, Mode::Semiactive, float)
        } else {
            write_table(model, design_dvsc(model, &DvscSettings::paper(model, DvscTime::Discrete)?)?.tables(), &l, Mode::Semiactive, float)
        }
    };
    let blob = AlignedBytes::new(&tables_of(&which)?);
    match float {
        Float::F32 => run::<f32>(&blob, model, count),
        Float::F64 => run::<f64>(&blob, model, count),
    }
    Ok(())
}
