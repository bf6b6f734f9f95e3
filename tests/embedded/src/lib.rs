//! A minimal firmware: no std, no alloc, its own panic handler. It includes
//! a generated controller table (`generated/ogs4_f32.rs`, written by
//! `cargo run -p suspctl-design --example export_tables`) and runs
//! `Controller::step` on it. Built for the host in CI; builds unchanged for
//! thumbv7em-none-eabihf.
#![no_std]

use core::panic::PanicInfo;
use suspctl_core::{Command, Controller, State};

include!(concat!(env!("CARGO_MANIFEST_DIR"), "/generated/ogs4_f32.rs"));

/// The firmware main loop: validates the built-in table once at boot (its
/// checksum included), then per sample reads the two measurements, steps
/// the controller and commands the damper. Falls back to `f_max` forever if
/// the table is rejected.
pub fn firmware_main(mut sample: impl FnMut() -> [f32; 2], mut command: impl FnMut(f32)) -> ! {
    match ogs4_f32() {
        Ok(ctl) => {
            let mut st = State::default();
            loop {
                command(ctl.step(&mut st, &sample()).f);
            }
        }
        Err(_) => loop {
            command(3000.0);
        },
    }
}

/// Boot self-test of the built-in table: loads it and runs `steps` samples
/// of a decaying measurement through `firmware_main`'s path. Returns 0 if
/// every command was in `[f_min, f_max]`, -1 if the table is rejected, 1 otherwise.
#[no_mangle]
pub extern "C" fn suspctl_fw_selftest(steps: u32) -> i32 {
    let Ok(ctl) = ogs4_f32() else { return -1 };
    let d = ctl.damper();
    let mut st = State::default();
    let mut y = [-0.085_f32, 0.0];
    for _ in 0..steps {
        let cmd = ctl.step(&mut st, &y);
        if !(cmd.f >= d.f_min() && cmd.f <= d.f_max()) {
            return 1;
        }
        y = [y[0] * 0.98, y[1] * 0.98 - 0.001];
    }
    0
}

/// Size in bytes of the controller state (RAM) and of the built-in table (flash).
#[no_mangle]
pub extern "C" fn suspctl_fw_sizes(state_f32: &mut usize, state_f64: &mut usize, table: &mut usize) {
    *state_f32 = core::mem::size_of::<State<f32>>();
    *state_f64 = core::mem::size_of::<State<f64>>();
    *table = OGS4_F32.0.len();
}

/// Runs any f64 table over `steps` measurements (host test entry point):
/// `ys` holds 2 per step, `out` receives 4 per step (f, u_target, region,
/// status). Returns 0, or -1 if the table is rejected.
///
/// # Safety
/// `blob` must point to `len` readable bytes, 8-byte aligned; `ys` to
/// `2 * steps` and `out` to `4 * steps` f64 values.
#[no_mangle]
pub unsafe extern "C" fn suspctl_fw_run_f64(blob: *const u8, len: usize, ys: *const f64, steps: usize, out: *mut f64) -> i32 {
    // SAFETY: the caller guarantees the three buffers' sizes and alignment.
    let (blob, ys, out) = unsafe {
        (core::slice::from_raw_parts(blob, len), core::slice::from_raw_parts(ys, 2 * steps), core::slice::from_raw_parts_mut(out, 4 * steps))
    };
    let Ok(ctl) = Controller::<f64>::from_bytes(blob) else { return -1 };
    let mut st = State::default();
    for (y, o) in ys.chunks_exact(2).zip(out.chunks_exact_mut(4)) {
        let Command { f, u_target, region, status, .. } = ctl.step(&mut st, &[y[0], y[1]]);
        o.copy_from_slice(&[f, u_target, region as f64, f64::from(status.code())]);
    }
    0
}

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    loop {}
}

/// The host's precompiled `core` references the unwinding personality even
/// with `panic = "abort"`; nothing unwinds here, so an empty one satisfies
/// the loader. Bare-metal targets (`target_os = "none"`) do not need it.
#[cfg(not(target_os = "none"))]
#[no_mangle]
pub extern "C" fn rust_eh_personality() {}
