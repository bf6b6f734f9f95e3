//! The damper rule against hand-computed values (paper parameters:
//! lambda_s = 14345 N/m, f in [800, 3000] N s/m).
// Test helpers unwrap as the tests do; exact float comparisons here are the point (bit identity, exact values).
#![allow(clippy::unwrap_used, clippy::float_cmp)]

use suspctl_core::{Damper, Error, Input};

const LS: f64 = 14345.0;

fn paper() -> Damper<f64> {
    Damper::new(LS, 800.0, 3000.0).unwrap()
}

fn close(a: f64, b: f64) {
    assert!((a - b).abs() <= 1e-9 * b.abs().max(1.0), "{a} != {b}");
}

#[test]
fn second_order_inside_range() {
    // x = [0.01 m, 0.1 m/s]: lambda_s d = 143.45 N; u = -343.45 N
    // -> f* = -(-343.45 + 143.45) / 0.1 = 2000 N s/m.
    let (d, v) = (0.01, 0.1);
    close(paper().coefficient(-343.45, d, v).unwrap(), 2000.0);
}

#[test]
fn fourth_order_inside_range() {
    // x = [0.005, 0.015, -0.2, 0.1]: d = x2 - x1 = 0.01 m, v = x4 - x3 = 0.3 m/s;
    // u = -743.45 N -> f* = 600 / 0.3 = 2000 N s/m.
    let x = [0.005, 0.015, -0.2, 0.1];
    let (d, v) = (x[1] - x[0], x[3] - x[2]);
    close(d, 0.01);
    close(v, 0.3);
    close(paper().coefficient(-743.45, d, v).unwrap(), 2000.0);
}

#[test]
fn clipped_at_both_bounds() {
    let p = paper();
    // f* = -(-1000 + 143.45) / 0.1 = 8565.5 -> f_max.
    assert_eq!(p.coefficient(-1000.0, 0.01, 0.1).unwrap(), 3000.0);
    // f* = -(-300 + 143.45) / (-0.1) = -1565.5 -> f_min.
    assert_eq!(p.coefficient(-300.0, 0.01, -0.1).unwrap(), 800.0);
    // Exactly at the bounds: f* = 800 and 3000 are returned unchanged.
    close(p.coefficient(-80.0 - 143.45, 0.01, 0.1).unwrap(), 800.0);
    close(p.coefficient(-300.0 - 143.45, 0.01, 0.1).unwrap(), 3000.0);
}

#[test]
fn zero_rate_gives_f_max() {
    let p = paper();
    assert_eq!(p.coefficient(-500.0, 0.01, 0.0).unwrap(), 3000.0);
    assert_eq!(p.coefficient(500.0, -0.01, -0.0).unwrap(), 3000.0);
    let tol = Damper::<f64>::DEFAULT_RATE_TOLERANCE;
    assert_eq!(p.coefficient(-1.0, 0.0, tol).unwrap(), 3000.0);
    // Just above the tolerance the rule applies again: f* = 1 / (2 tol) -> f_max,
    // and with the opposite sign -> f_min.
    assert_eq!(p.coefficient(-1.0, 0.0, 2.0 * tol).unwrap(), 3000.0);
    assert_eq!(p.coefficient(1.0, 0.0, 2.0 * tol).unwrap(), 800.0);
}

#[test]
fn applied_force_inverts_the_rule_inside_range() {
    // -(lambda_s d + f v) with f = 2000, d = 0.01, v = 0.3: -(143.45 + 600).
    let p = paper();
    close(p.force(2000.0, 0.01, 0.3).unwrap(), -743.45);
    let f = p.coefficient(-743.45, 0.01, 0.3).unwrap();
    close(p.force(f, 0.01, 0.3).unwrap(), -743.45);
}

#[test]
fn non_finite_inputs_are_errors() {
    let p = paper();
    assert_eq!(
        p.coefficient(f64::NAN, 0.0, 0.1),
        Err(Error::NonFinite(Input::TargetForce))
    );
    assert_eq!(
        p.coefficient(0.0, f64::INFINITY, 0.1),
        Err(Error::NonFinite(Input::Deflection))
    );
    assert_eq!(
        p.coefficient(0.0, 0.0, f64::NEG_INFINITY),
        Err(Error::NonFinite(Input::DeflectionRate))
    );
    assert_eq!(
        p.coefficient(0.0, 0.0, f64::NAN),
        Err(Error::NonFinite(Input::DeflectionRate))
    );
    assert_eq!(
        p.force(f64::NAN, 0.0, 0.1),
        Err(Error::NonFinite(Input::Coefficient))
    );
    // Huge but finite inputs still give a bound, never NaN.
    assert_eq!(p.coefficient(f64::MAX, f64::MAX, 1.0).unwrap(), 800.0);
}

#[test]
fn invalid_configuration_is_rejected() {
    assert_eq!(Damper::new(LS, 3000.0, 800.0), Err(Error::BoundsReversed));
    assert_eq!(
        Damper::new(-1.0, 800.0, 3000.0),
        Err(Error::Negative(Input::SpringStiffness))
    );
    assert_eq!(
        Damper::new(LS, f64::NAN, 3000.0),
        Err(Error::NonFinite(Input::FMin))
    );
    assert_eq!(
        Damper::with_rate_tolerance(LS, 800.0, 3000.0, -1.0),
        Err(Error::Negative(Input::RateTolerance))
    );
    let msg = Error::NonFinite(Input::DeflectionRate).to_string();
    assert!(msg.contains("rate"), "{msg}");
}

#[test]
fn f32_matches_hand_values() {
    let p = Damper::new(14345.0_f32, 800.0, 3000.0).unwrap();
    let f = p.coefficient(-743.45, 0.01, 0.3).unwrap();
    assert!((f - 2000.0).abs() < 0.05, "{f}");
    assert_eq!(p.coefficient(-1.0, 0.0, 0.0).unwrap(), 3000.0);
}
