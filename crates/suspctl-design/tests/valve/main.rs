//! A valve damper's map in the core and in tables: the inverse against a
//! brute-force search over a fine current grid (this file); a table with a
//! map commanding the map's rule at its own estimate, refusing a bad map
//! section, and a table without one unchanged (`table.rs`). The map is the
//! CDC test fixture `tests/fixtures/cdc_valve.rs`.
// Exact float comparisons here are the point (bit identity, exact ends of a clipped range).
#![allow(clippy::unwrap_used, clippy::float_cmp)]

mod table;

use suspctl_core::{Real, ValveMap};

include!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../tests/fixtures/cdc_valve.rs"
));

/// Step of the brute-force current grid, A.
const FINE: f64 = 1e-6;
/// The rate tolerance the tables use, m/s.
const TOL: f64 = suspctl_core::Damper::<f64>::DEFAULT_RATE_TOLERANCE;

/// The fixture's grid in the float `T` (as an f32 table holds it), widened back to f64.
fn grid<T: Real>() -> (Vec<T>, Vec<T>, Vec<T>, T) {
    let g = cdc_valve();
    let m = g.map();
    let narrow = |v: &[f64]| v.iter().map(|&x| T::of(x)).collect::<Vec<T>>();
    (
        narrow(m.velocities()),
        narrow(m.currents()),
        narrow(m.forces()),
        T::of(m.fail_safe()),
    )
}

/// The map's forces at velocity `v` on each grid current, written out
/// here from the map's definition (linear in the velocity between grid
/// velocities, extrapolated beyond the ends), in f64.
fn row_at(v: f64, vs: &[f64], forces: &[f64], nc: usize) -> Vec<f64> {
    let r = (0..vs.len() - 1)
        .rev()
        .find(|&r| vs[r] <= v)
        .unwrap_or(0)
        .min(vs.len() - 2);
    let s = (v - vs[r]) / (vs[r + 1] - vs[r]);
    (0..nc)
        .map(|c| {
            let (a, b) = (forces[r * nc + c], forces[(r + 1) * nc + c]);
            a + s * (b - a)
        })
        .collect()
}

/// The current (A) on the grid `lo, lo + FINE, ...` up to `hi` whose force
/// at the velocity of `row` (the forces at the grid currents `is`,
/// piecewise linear in the current between them) is nearest `force`.
fn brute_force(force: f64, row: &[f64], is: &[f64]) -> f64 {
    let (lo, hi) = (is[0], is[is.len() - 1]);
    let steps = ((hi - lo) / FINE).round() as usize;
    let (mut best, mut gap, mut c) = (lo, f64::INFINITY, 0);
    for k in 0..=steps {
        let i = (lo + k as f64 * FINE).min(hi);
        while c + 2 < is.len() && i > is[c + 1] {
            c += 1;
        }
        let t = (i - is[c]) / (is[c + 1] - is[c]);
        let f = row[c] + t * (row[c + 1] - row[c]);
        if (f - force).abs() < gap {
            (best, gap) = (i, (f - force).abs());
        }
    }
    best
}

/// Rod velocities (m/s) across the grid: between its points, on them, near
/// zero (above the rate tolerance) and beyond its ends (extrapolated).
const VELOCITIES: [f64; 10] = [-1.8, -1.2, -0.4, -0.03, -0.004, 0.001, 0.05, 0.2, 0.83, 1.6];

/// Target forces (N) at velocity `v` through `row`'s envelope: below it,
/// at its ends, inside it, and above it.
fn targets(row: &[f64]) -> Vec<f64> {
    let lo = row.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = row.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let w = hi - lo;
    [-0.3, 0.0, 0.013, 0.21, 0.5, 0.77, 0.999, 1.0, 1.4]
        .iter()
        .map(|s| lo + s * w)
        .collect()
}

/// The inverse of the map of float `T` against the brute-force search on
/// its own grid (f64 arithmetic) at every (target, velocity) pair: within
/// `tol` A; returns the worst gap.
fn check_the_inverse<T: Real>(tol: f64) -> f64 {
    let (vs, is, fs, fail_safe) = grid::<T>();
    let map = ValveMap::new(&vs, &is, &fs, fail_safe).unwrap();
    let wide = |v: &[T]| v.iter().map(|x| x.to_f64().unwrap()).collect::<Vec<f64>>();
    let (vs, is, fs) = (wide(&vs), wide(&is), wide(&fs));
    let mut worst = 0.0_f64;
    for v in VELOCITIES {
        let v = T::of(v).to_f64().unwrap();
        let row = row_at(v, &vs, &fs, is.len());
        // The row written out here is the map's own forward map.
        for (c, &i) in is.iter().enumerate() {
            let f = map.force(T::of(v), T::of(i)).to_f64().unwrap();
            assert!((f - row[c]).abs() <= 1e-5 * (1.0 + row[c].abs()), "{v} {i}");
        }
        for force in targets(&row) {
            let force = T::of(force).to_f64().unwrap();
            let got = map.current(T::of(force), T::of(v), T::of(TOL));
            let got = got.to_f64().unwrap();
            let want = brute_force(force, &row, &is);
            assert!(
                (got - want).abs() <= tol,
                "F = {force} N at v = {v} m/s: {got} A, the search {want} A"
            );
            worst = worst.max((got - want).abs());
        }
    }
    worst
}

#[test]
fn the_inverse_is_the_brute_force_search_in_f64() {
    // The search's grid is 1e-6 A: it finds the inverse to within half of it.
    check_the_inverse::<f64>(FINE);
}

#[test]
fn the_inverse_is_the_brute_force_search_in_f32() {
    // f32 arithmetic: the force's rounding, over the slope in the current, moves the inverse further.
    check_the_inverse::<f32>(2.0 * FINE);
}

#[test]
fn the_fixture_is_a_cdc_map() {
    let grid = cdc_valve();
    let m = grid.map();
    assert_eq!((m.velocities().len(), m.currents().len()), (15, 8));
    assert!(m.velocities().contains(&0.0));
    // Harder at low current; at low speed 800 to 3000 N s/m.
    assert_eq!((m.hardest(), m.softest()), (0.3, 1.6));
    let slope = |i: f64| m.force(0.02, i) / 0.02;
    assert!((2900.0..3000.0).contains(&slope(0.3)) && (780.0..800.0).contains(&slope(1.6)));
    // Digressive and asymmetric: less force per m/s at speed, less in compression.
    assert!(m.force(1.5, 0.3) < 0.5 * 3000.0 * 1.5);
    assert!(-m.force(-1.0, 0.3) < m.force(1.0, 0.3));
    // At zero rate the hardest current, and the force there is nothing.
    assert_eq!(m.current(123.0, 0.0, TOL), 0.3);
    assert_eq!(m.force(0.0, 1.0), 0.0);
}
