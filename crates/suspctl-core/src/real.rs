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

    /// `self` limited to `[lo, hi]` (`lo <= hi`); a NaN gives `lo`, as
    /// `self.max(lo).min(hi)` does. Written as two comparisons, which
    /// compile to one `max` and one `min` instruction (the library's
    /// `max` and `min` add NaN handling around each).
    #[inline(always)]
    fn clamped(self, lo: Self, hi: Self) -> Self {
        let v = if self > lo { self } else { lo };
        if v < hi {
            v
        } else {
            hi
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
            assert_eq!(
                v.negated_if(false).to_f64().map(f64::to_bits),
                v.to_f64().map(f64::to_bits)
            );
            assert_eq!(
                v.negated_if(true).to_f64().map(f64::to_bits),
                (-v).to_f64().map(f64::to_bits)
            );
        }
        assert!(T::nan().negated_if(true).is_nan());
    }

    /// `clamped` is `max` then `min`, a NaN and infinities included.
    fn clamps<T: Real>() {
        let (lo, hi) = (T::of(-2.0), T::of(3.0));
        for v in [
            -5.0,
            -2.0,
            -0.5,
            0.0,
            3.0,
            7.25,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ] {
            let v = T::of(v);
            assert_eq!(v.clamped(lo, hi), v.max(lo).min(hi), "{v}");
        }
    }

    #[test]
    fn clamped_is_max_then_min() {
        clamps::<f32>();
        clamps::<f64>();
    }

    #[test]
    fn negated_if_is_negation() {
        agrees(&[
            0.0f32,
            -0.0,
            1.5,
            -3.25e-30,
            f32::MAX,
            f32::MIN_POSITIVE / 4.0,
            f32::INFINITY,
            f32::NEG_INFINITY,
        ]);
        agrees(&[
            0.0f64,
            -0.0,
            1.5,
            -3.25e-300,
            f64::MAX,
            f64::MIN_POSITIVE / 4.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ]);
    }
}
