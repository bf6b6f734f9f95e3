//! The simulator on a road, and the semiactive reference laws, against
//! closed forms and identities.
// Test helpers unwrap as the tests do; exact float comparisons here are the point (bit identity, exact values).
#![allow(clippy::unwrap_used, clippy::float_cmp)]

use std::cell::RefCell;
use suspctl_core::Mode;
use suspctl_design::laws::{
    Action, ClippedLqr, ControlLaw, Demand, Passive, Semiactive, SemiactiveKind, Sensors,
};
use suspctl_design::sim::simulate;
use suspctl_design::{DesignError, Model, QuarterCar2, QuarterCar4, QuarterCar4Ride, Result};

#[test]
fn a_flat_road_changes_no_bit() {
    let car = QuarterCar4::default();
    let lqr = ClippedLqr::new(nalgebra::DMatrix::from_row_slice(
        1,
        4,
        &[1e4, -1e4, 10.0, 500.0],
    ))
    .unwrap();
    let sky = Semiactive::new(&car, SemiactiveKind::Skyhook { c_sky: 2000.0 }).unwrap();
    for (law, mode) in [
        (&lqr as &dyn ControlLaw, Mode::Active),
        (&sky, Mode::Semiactive),
        (&sky, Mode::SemiactiveForceHeld),
    ] {
        let flat = simulate(&car, law, &car.x0(), 300, mode, None).unwrap();
        let mut zeros = simulate(&car, law, &car.x0(), 300, mode, Some(&[0.0; 301])).unwrap();
        // One road sample per period: the road samples are the controller samples.
        assert_eq!(
            (&zeros.x_fine, &zeros.u_fine),
            (&zeros.x, &zeros.u_applied),
            "{mode:?}"
        );
        (zeros.x_fine, zeros.u_fine) = (Vec::new(), Vec::new());
        assert_eq!(flat, zeros, "{mode:?}");
    }
}

#[test]
fn on_a_raised_road_the_car_rests_on_it() {
    // Closed form: with the road held at r0 the rest state is x_w = x_s = r0, v = 0.
    let car = QuarterCar4::default();
    for per_period in [1, 3] {
        let road = vec![0.03; 1000 * per_period + 1];
        let tr = simulate(
            &car,
            &Passive::new(1500.0).unwrap(),
            &[0.0; 4],
            1000,
            Mode::Semiactive,
            Some(&road),
        )
        .unwrap();
        let last = tr.x.last().unwrap();
        for (got, want) in last.iter().zip([0.03, 0.03, 0.0, 0.0]) {
            assert!((got - want).abs() < 1e-7, "{last:?}");
        }
    }
}

#[test]
fn a_ramp_road_is_the_same_on_any_grid() {
    // A road linear in time is exactly linear between samples on every grid,
    // so 1 and 4 road samples per period must give the same states.
    let car = QuarterCar4::default();
    let dt = car.params.sample_time;
    let ramp = |k: usize| {
        (0..=200 * k)
            .map(|i| 0.05 * i as f64 * dt / k as f64)
            .collect::<Vec<_>>()
    };
    for mode in [Mode::Active, Mode::Semiactive, Mode::SemiactiveForceHeld] {
        let law = Passive::new(1200.0).unwrap();
        let (a, b) = (
            simulate(&car, &law, &[0.0; 4], 200, mode, Some(&ramp(1))).unwrap(),
            simulate(&car, &law, &[0.0; 4], 200, mode, Some(&ramp(4))).unwrap(),
        );
        for (xa, xb) in a.x.iter().zip(&b.x) {
            for (p, q) in xa.iter().zip(xb) {
                assert!(
                    (p - q).abs() <= 1e-12 + 1e-9 * q.abs(),
                    "{mode:?}: {xa:?} vs {xb:?}"
                );
            }
        }
    }
}

#[test]
fn road_inputs_are_checked() {
    let (car2, car4) = (QuarterCar2::default(), QuarterCar4::default());
    let p = Passive::new(1500.0).unwrap();
    assert!(matches!(
        simulate(&car2, &p, &[0.0; 2], 10, Mode::Semiactive, Some(&[0.0; 11])),
        Err(DesignError::Invalid { name: "road", .. })
    ));
    for bad in [10, 12, 25] {
        assert!(
            matches!(
                simulate(
                    &car4,
                    &p,
                    &[0.0; 4],
                    10,
                    Mode::Semiactive,
                    Some(&vec![0.0; bad])
                ),
                Err(DesignError::Shape { name: "road", .. })
            ),
            "{bad}"
        );
    }
    let mut nan = [0.0; 11];
    nan[4] = f64::NAN;
    assert!(matches!(
        simulate(&car4, &p, &[0.0; 4], 10, Mode::Semiactive, Some(&nan)),
        Err(DesignError::NonFinite { name: "road" })
    ));
}

/// What a [`Recorder`] saw at one call: (body acceleration m/s^2, y, y of the sample before).
type Seen = (f64, Vec<f64>, Vec<f64>);

/// A passive law that records the body acceleration the simulator measures.
struct Recorder {
    f: f64,
    seen: RefCell<Vec<Seen>>,
}

impl ControlLaw for Recorder {
    fn demand(&self, _x: &[f64]) -> Result<Demand> {
        Ok(Demand {
            action: Action::Coefficient(self.f),
            region: 0,
        })
    }
    fn demand_sensed(&self, x: &[f64], s: &Sensors) -> Result<Demand> {
        self.seen
            .borrow_mut()
            .push((s.a_body, s.y.to_vec(), s.y_before.to_vec()));
        self.demand(x)
    }
}

#[test]
fn the_sensors_read_y_and_the_force_of_the_previous_sample() {
    // Newton: M_s a_s = -(k_s d + f v) with the coefficient still acting (f_min before the
    // first); y = [x1 - x2, x4] now and one sample before (now, at the first).
    let car = QuarterCar4::default();
    let p = car.params;
    let law = Recorder {
        f: 2500.0,
        seen: RefCell::new(Vec::new()),
    };
    let road: Vec<f64> = (0..=100).map(|i| 0.02 * (i as f64 * 0.3).sin()).collect();
    let tr = simulate(&car, &law, &car.x0(), 100, Mode::Semiactive, Some(&road)).unwrap();
    for (k, (a, y, y_before)) in law.seen.borrow().iter().enumerate() {
        let x = &tr.x[k];
        let prev = &tr.x[k.saturating_sub(1)];
        assert_eq!(
            (y.clone(), y_before.clone()),
            (vec![x[0] - x[1], x[3]], vec![prev[0] - prev[1], prev[3]])
        );
        let (d, v) = (x[1] - x[0], x[3] - x[2]);
        let f = if k == 0 { p.f_min } else { law.f };
        let want = -(p.spring_stiffness * d + f * v) / p.body_mass;
        assert!(
            (a - want).abs() <= 1e-9 * want.abs().max(1.0),
            "k = {k}: {a} vs {want}"
        );
    }
}

#[test]
fn reference_laws_follow_their_rules() {
    let car = QuarterCar4::default();
    let (lo, hi) = (car.params.f_min, car.params.f_max);
    let law = |kind| Semiactive::new(&car, kind).unwrap();
    // (v = deflection rate, v_s = body velocity, a_s = body acceleration) -> coefficient
    let sky = law(SemiactiveKind::Skyhook { c_sky: 2000.0 });
    assert_eq!(sky.coefficient(0.1, 0.15, 0.0), 3000.0_f64.min(hi)); // 2000 * 0.15 / 0.1 = 3000
    assert_eq!(sky.coefficient(0.2, 0.15, 0.0), 1500.0);
    assert_eq!(sky.coefficient(0.2, -0.15, 0.0), lo); // sky force would pull: the damper cannot
    assert_eq!(sky.coefficient(0.2, 0.01, 0.0), lo); // 100 N s/m wanted, clipped up
    let ground = law(SemiactiveKind::Groundhook { c_ground: 2000.0 });
    // v_w = v_s - v = -0.1: wanted force on the wheel +200 N = f v -> f = 2000
    assert_eq!(ground.coefficient(0.1, 0.0, 0.0), 2000.0);
    let hybrid = law(SemiactiveKind::Hybrid {
        c_sky: 2000.0,
        c_ground: 2000.0,
        alpha: 0.5,
    });
    // 0.5 * 2000 * 0.1 - 0.5 * 2000 * (0.1 - 0.1) = 100 N at v = 0.1 -> 1000
    assert_eq!(hybrid.coefficient(0.1, 0.1, 0.0), 1000.0);
    let two = law(SemiactiveKind::SkyhookTwoState);
    assert_eq!(
        (
            two.coefficient(0.1, 0.2, 0.0),
            two.coefficient(-0.1, 0.2, 0.0)
        ),
        (hi, lo)
    );
    let add = law(SemiactiveKind::Add);
    assert_eq!(
        (
            add.coefficient(0.1, 0.0, 1.0),
            add.coefficient(0.1, 0.0, -1.0)
        ),
        (hi, lo)
    );
    let mixed = law(SemiactiveKind::MixedShAdd { crossover: 10.0 });
    // |a_s| = 5 < 10 |v_s| = 10: skyhook's rule (v_s v > 0), else ADD's (a_s v > 0)
    assert_eq!(mixed.coefficient(0.1, 1.0, -5.0), hi);
    assert_eq!(mixed.coefficient(0.1, 0.1, -5.0), lo);
    for bad in [
        SemiactiveKind::Skyhook { c_sky: -1.0 },
        SemiactiveKind::Hybrid {
            c_sky: 1.0,
            c_ground: 1.0,
            alpha: 2.0,
        },
        SemiactiveKind::MixedShAdd { crossover: 0.0 },
    ] {
        assert!(
            matches!(Semiactive::new(&car, bad), Err(DesignError::Invalid { .. })),
            "{bad:?}"
        );
    }
    assert!(matches!(
        add.demand(&[0.0; 4]),
        Err(DesignError::Invalid { name: "law", .. })
    ));
}

#[test]
fn a_sensor_law_differentiates_the_deflection_sensor() {
    // y[0] = x1 - x2 = -d: from y[0] = -0.010 to -0.012 over 0.01 s the rate is +0.2 m/s;
    // skyhook with v_s = 0.15 wants 2000 * 0.15 = 300 N = f * 0.2 -> f = 1500.
    let car = QuarterCar4::default();
    let sky = Semiactive::new(&car, SemiactiveKind::Skyhook { c_sky: 2000.0 }).unwrap();
    let s = Sensors {
        y: &[-0.012, 0.15],
        y_before: &[-0.010, 0.15],
        a_body: 0.0,
        dt: 0.01,
    };
    match sky.demand_sensed(&[0.0; 4], &s).unwrap().action {
        Action::Coefficient(f) => assert!((f - 1500.0).abs() < 1e-9, "{f}"),
        other => panic!("{other:?}"),
    }
    // The 2nd-order model reads the deflection with the other sign: y[0] = x1 = d.
    let sky2 = Semiactive::new(
        &QuarterCar2::default(),
        SemiactiveKind::Skyhook { c_sky: 2000.0 },
    )
    .unwrap();
    let s2 = Sensors {
        y: &[0.012, 0.15],
        y_before: &[0.010, 0.15],
        a_body: 0.0,
        dt: 0.01,
    };
    match sky2.demand_sensed(&[0.0; 2], &s2).unwrap().action {
        Action::Coefficient(f) => assert!((f - 1500.0).abs() < 1e-9, "{f}"),
        other => panic!("{other:?}"),
    }
}

/// Body acceleration (m/s^2), dynamic tyre load (N) and travel (m) per sample
/// of a run, from the model's own rows (the road read at the sample starts).
fn ride_outputs(
    model: &dyn Model,
    tr: &suspctl_design::sim::Trajectory,
    road: &[f64],
) -> Vec<[f64; 3]> {
    let sub = (road.len() - 1) / tr.u_applied.len();
    let (l, g) = model.tyre_load().unwrap();
    let (cd, _) = model.deflection_rows();
    let dot = |row: &nalgebra::DMatrix<f64>, x: &[f64]| {
        row.iter().zip(x).map(|(a, b)| a * b).sum::<f64>()
    };
    tr.u_applied
        .iter()
        .enumerate()
        .map(|(k, u)| {
            [
                u / model.params().body_mass,
                dot(&l, &tr.x[k]) + g * road[k * sub],
                dot(&cd, &tr.x[k]),
            ]
        })
        .collect()
}

#[test]
fn ride_coordinates_are_the_same_physics_on_any_road() {
    // The ride model's state is a fixed map of the absolute one and the road, so on
    // one road both give the same acceleration, tyre load and travel, and the map holds.
    let (abs, ride) = (QuarterCar4::default(), QuarterCar4Ride::default());
    let mut rng = suspctl_design::Rng::new(26);
    let sky = (
        Semiactive::new(&abs, SemiactiveKind::Skyhook { c_sky: 2500.0 }).unwrap(),
        Semiactive::new(&ride, SemiactiveKind::Skyhook { c_sky: 2500.0 }).unwrap(),
    );
    let add = (
        Semiactive::new(&abs, SemiactiveKind::Add).unwrap(),
        Semiactive::new(&ride, SemiactiveKind::Add).unwrap(),
    );
    let passive = Passive::new(1500.0).unwrap();
    for per_period in [1, 4] {
        // A rough random road: a random walk of 5 mm steps per sample plus a 40 mm bump.
        let mut r = 0.0;
        let road: Vec<f64> = (0..=400 * per_period)
            .map(|i| {
                r += 0.005 * rng.normal() / (per_period as f64).sqrt();
                r + if (100 * per_period..120 * per_period).contains(&i) {
                    0.04
                } else {
                    0.0
                }
            })
            .collect();
        let x0 = [0.01, -0.02, 0.3, -0.1];
        let z0 = QuarterCar4Ride::from_absolute(&x0, road[0]);
        let cases: [(&dyn ControlLaw, &dyn ControlLaw, Mode); 4] = [
            (&passive, &passive, Mode::Semiactive),
            (&sky.0, &sky.1, Mode::Semiactive),
            (&sky.0, &sky.1, Mode::SemiactiveForceHeld),
            (&add.0, &add.1, Mode::Semiactive),
        ];
        for (la, lr, mode) in cases {
            let ta = simulate(&abs, la, &x0, 400, mode, Some(&road)).unwrap();
            let tz = simulate(&ride, lr, &z0, 400, mode, Some(&road)).unwrap();
            for k in 0..=400 {
                let want = QuarterCar4Ride::from_absolute(
                    &ta.x[k].clone().try_into().unwrap(),
                    road[k * per_period],
                );
                for (z, w) in tz.x[k].iter().zip(want) {
                    assert!(
                        (z - w).abs() <= 1e-9 * (1.0 + w.abs()),
                        "{mode:?} k {k}: {:?} vs {want:?}",
                        tz.x[k]
                    );
                }
            }
            for (a, z) in ride_outputs(&abs, &ta, &road)
                .iter()
                .zip(ride_outputs(&ride, &tz, &road))
            {
                for (p, q) in a.iter().zip(z) {
                    assert!(
                        (p - q).abs() <= 1e-9 * (1.0 + p.abs()),
                        "{mode:?}: {a:?} vs {z:?}"
                    );
                }
            }
        }
    }
}

#[test]
fn a_semiactive_law_by_name_needs_its_gains_and_no_others() {
    use suspctl_design::laws::{SemiactiveGains, SemiactiveKind};
    let all = SemiactiveGains {
        c_sky: Some(2500.0),
        c_ground: Some(1000.0),
        alpha: Some(0.5),
        crossover: Some(8.0),
    };
    // Each kind's own gains, written out from the enum's definition.
    let own = |name: &str| match name {
        "skyhook" => vec!["c_sky"],
        "groundhook" => vec!["c_ground"],
        "hybrid" => vec!["c_sky", "c_ground", "alpha"],
        "mixed_sh_add" => vec!["crossover"],
        _ => vec![],
    };
    let only = |names: &[&str]| SemiactiveGains {
        c_sky: all.c_sky.filter(|_| names.contains(&"c_sky")),
        c_ground: all.c_ground.filter(|_| names.contains(&"c_ground")),
        alpha: all.alpha.filter(|_| names.contains(&"alpha")),
        crossover: all.crossover.filter(|_| names.contains(&"crossover")),
    };
    let named = |r: Result<SemiactiveKind>| match r {
        Err(DesignError::Invalid { name, .. }) => name,
        other => panic!("expected an Invalid error, got {other:?}"),
    };
    for name in SemiactiveKind::NAMES {
        let needs = own(name);
        let k = SemiactiveKind::from_name(name, only(&needs)).unwrap();
        assert_eq!(k.name(), name);
        assert_eq!(k.gains(), only(&needs));
        for (i, missing) in needs.iter().enumerate() {
            let fewer: Vec<&str> = needs.iter().copied().filter(|n| n != missing).collect();
            assert_eq!(
                named(SemiactiveKind::from_name(name, only(&fewer))),
                *missing,
                "{name} {i}"
            );
        }
        for extra in ["c_sky", "c_ground", "alpha", "crossover"] {
            if !needs.contains(&extra) {
                let more: Vec<&str> = needs.iter().copied().chain([extra]).collect();
                assert_eq!(
                    named(SemiactiveKind::from_name(name, only(&more))),
                    extra,
                    "{name}"
                );
            }
        }
    }
    assert_eq!(named(SemiactiveKind::from_name("skyhok", all)), "kind");
}

#[test]
fn accelerometers_by_name_follow_the_paper_sensors_each_once() {
    use suspctl_design::laws::ride::Accelerometers;
    use suspctl_design::Sensor;
    let paper: Vec<&'static str> = Sensor::PAPER.iter().map(|s| s.name()).collect();
    let with = |extra: &[&'static str]| -> Vec<&'static str> {
        paper.iter().copied().chain(extra.iter().copied()).collect()
    };
    let a = |body, wheel| Accelerometers { body, wheel };
    assert_eq!(
        Accelerometers::from_names(&with(&[])).unwrap(),
        a(false, false)
    );
    assert_eq!(
        Accelerometers::from_names(&with(&["body_acceleration"])).unwrap(),
        a(true, false)
    );
    assert_eq!(
        Accelerometers::from_names(&with(&["wheel_acceleration", "body_acceleration"])).unwrap(),
        a(true, true)
    );
    let bad: [Vec<&'static str>; 4] = [
        with(&["body_acceleration", "body_acceleration"]),
        with(&["tyre_load"]),
        paper[..1].to_vec(),
        paper.iter().rev().copied().collect(),
    ];
    for names in bad {
        match Accelerometers::from_names(&names) {
            Err(DesignError::Invalid { name, .. }) => assert_eq!(name, "sensors"),
            other => panic!("{names:?}: {other:?}"),
        }
    }
}
