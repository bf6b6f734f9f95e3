//! The one float trait the crate is generic over.

use core::fmt::{Debug, Display};
use num_traits::Float;

/// A floating-point scalar the on-line code runs in: `f32` or `f64`.
pub trait Real: Float + Debug + Display + Default + Send + Sync + bytemuck::Pod + 'static {
    /// Size in bytes (the table format's float-type field).
    const BYTES: u8;
    /// Converts an `f64` constant to `Self` (rounding to nearest for `f32`).
    fn of(x: f64) -> Self;
    /// `-self` when `negate`, else `self`; `f32` and `f64` flip the sign
    /// bit (exact, and without a branch: a lookup negates on data it
    /// cannot predict).
    #[inline(always)]
    fn negated_if(self, negate: bool) -> Self {
        if negate {
            -self
        } else {
            self
        }
    }
}

impl Real for f32 {
    const BYTES: u8 = 4;
    #[inline]
    fn of(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn negated_if(self, negate: bool) -> Self {
        f32::from_bits(self.to_bits() ^ (u32::from(negate) << 31))
    }
}

impl Real for f64 {
    const BYTES: u8 = 8;
    #[inline]
    fn of(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn negated_if(self, negate: bool) -> Self {
        f64::from_bits(self.to_bits() ^ (u64::from(negate) << 63))
    }
}

#[cfg(test)]
mod tests {
    use super::Real;

    /// The sign-bit flip is IEEE negation, signed zeros and infinities included.
    fn agrees<T: Real>(values: &[T]) {
        for &v in values {
            assert_eq!(v.negated_if(false).to_f64().map(f64::to_bits), v.to_f64().map(f64::to_bits));
            assert_eq!(v.negated_if(true).to_f64().map(f64::to_bits), (-v).to_f64().map(f64::to_bits));
        }
        assert!(T::nan().negated_if(true).is_nan());
    }

    #[test]
    fn negated_if_is_negation() {
        agrees(&[0.0f32, -0.0, 1.5, -3.25e-30, f32::MAX, f32::MIN_POSITIVE / 4.0, f32::INFINITY, f32::NEG_INFINITY]);
        agrees(&[0.0f64, -0.0, 1.5, -3.25e-300, f64::MAX, f64::MIN_POSITIVE / 4.0, f64::INFINITY, f64::NEG_INFINITY]);
    }
}
