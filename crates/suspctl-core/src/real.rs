//! The one float trait the crate is generic over.

use core::fmt::{Debug, Display};
use num_traits::Float;

/// A floating-point scalar the on-line code runs in: `f32` or `f64`.
pub trait Real: Float + Debug + Display + Default + Send + Sync + bytemuck::Pod + 'static {
    /// Size in bytes (the table format's float-type field).
    const BYTES: u8;
    /// Converts an `f64` constant to `Self` (rounding to nearest for `f32`).
    fn of(x: f64) -> Self;
}

impl Real for f32 {
    const BYTES: u8 = 4;
    #[inline]
    fn of(x: f64) -> Self {
        x as f32
    }
}

impl Real for f64 {
    const BYTES: u8 = 8;
    #[inline]
    fn of(x: f64) -> Self {
        x
    }
}
