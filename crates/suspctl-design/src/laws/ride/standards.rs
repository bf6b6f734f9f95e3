//! The standards a ride design reads: ISO 8608 road roughness (classes and
//! the road velocity's intensity) and ISO 2631-1's Wk comfort weighting
//! as a 4-state filter.

use crate::control::C64;
use crate::{check, DesignError, Result};
use nalgebra::DMatrix;

/// ISO 8608 road classes `A` to `H`: `G_d(n_0)` (m^3) of each, the
/// geometric mean of its band, `16e-6 * 4^i` (class A is `16e-6`, C `256e-6`).
pub const ISO8608_CLASSES: [(char, f64); 8] = [
    ('A', 16e-6),
    ('B', 64e-6),
    ('C', 256e-6),
    ('D', 1024e-6),
    ('E', 4096e-6),
    ('F', 16384e-6),
    ('G', 65536e-6),
    ('H', 262144e-6),
];
/// ISO 8608 reference spatial frequency `n_0`, cycles/m.
pub const ISO8608_N0: f64 = 0.1;

/// `G_d(n_0)` (m^3) of ISO 8608 class `class` (`'A'` to `'H'`).
pub fn iso8608_gd(class: char) -> Result<f64> {
    ISO8608_CLASSES
        .iter()
        .find(|(c, _)| *c == class)
        .map(|(_, g)| *g)
        .ok_or_else(|| DesignError::Invalid {
            name: "road_class",
            reason: format!("must be one of A to H (ISO 8608), got {class:?}"),
        })
}

/// The road velocity's intensity `q` (two-sided PSD, m^2/s) under a car at
/// `speed` (m/s) on a road of ISO 8608 `G_d(n_0) = gd` (m^3): the
/// displacement PSD `G_d(n_0) (n / n_0)^-2` in time is
/// `G_d n_0^2 v / f^2` per Hz, so the velocity's is the constant
/// `4 pi^2 G_d n_0^2 v` one-sided: white noise of `q = 2 pi^2 G_d n_0^2 v`.
pub fn road_velocity_intensity(gd: f64, speed: f64) -> Result<f64> {
    check::positive("G_d (road roughness, m^3)", gd)?;
    check::positive("speed (m/s)", speed)?;
    Ok(2.0 * core::f64::consts::PI.powi(2) * gd * ISO8608_N0.powi(2) * speed)
}

/// One second-order section `(b2 s^2 + b1 s + b0) / (s^2 + a1 s + w^2)` as
/// `(A, B, C, D)` with states scaled by `w` (`[w q, q']`), so their entries
/// stay of the size of `w`.
fn biquad(
    w: f64,
    a1: f64,
    (b2, b1, b0): (f64, f64, f64),
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, f64) {
    (
        DMatrix::from_row_slice(2, 2, &[0.0, w, -w, -a1]),
        DMatrix::from_column_slice(2, 1, &[0.0, 1.0]),
        DMatrix::from_row_slice(1, 2, &[b0 / w - b2 * w, b1 - b2 * a1]),
        b2,
    )
}

/// Coefficients of [`wk_filter`], `(a, b, c, d, e, g, k)`: the gain
/// `k (s^2 + 2 pi a s + (2 pi)^2 b) / ((s^2 + 2 pi c s + (2 pi)^2 d) (s^2 + 2 pi e s + (2 pi)^2 g))`
/// (a..g in Hz and Hz^2, k in 1/s^2) with the smallest largest relative error against
/// [`ISO2631_WK_TABLE`] over 0.5-80 Hz of any such 4-state fit found (`scripts/fit_wk.py`:
/// equal ripple at the 23 centres; the README gives its error).
pub const WK_FIT: [f64; 7] = [
    5.99818245, 11.2523867, 5.80625428, 25.5743639, 76.8968796, 1033.67401, 40234.5398,
];

/// ISO 2631-1 Wk for design, `(A_w, B_w, C_w)` (4 states, no feedthrough):
/// the rational fit [`WK_FIT`] of the whole weighting, band limits included,
/// to ISO 2631-1:1997 Table 3 (the exact Wk has 8 states, more than a
/// table holds beside the car's 4).
pub fn wk_filter() -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let tau = 2.0 * core::f64::consts::PI;
    let [a, b, c, d, e, g, k] = WK_FIT;
    // (s^2 + 2 pi a s + .. b) / (s^2 + 2 pi c s + .. d), then k / (s^2 + 2 pi e s + .. g).
    let (a_s, b_s, c_s, d_s) = biquad(tau * d.sqrt(), tau * c, (1.0, tau * a, tau * tau * b));
    let (a_t, b_t, c_t, _) = biquad(tau * g.sqrt(), tau * e, (0.0, 0.0, k));
    let mut a = DMatrix::zeros(4, 4);
    a.view_mut((0, 0), (2, 2)).copy_from(&a_s);
    a.view_mut((2, 2), (2, 2)).copy_from(&a_t);
    a.view_mut((2, 0), (2, 2)).copy_from(&(&b_t * &c_s));
    let mut b = DMatrix::zeros(4, 1);
    b.view_mut((0, 0), (2, 1)).copy_from(&b_s);
    b.view_mut((2, 0), (2, 1)).copy_from(&(&b_t * d_s));
    let mut c = DMatrix::zeros(1, 4);
    c.view_mut((0, 2), (1, 2)).copy_from(&c_t);
    (a, b, c)
}

/// ISO 2631-1:1997 Table 3: Wk (x 1000) at the one-third-octave centres
/// 0.5 to 80 Hz.
pub const ISO2631_WK_TABLE: [(f64, f64); 23] = [
    (0.5, 418.0),
    (0.63, 459.0),
    (0.8, 477.0),
    (1.0, 482.0),
    (1.25, 484.0),
    (1.6, 494.0),
    (2.0, 531.0),
    (2.5, 631.0),
    (3.15, 804.0),
    (4.0, 967.0),
    (5.0, 1039.0),
    (6.3, 1054.0),
    (8.0, 1036.0),
    (10.0, 988.0),
    (12.5, 902.0),
    (16.0, 768.0),
    (20.0, 636.0),
    (25.0, 513.0),
    (31.5, 405.0),
    (40.0, 314.0),
    (50.0, 246.0),
    (63.0, 186.0),
    (80.0, 132.0),
];

/// The largest relative error of [`wk_filter`]'s gain against
/// [`ISO2631_WK_TABLE`] over the centres in `[lo, hi]` Hz, and where (Hz).
pub fn wk_filter_error(lo: f64, hi: f64) -> (f64, f64) {
    let (a, b, c) = wk_filter();
    let mut worst = (0.0, lo);
    for &(f, k) in ISO2631_WK_TABLE
        .iter()
        .filter(|(f, _)| (lo..=hi).contains(f))
    {
        let s = C64::new(0.0, 2.0 * core::f64::consts::PI * f);
        let m = DMatrix::<C64>::from_fn(4, 4, |i, j| if i == j { s } else { C64::new(0.0, 0.0) })
            - a.map(|v| C64::new(v, 0.0));
        let x = m
            .lu()
            .solve(&b.map(|v| C64::new(v, 0.0)))
            .unwrap_or_else(|| DMatrix::zeros(4, 1));
        let gain = (c.map(|v| C64::new(v, 0.0)) * x)[0].norm();
        let err = (gain * 1000.0 / k - 1.0).abs();
        if err > worst.0 {
            worst = (err, f);
        }
    }
    worst
}
