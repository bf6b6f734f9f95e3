//! Tables with the damper's valve map: the commands against the map's rule
//! applied here to the table's own estimate, the fail-safe current, the
//! accelerometer's force, refusals of a bad map section, and tables
//! without a map as before.

use super::{cdc_valve, grid, TOL};
use proptest::prelude::*;
use std::sync::{Arc, OnceLock};
use suspctl_core::table::{
    checksum, payload_len, valve_len, TableError, ValveSize, MAX_VALVE_VELOCITIES,
};
use suspctl_core::{Controller, Error, Fault, Input, Mode, Real, State, StepStatus, ValveMap};
use suspctl_design::export::{
    observer_gain, sensed_observer_gain, write_sensed_table, write_table, AlignedBytes, Design,
    Float, LoadedTable, TableRequest, ValveGrid,
};
use suspctl_design::laws::{design_ogs, Ogs, OgsSettings};
use suspctl_design::{Model, QuarterCar4, Rng, Sensor};

/// The 4th-order OGS design, made once.
fn ogs() -> &'static Ogs {
    static OGS: OnceLock<Ogs> = OnceLock::new();
    OGS.get_or_init(|| {
        let car = QuarterCar4::default();
        design_ogs(&car, &OgsSettings::defaults(&car)).unwrap()
    })
}

/// The OGS table reading the paper's sensors, with the fixture's valve map or without.
fn table(float: Float, valve: bool) -> AlignedBytes {
    let car = QuarterCar4::default();
    let l = observer_gain(&car, None, None).unwrap();
    let grid = cdc_valve();
    let map = valve.then(|| grid.map());
    let (sensors, mode) = (&Sensor::PAPER, Mode::Semiactive);
    AlignedBytes::new(
        &write_sensed_table(&car, sensors, ogs().tables(), &l, mode, float, map).unwrap(),
    )
}

/// Seeded states: the paper's x0 (m) scaled, with wheel and body
/// velocities up to 1 m/s, so the target force falls inside the map's
/// envelope at the rate as well as beyond its ends.
fn states() -> Vec<[f64; 4]> {
    let mut rng = Rng::new(0x7a1e);
    let x0 = QuarterCar4::default().x0();
    (0..400)
        .map(|k| {
            // Small deflections too: the law then stays within u_max.
            let s = rng.range(-1.0, 1.0) * if k % 2 == 0 { 0.2 } else { 1.0 };
            let mut x: [f64; 4] = core::array::from_fn(|j| x0[j] * s + 0.01 * rng.range(-1.0, 1.0));
            x[2] += rng.range(-1.0, 1.0);
            x[3] += rng.range(-1.0, 1.0);
            x
        })
        .collect()
}

/// The measurements the table reads at `x` with no innovation: `[x1 - x2, x4]`
/// (the car's `C x`, each row a single sum, so exact in either float).
fn own_y<T: Real>(x: &[T; 4]) -> [T; 2] {
    [x[0] - x[1], x[3]]
}

/// The step at estimate `x` of a table with the map and one without, and
/// the command the map's rule gives there, written out here: the law at
/// `x` saturated, `F* = -(u + lambda_s d)`, the fixture's own map (in `T`)
/// inverted at the rate; and the force the prediction then applies.
fn check_rule_at<T: Real>(with: &Controller<'_, T>, without: &Controller<'_, T>, x: [T; 4]) -> T {
    let (vs, is, fs, fail_safe) = grid::<T>();
    let map = ValveMap::new(&vs, &is, &fs, fail_safe).unwrap();
    let p = *QuarterCar4::default().params();
    let (ks, u_max) = (T::of(p.spring_stiffness), T::of(p.u_max));
    let (mut st, mut st0) = (State::<T>::default(), State::<T>::default());
    st.x_hat[..4].copy_from_slice(&x);
    st0.x_hat[..4].copy_from_slice(&x);
    let cmd = with.step(&mut st, &own_y(&x));
    let cmd0 = without.step(&mut st0, &own_y(&x));
    // The coefficient, target, region and status are the map-free table's, bit for bit.
    assert_eq!(
        (cmd.f, cmd.u_target, cmd.region, cmd.status),
        (cmd0.f, cmd0.u_target, cmd0.region, cmd0.status)
    );
    assert_eq!(cmd0.current, T::zero());
    // Deflection x2 - x1 and rate x4 - x3 (the car's rows).
    let (d, v) = (x[1] - x[0], x[3] - x[2]);
    let u = with.law().evaluate(&x).unwrap().u.max(-u_max).min(u_max);
    assert_eq!(cmd.u_target, u);
    let want = map.current(-(u + ks * d), v, T::of(TOL));
    assert_eq!(cmd.current, want, "x = {x:?}");
    assert_eq!((st.f, st.current), (cmd.f, cmd.current));
    // The prediction applies the map's force at that current: G x + H u_applied.
    let applied = -(ks * d + map.force(v, want));
    let (g, h, _, _) = with.observer_model();
    let wide = |t: T| t.to_f64().unwrap();
    for i in 0..4 {
        let terms: Vec<f64> = (0..4)
            .map(|j| wide(g[i * 4 + j]) * wide(x[j]))
            .chain([wide(h[i]) * wide(applied)])
            .collect();
        let next = terms.iter().sum::<f64>();
        let scale = 1e-12 + terms.iter().map(|t| t.abs()).sum::<f64>();
        let rel = if T::BYTES == 4 { 1e-4 } else { 1e-12 };
        assert!(
            (wide(st.x_hat[i]) - next).abs() <= rel * scale,
            "x_hat[{i}] at {x:?}"
        );
    }
    want
}

fn the_rule_in<T: Real>(float: Float) {
    let (a, b) = (table(float, true), table(float, false));
    let (with, without) = (
        Controller::<T>::from_bytes(&a).unwrap(),
        Controller::<T>::from_bytes(&b).unwrap(),
    );
    assert!(with.valve().is_some() && without.valve().is_none());
    let mut currents = Vec::new();
    for x in states() {
        currents.push(
            check_rule_at(&with, &without, x.map(T::of))
                .to_f64()
                .unwrap(),
        );
    }
    // Currents inside the range, and at both ends (the law mostly asks for
    // more force than the damper has at the rate: the hardest current, or
    // the softest when it would have to push).
    let (hard, soft) = (T::of(0.3).to_f64().unwrap(), T::of(1.6).to_f64().unwrap());
    let inside = currents.iter().filter(|&&i| hard < i && i < soft).count();
    assert!(
        inside > 10 && currents.contains(&hard) && currents.contains(&soft),
        "{inside}"
    );
    // At zero rate, and below the rate tolerance, the hardest current (the ideal damper's f_max).
    let x0 = QuarterCar4::default().x0();
    for rate in [0.0, 0.5e-6] {
        let x = [x0[0], x0[1], 0.2, 0.2 + rate].map(T::of);
        assert_eq!(check_rule_at(&with, &without, x), T::of(0.3));
    }
}

#[test]
fn a_map_table_commands_the_maps_rule_at_its_own_estimate() {
    the_rule_in::<f64>(Float::F64);
    the_rule_in::<f32>(Float::F32);
}

#[test]
fn the_fail_safe_cases_command_the_fail_safe_current() {
    let blob = table(Float::F64, true);
    let ctl = Controller::<f64>::from_bytes(&blob).unwrap();
    let mut st = State::<f64>::default();
    st.x_hat[..4].copy_from_slice(&QuarterCar4::default().x0());
    let cmd = ctl.step(&mut st, &[f64::NAN, 0.0]);
    assert_eq!(
        (cmd.status, cmd.f, cmd.current),
        (StepStatus::MeasurementFault, 3000.0, 0.6)
    );
    assert_eq!(st.current, 0.6);
    // An estimate that overflows resets, with the fail-safe current.
    st.x_hat[0] = f64::MAX;
    let cmd = ctl.step(&mut st, &[1e300, 0.0]);
    assert_eq!((cmd.status, cmd.current), (StepStatus::EstimatorReset, 0.6));
    assert_eq!(st, State::default());
    // And a good measurement is used normally again.
    let cmd = ctl.step(&mut st, &[0.01, 0.1]);
    assert!(cmd.status == StepStatus::Ok && (0.3..=1.6).contains(&cmd.current));
}

#[test]
fn an_accelerometer_reads_the_force_of_the_maps_current() {
    let car = QuarterCar4::default();
    let sensors = [
        Sensor::Deflection,
        Sensor::BodyVelocity,
        Sensor::WheelAcceleration,
    ];
    let l = sensed_observer_gain(&car, &sensors, None, None).unwrap();
    let grid = cdc_valve();
    let (mode, float) = (Mode::Semiactive, Float::F64);
    let blob = write_sensed_table(
        &car,
        &sensors,
        ogs().tables(),
        &l,
        mode,
        float,
        Some(grid.map()),
    )
    .unwrap();
    let blob = AlignedBytes::new(&blob);
    let ctl = Controller::<f64>::from_bytes(&blob).unwrap();
    let (_, _, c, dd) = ctl.observer_model();
    let (map, ks) = (grid.map(), car.params().spring_stiffness);
    let mut st = State::<f64>::default();
    st.x_hat[..4].copy_from_slice(&car.x0());
    let x = st.x_hat;
    let first = ctl.step(&mut st, &[x[0] - x[1], x[3], 0.0]);
    assert!(matches!(
        first.status,
        StepStatus::Ok | StepStatus::OutsideRegions
    ));
    // The force in force at the predicted estimate: the spring and the map at the current commanded.
    let xh = st.x_hat;
    let (d, v) = (xh[1] - xh[0], xh[3] - xh[2]);
    let by_map = -(ks * d + map.force(v, st.current));
    let by_coefficient = -(ks * d + st.f * v);
    assert!(
        (by_map - by_coefficient).abs() > 10.0,
        "{by_map} {by_coefficient}"
    );
    // Measurements that agree with that estimate and force leave it
    // uncorrected: the next prediction is G x_hat + H u, u the map's force at
    // the new current.
    let y = |u: f64| -> Vec<f64> {
        (0..3)
            .map(|i| (0..4).map(|j| c[i * 4 + j] * xh[j]).sum::<f64>() + dd[i] * u)
            .collect()
    };
    let (g, h, _, _) = ctl.observer_model();
    let mut again = st;
    let cmd = ctl.step(&mut again, &y(by_map));
    let applied = -(ks * d + map.force(v, cmd.current));
    for i in 0..4 {
        let next = h[i] * applied + (0..4).map(|j| g[i * 4 + j] * xh[j]).sum::<f64>();
        let gap = (again.x_hat[i] - next).abs();
        assert!(gap <= 1e-12 * (1.0 + next.abs()), "x_hat[{i}]: {gap}");
    }
    // Had the table read the coefficient's force, the same measurements would correct the estimate.
    let mut other = st;
    ctl.step(&mut other, &y(by_coefficient));
    let moved = (0..4)
        .map(|i| (other.x_hat[i] - again.x_hat[i]).abs())
        .fold(0.0, f64::max);
    assert!(moved > 1e-7, "{moved}");
}

/// The f64 map table with its valve section's entry `k` (a float of the
/// section after its sizes) set to `v`, the checksum made right again.
fn with_entry(blob: &[u8], k: usize, v: f64) -> AlignedBytes {
    let mut bad = blob.to_vec();
    let at = valve_section(blob) + 8 + 8 * k;
    bad[at..at + 8].copy_from_slice(&v.to_le_bytes());
    resealed(bad)
}

fn resealed(mut bad: Vec<u8>) -> AlignedBytes {
    let crc = checksum(&bad);
    bad[36..40].copy_from_slice(&crc.to_le_bytes());
    AlignedBytes::new(&bad)
}

/// Where the f64 map table's valve section starts: its length from the end.
fn valve_section(blob: &[u8]) -> usize {
    blob.len() - valve_len(8, ValveSize::new(15, 8).unwrap())
}

#[test]
fn a_bad_valve_section_is_refused_naming_the_entry() {
    let blob = table(Float::F64, true).to_vec();
    let load = |b: &AlignedBytes| Controller::<f64>::from_bytes(b).map(|_| ());
    assert_eq!(load(&AlignedBytes::new(&blob)), Ok(()));
    // The floats after the sizes: 15 velocities, 8 currents, 120 forces, the fail-safe (f64: no padding).
    let (force, fail_safe) = (15 + 8, 15 + 8 + 120);
    let cases = [
        (
            with_entry(&blob, force + 17, f64::NAN),
            Error::Entry(Input::ValveForces, 17, Fault::NonFinite),
        ),
        // Row 0 is -1.5 m/s: a positive force there pushes with the motion.
        (
            with_entry(&blob, force + 3, 500.0),
            Error::Entry(Input::ValveForces, 3, Fault::AgainstMotion),
        ),
        (
            with_entry(&blob, 5, -2.0),
            Error::Entry(Input::ValveVelocities, 5, Fault::OutOfOrder),
        ),
        (
            with_entry(&blob, 15 + 2, 0.2),
            Error::Entry(Input::ValveCurrents, 2, Fault::OutOfOrder),
        ),
        (
            with_entry(&blob, fail_safe, 5.0),
            Error::Inconsistent(Input::FailSafeCurrent),
        ),
    ];
    for (bad, why) in cases {
        let err = load(&bad).unwrap_err();
        assert_eq!(err, TableError::ValveMap(why));
        assert!(
            err.to_string()
                .starts_with("the valve map section is not a valve map: "),
            "{err}"
        );
    }
    // A row that softens with current where the others harden.
    let rows = with_entry(&blob, force + 10 * 8, 100.0);
    assert_eq!(
        load(&rows),
        Err(TableError::ValveMap(Error::Entry(
            Input::ValveForces,
            81,
            Fault::NotMonotone
        )))
    );
    // Sizes beyond the caps or not the payload's; an active table; an unknown section bit.
    let sizes = valve_section(&blob);
    for (at, v) in [
        (sizes, 65u8),
        (sizes, 1),
        (sizes, 14),
        (sizes + 4, 17),
        (sizes + 4, 7),
        (15, 0),
        (12, 3),
    ] {
        let mut bad = blob.clone();
        bad[at] = v;
        let want = if at == 12 {
            TableError::Reserved
        } else {
            TableError::BadDimensions
        };
        assert_eq!(load(&resealed(bad)), Err(want), "byte {at} = {v}");
    }
    // A flip anywhere after the sizes (which the header's check reads first), left unsealed, is the checksum's.
    for at in (sizes + 8..blob.len()).step_by(37) {
        let mut bad = blob.clone();
        bad[at] ^= 4;
        assert!(
            matches!(
                load(&AlignedBytes::new(&bad)),
                Err(TableError::Checksum { .. })
            ),
            "{at}"
        );
    }
    // A map-free table that claims a map has no section to read.
    let mut free = table(Float::F64, false).to_vec();
    free[12] = 1;
    assert_eq!(load(&resealed(free)), Err(TableError::Truncated));
}

#[test]
fn a_table_without_a_map_is_the_same_bytes_and_commands_no_current() {
    let car = QuarterCar4::default();
    let l = observer_gain(&car, None, None).unwrap();
    let free = table(Float::F32, false);
    let before = write_table(&car, ogs().tables(), &l, Mode::Semiactive, Float::F32).unwrap();
    assert_eq!(free.as_bytes(), &before[..]);
    assert_eq!(free[12], 0);
    let ctl = Controller::<f32>::from_bytes(&free).unwrap();
    assert_eq!(ctl.header().valve, None);
    let h = *Controller::<f32>::from_bytes(&table(Float::F32, true))
        .unwrap()
        .header();
    assert_eq!(h.valve, Some(ValveSize::new(15, 8).unwrap()));
    let base = payload_len(4, h.kind, 4, 2, h.regions, h.rows, h.tree);
    assert_eq!(h.payload, base + valve_len(4, h.valve.unwrap()));
    // The one path from a design: a request's map, or none.
    let design = Design::paper(ogs().clone(), Arc::new(car));
    let mut request = TableRequest::new(Float::F32);
    assert_eq!(design.table(&request).unwrap(), before);
    request.valve = Some(cdc_valve());
    assert_eq!(
        design.table(&request).unwrap(),
        table(Float::F32, true).to_vec()
    );
    let mut st = State::default();
    for x in states().iter().take(50) {
        assert_eq!(ctl.step(&mut st, &own_y(&x.map(|v| v as f32))).current, 0.0);
    }
}

#[test]
fn the_writer_refuses_a_map_it_cannot_hold() {
    let car = QuarterCar4::default();
    let l = observer_gain(&car, None, None).unwrap();
    let grid = cdc_valve();
    let active = write_sensed_table(
        &car,
        &Sensor::PAPER,
        ogs().tables(),
        &l,
        Mode::Active,
        Float::F64,
        Some(grid.map()),
    );
    assert!(active.unwrap_err().to_string().contains("active table"));
    // A linear damper F = i v on more velocities than a table holds.
    let n = MAX_VALVE_VELOCITIES + 1;
    let vs: Vec<f64> = (0..n).map(|k| k as f64 - 32.0).collect();
    let forces = vs.iter().flat_map(|&v| [800.0 * v, 3000.0 * v]).collect();
    let err = ValveGrid::new(vs, vec![800.0, 3000.0], forces, 3000.0).unwrap_err();
    assert!(err.to_string().contains("65"), "{err}");
    // And a map the core refuses, by its entry.
    let err = ValveGrid::new(
        vec![0.0, 1.0],
        vec![1.0, 2.0],
        vec![0.0, 0.0, -1.0, 2.0],
        1.0,
    )
    .unwrap_err();
    assert!(err.to_string().contains("entry 2"), "{err}");
}

#[test]
fn a_loaded_f32_map_table_steps_as_the_core_does() {
    let blob = table(Float::F32, true);
    let loaded = LoadedTable::load(&blob).unwrap();
    let ctl = Controller::<f32>::from_bytes(&blob).unwrap();
    let ys: Vec<[f64; 2]> = states().iter().map(|x| [x[0] - x[1], x[3]]).collect();
    let (mut wide, mut narrow) = (State::default(), State::<f32>::default());
    let run = loaded
        .run(
            &mut wide,
            &nalgebra::DMatrix::from_fn(ys.len(), 2, |r, c| ys[r][c]),
        )
        .unwrap();
    for (y, got) in ys.iter().zip(&run) {
        let want = ctl.step(&mut narrow, &y.map(|v| v as f32));
        assert_eq!(got.current, f64::from(want.current));
        assert_eq!((got.f, got.region), (f64::from(want.f), want.region));
    }
    assert_eq!(wide.current, f64::from(narrow.current));
}

fn valve_blobs() -> &'static [AlignedBytes; 2] {
    static BLOBS: OnceLock<[AlignedBytes; 2]> = OnceLock::new();
    BLOBS.get_or_init(|| [table(Float::F64, true), table(Float::F32, true)])
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 500, rng_seed: proptest::test_runner::RngSeed::Fixed(2029), ..ProptestConfig::default() })]

    #[test]
    fn mutated_map_tables_never_panic(at in 0usize..100_000, val in any::<u8>()) {
        let mut bad = valve_blobs()[0].to_vec();
        let sizes = valve_section(&bad);
        // Half the mutations in the valve section.
        let i = if at % 2 == 0 { sizes + at % (bad.len() - sizes) } else { at % bad.len() };
        bad[i] = val;
        let _ = Controller::<f64>::from_bytes(&resealed(bad));
    }

    #[test]
    fn arbitrary_measurements_give_currents_in_the_maps_range(
        ys in proptest::collection::vec((any::<f64>(), any::<f64>()), 1..40),
        x0 in proptest::collection::vec(-1e3f64..1e3, 4),
    ) {
        let ctl = Controller::<f32>::from_bytes(&valve_blobs()[1]).unwrap();
        let mut st = State::<f32>::default();
        for (s, x) in st.x_hat.iter_mut().zip(&x0) {
            *s = *x as f32;
        }
        for (a, b) in ys {
            let cmd = ctl.step(&mut st, &[a as f32, b as f32]);
            prop_assert!((0.3..=1.6).contains(&cmd.current), "{:?}", cmd);
            // (An estimate that overflows in a fault's prediction resets on the next step, map or not.)
        }
    }
}
