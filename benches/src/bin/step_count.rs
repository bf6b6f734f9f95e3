//! Runs `Controller::step` of one paper controller over seeded states, one
//! call per state through `step_once`, for `scripts/instruction_counts.sh`
//! (valgrind callgrind counts the instructions of each call).
//!
//! Usage: `step_count <ogs|dvsc><2|4>_<f32|f64> [states]`
use std::hint::black_box;
use suspctl_core::{Command, Controller, DamperMode, Real, State};
use suspctl_design::*;

/// One controller step; never inlined so callgrind can isolate it.
#[inline(never)]
fn step_once<T: Real>(ctl: &Controller<'_, T>, st: &mut State<T>, y: [T; 2]) -> Command<T> {
    ctl.step(st, y)
}

fn run<T: Real>(blob: &[u8], model: &dyn QuarterCar, count: usize) {
    let mut buf = vec![0u64; blob.len().div_ceil(8)];
    bytemuck::cast_slice_mut::<u64, u8>(&mut buf)[..blob.len()].copy_from_slice(blob);
    let ctl = Controller::<T>::from_bytes(&bytemuck::cast_slice::<u64, u8>(&buf)[..blob.len()]).expect("valid table");
    let c = model.measurement();
    let x0 = model.paper_x0();
    let mut seed = 0x5eed_u64;
    for _ in 0..count {
        // Seeded states: the paper's x0 scaled and perturbed (xorshift64*).
        let mut uni = || {
            seed ^= seed >> 12;
            seed ^= seed << 25;
            seed ^= seed >> 27;
            (seed.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let s = uni();
        let x: Vec<f64> = x0.iter().map(|v| v * s + 0.01 * uni()).collect();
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
    let model: Box<dyn QuarterCar> = if order4 { Box::new(QuarterCar4::default()) } else { Box::new(QuarterCar2::default()) };
    let n = model.order();
    let l = kalman_gain(model.as_ref(), None, None)?;
    let float = if which.ends_with("f32") { Float::F32 } else { Float::F64 };
    let blob = if which.starts_with("ogs") {
        let ogs = design_ogs(model.as_ref(), &OgsSettings::paper(model.as_ref()))?;
        write_table(model.as_ref(), ogs.tables(), &l, DamperMode::Semiactive, float)?
    } else {
        let d = design_dvsc(model.as_ref(), &DvscSettings::paper(n, DvscTime::Discrete)?)?;
        write_table(model.as_ref(), d.tables(), &l, DamperMode::Semiactive, float)?
    };
    match float {
        Float::F32 => run::<f32>(&blob, model.as_ref(), count),
        Float::F64 => run::<f64>(&blob, model.as_ref(), count),
    }
    Ok(())
}
