//! The simulator against closed forms and its own contract (bounds, records).
// Test helpers unwrap as the tests do; exact float comparisons here are the point (bit identity, exact values).
#![allow(clippy::unwrap_used, clippy::float_cmp)]

use nalgebra::DMatrix;
use suspctl_core::table::Sensor;
use suspctl_core::{Controller, Mode};
use suspctl_design::export::{sensed_observer_gain, write_sensed_table, AlignedBytes, Float};
use suspctl_design::laws::{design_ogs, ClippedLqr, OgsSettings, Passive};
use suspctl_design::sim::{simulate, simulate_table};
use suspctl_design::{DesignError, Model, Params, QuarterCar2, QuarterCar4};

#[test]
fn semiactive_passive_matches_damped_oscillator() {
    // 2nd order with constant f: M x'' + f x' + k x = 0, underdamped closed form.
    let car = QuarterCar2::default();
    let (ms, k, f) = (288.90_f64, 14345.0_f64, 1500.0_f64);
    let x0 = [0.01, 0.1];
    let tr = simulate(
        &car,
        &Passive::new(f).unwrap(),
        &x0,
        200,
        Mode::Semiactive,
        None,
    )
    .unwrap();
    let sigma = f / (2.0 * ms);
    let wd = (k / ms - sigma * sigma).sqrt();
    let (c1, c2) = (x0[0], (x0[1] + sigma * x0[0]) / wd);
    for (t, x) in tr.t.iter().zip(&tr.x) {
        let e = (-sigma * t).exp();
        let pos = e * (c1 * (wd * t).cos() + c2 * (wd * t).sin());
        assert!((x[0] - pos).abs() < 1e-12, "t={t}: {} vs {pos}", x[0]);
    }
    assert!(tr.f.unwrap().iter().all(|&v| v == f));
}

#[test]
fn lqr_force_and_coefficient_stay_in_bounds() {
    let q4 = DMatrix::from_diagonal(&nalgebra::dvector![1e11, 1e11, 1e9, 1e9]);
    let car = QuarterCar4::default();
    let law = ClippedLqr::design(&car, &q4, &DMatrix::from_element(1, 1, 1.0)).unwrap();
    for mode in Mode::ALL {
        let tr = simulate(&car, &law, &car.x0(), 300, mode, None).unwrap();
        assert_eq!(tr.x.len(), 301);
        assert_eq!(tr.u_target.len(), 300);
        // The target is the unclipped LQR force of the recorded state.
        for (x, u) in tr.x.iter().zip(&tr.u_target) {
            let lqr: f64 = -law.k().iter().zip(x).map(|(k, x)| k * x).sum::<f64>();
            assert!((u - lqr).abs() <= 1e-9 * lqr.abs().max(1.0), "{mode:?}");
        }
        match &tr.f {
            None => {
                assert_eq!(mode, Mode::Active);
                // Active: the target saturated at u_max is what the plant gets.
                for (a, u) in tr.u_applied.iter().zip(&tr.u_target) {
                    assert_eq!(*a, u.clamp(-3000.0, 3000.0));
                }
            }
            Some(f) => {
                assert_ne!(mode, Mode::Active);
                // Semiactive: f in range, and the force applied at the sample start
                // is the spring-plus-damper force -(k_s d + f v) of the state.
                for ((x, fk), a) in tr.x.iter().zip(f).zip(&tr.u_applied) {
                    assert!((800.0..=3000.0).contains(fk), "{mode:?}: f = {fk}");
                    let (d, v) = (x[1] - x[0], x[3] - x[2]);
                    let force = -(14345.0 * d + fk * v);
                    assert!(
                        (a - force).abs() <= 1e-9 * force.abs().max(1.0),
                        "{mode:?}: {a} vs {force}"
                    );
                }
            }
        }
    }
    // Active: the clipped LQR saturates at the start (|K x0| > u_max) and settles.
    let tr = simulate(&car, &law, &car.x0(), 300, Mode::Active, None).unwrap();
    assert!(tr.u_target[0].abs() > 3000.0);
    assert_eq!(tr.u_applied[0].abs(), 3000.0);
    assert!(tr.x.last().unwrap().iter().all(|v| v.abs() < 1e-3));
}

#[test]
fn semiactive_force_held_step_matches_zoh() {
    let car = QuarterCar2::default();
    let (g, h) = car.discretize().unwrap();
    let tr = simulate(
        &car,
        &Passive::new(1000.0).unwrap(),
        &[0.01, 0.1],
        1,
        Mode::SemiactiveForceHeld,
        None,
    )
    .unwrap();
    let u = -(14345.0 * 0.01 + 1000.0 * 0.1);
    assert!((tr.u_applied[0] - u).abs() < 1e-12);
    let x1 = &g * DMatrix::from_column_slice(2, 1, &[0.01, 0.1]) + &h * u;
    assert!((tr.x[1][0] - x1[0]).abs() < 1e-15 && (tr.x[1][1] - x1[1]).abs() < 1e-15);
}

#[test]
fn simulate_rejects_bad_input() {
    let car = QuarterCar2::default();
    let p = Passive::new(1500.0).unwrap();
    assert!(matches!(
        simulate(&car, &p, &[0.0; 3], 10, Mode::Active, None),
        Err(DesignError::Shape { name: "x0", .. })
    ));
    assert!(matches!(
        simulate(&car, &p, &[f64::NAN, 0.0], 10, Mode::Active, None),
        Err(DesignError::NonFinite { name: "x0" })
    ));
    assert!(matches!(
        simulate(&car, &p, &[0.0, 0.0], 0, Mode::Active, None),
        Err(DesignError::Invalid { name: "steps", .. })
    ));
    let bad = Passive::new(100.0).unwrap();
    assert!(matches!(
        simulate(&car, &bad, &[0.0, 0.0], 10, Mode::Semiactive, None),
        Err(DesignError::Invalid { .. })
    ));
    let params = Params {
        body_mass: -1.0,
        ..Params::default()
    };
    assert!(matches!(
        QuarterCar2::new(params),
        Err(DesignError::Invalid {
            name: "body_mass",
            ..
        })
    ));
}

/// The paper's OGS of `model` as an f64 table reading `sensors`.
fn ogs_table(model: &dyn Model, sensors: &[Sensor]) -> Vec<u8> {
    let ogs = design_ogs(model, &OgsSettings::defaults(model)).unwrap();
    let l = sensed_observer_gain(model, sensors, None, None).unwrap();
    write_sensed_table(
        model,
        sensors,
        ogs.tables(),
        &l,
        Mode::Semiactive,
        Float::F64,
        None,
    )
    .unwrap()
}

#[test]
fn a_table_runs_on_another_car_but_not_on_another_kind_of_model() {
    let paper = [Sensor::Deflection, Sensor::BodyVelocity];
    let (car4, car2) = (QuarterCar4::default(), QuarterCar2::default());
    let heavy = QuarterCar4::new(Params {
        body_mass: 1.25 * car4.params.body_mass,
        ..car4.params
    })
    .unwrap();
    let blob = AlignedBytes::new(&ogs_table(&car4, &paper));
    let ctl = Controller::<f64>::from_bytes(&blob).unwrap();
    // The sensors read the plant, the table keeps its model: the heavier body runs, and moves otherwise.
    let x0 = car4.x0();
    let (a, b) = (
        simulate_table(&car4, &ctl, &x0, 50, None).unwrap(),
        simulate_table(&heavy, &ctl, &x0, 50, None).unwrap(),
    );
    assert_ne!(a.x, b.x);
    // y is what the step read: the plant's C x at each sample (exact: no accelerometer).
    let c = heavy.c();
    assert_eq!(b.y.len(), 50);
    for (y, x) in b.y.iter().zip(&b.x) {
        let cx = &c * DMatrix::from_column_slice(4, 1, x);
        assert!(y.iter().zip(cx.iter()).all(|(a, b)| (a - b).abs() <= 1e-12));
    }
    // A law's run has no table readings.
    let law = simulate(
        &heavy,
        &Passive::new(1500.0).unwrap(),
        &x0,
        5,
        Mode::Semiactive,
        None,
    );
    assert!(law.unwrap().y.is_empty());
    // The 2nd-order table's deflection is the body position: the force moves it the other way.
    let blob2 = AlignedBytes::new(&ogs_table(&car2, &paper));
    let ctl2 = Controller::<f64>::from_bytes(&blob2).unwrap();
    let refused = |r: Result<_, DesignError>| match r {
        Err(DesignError::Invalid {
            name: "table",
            reason,
        }) => reason,
        other => panic!("not refused by the table's name: {other:?}"),
    };
    let why = refused(simulate_table(&car4, &ctl2, &x0, 5, None));
    assert!(
        why.contains("deflection") && why.contains("2-state"),
        "{why}"
    );
    refused(simulate_table(&car2, &ctl, &car2.x0(), 5, None));
    // A wheel accelerometer cannot be read without a wheel.
    let wheel = [
        Sensor::Deflection,
        Sensor::BodyVelocity,
        Sensor::WheelAcceleration,
    ];
    let blob3 = AlignedBytes::new(&ogs_table(&car4, &wheel));
    let ctl3 = Controller::<f64>::from_bytes(&blob3).unwrap();
    simulate_table(&heavy, &ctl3, &x0, 5, None).unwrap();
    let why = refused(simulate_table(&car2, &ctl3, &car2.x0(), 5, None));
    assert!(why.contains("wheel_acceleration"), "{why}");
}
