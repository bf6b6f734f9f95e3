//! A minimal firmware: no std, no alloc, its own panic handler.
//! Built for the host in CI; builds unchanged for thumbv7em-none-eabihf.
#![no_std]

use core::panic::PanicInfo;
use suspctl_core::{Damper, Suspension};

/// Paper damper: lambda_s = 14345 N/m, f in [800, 3000] N s/m.
const SPRING: f32 = 14345.0;

/// C entry point a firmware main loop would call each sample: the damping
/// coefficient (N s/m) for target force `u` (N) and the 4th-order state
/// `x` = [x_w m, x_s m, v_w m/s, v_s m/s]; f_max on any error (fail-safe hard).
#[no_mangle]
pub extern "C" fn suspctl_damper_f(u: f32, x1: f32, x2: f32, x3: f32, x4: f32) -> f32 {
    let Ok(damper) = Damper::new(SPRING, 800.0, 3000.0) else {
        return 3000.0;
    };
    let Some((d, v)) = Suspension::QuarterCar4.deflection(&[x1, x2, x3, x4]) else {
        return damper.f_max();
    };
    damper.coefficient(u, d, v).unwrap_or(damper.f_max())
}

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    loop {}
}
