//! Tables: round trip through the core's zero-copy reader, rejection of
//! every corruption, and a property suite over arbitrary bytes and inputs.
//! The explicit MPC's kind-3 tables are in `empc.rs`.
// Test helpers unwrap as the tests do; exact float comparisons here are the point (bit identity, exact values).
#![allow(clippy::unwrap_used, clippy::float_cmp)]

mod empc;

use nalgebra::DVector;
use proptest::prelude::*;
use std::sync::OnceLock;
use suspctl_core::table::TableError;
use suspctl_core::table::{checksum, padded, Sensor, HEADER, MAX_STATES};
use suspctl_core::{Controller, Mode, State, StepStatus};
use suspctl_design::export::{
    observer_gain, rust_source, sensed_observer_gain, write_sensed_table, write_table,
    AlignedBytes, Float,
};
use suspctl_design::laws::empc::{design_empc, EmpcSettings, EmpcTables, OnlineSettings, Terminal};
use suspctl_design::laws::{design_dvsc, design_ogs, DvscSettings, DvscTime, OgsSettings};
use suspctl_design::{Model, QuarterCar2, QuarterCar4};

/// The explicit MPCs of B2-N5-T1 and B4-N3-T0 in on-line form, designed once.
fn empc_online() -> &'static [(usize, std::sync::Arc<EmpcTables>)] {
    static ONLINE: OnceLock<Vec<(usize, std::sync::Arc<EmpcTables>)>> = OnceLock::new();
    ONLINE.get_or_init(|| {
        let (car2, car4) = (QuarterCar2::default(), QuarterCar4::default());
        [
            (&car2 as &dyn Model, 5, Terminal::LqrInvariant),
            (&car4, 3, Terminal::None),
        ]
        .into_iter()
        .map(|(model, n, t)| {
            (
                model.order(),
                design_empc(model, &EmpcSettings::benchmark(model, n, t), &mut |_| {})
                    .unwrap()
                    .online(&OnlineSettings::default())
                    .unwrap(),
            )
        })
        .collect()
    })
}

fn model_of(order: usize) -> Box<dyn Model> {
    if order == 2 {
        Box::new(QuarterCar2::default())
    } else {
        Box::new(QuarterCar4::default())
    }
}

fn paper_tables(float: Float) -> Vec<(String, Box<dyn Model>, Vec<u8>)> {
    let mut out = Vec::new();
    let models: Vec<Box<dyn Model>> = vec![
        Box::new(QuarterCar2::default()),
        Box::new(QuarterCar4::default()),
    ];
    for model in models {
        let n = model.order();
        let l = observer_gain(model.as_ref(), None, None).unwrap();
        let ogs = design_ogs(model.as_ref(), &OgsSettings::defaults(model.as_ref())).unwrap();
        let dvsc = design_dvsc(
            model.as_ref(),
            &DvscSettings::paper(model.as_ref(), DvscTime::Discrete).unwrap(),
        )
        .unwrap();
        let a = write_table(model.as_ref(), ogs.tables(), &l, Mode::Semiactive, float).unwrap();
        let b = write_table(model.as_ref(), dvsc.tables(), &l, Mode::Active, float).unwrap();
        out.push((format!("ogs{n}"), model, a));
        let model: Box<dyn Model> = if n == 2 {
            Box::new(QuarterCar2::default())
        } else {
            Box::new(QuarterCar4::default())
        };
        out.push((format!("dvsc{n}"), model, b));
    }
    for (order, online) in empc_online() {
        let model = model_of(*order);
        let l = observer_gain(model.as_ref(), None, None).unwrap();
        let t = write_table(model.as_ref(), online.tables(), &l, Mode::Semiactive, float).unwrap();
        out.push((format!("empc{order}"), model, t));
    }
    out
}

#[test]
fn round_trip_gives_the_design_law() {
    for (name, model, blob) in paper_tables(Float::F64)
        .into_iter()
        .filter(|t| !t.0.starts_with("empc"))
    {
        let buf = AlignedBytes::new(&blob);
        let ctl = Controller::<f64>::from_bytes(&buf).unwrap();
        let n = model.order();
        let c = model.c();
        // With a perfect prediction the innovation is zero and the law sees x itself.
        let x0 = model.x0();
        for scale in [1.0, 0.5, 0.1, 0.01] {
            let x: Vec<f64> = x0.iter().map(|v| v * scale).collect();
            let y = &c * DVector::from_column_slice(&x);
            let mut st = State::<f64>::default();
            st.x_hat[..n].copy_from_slice(&x);
            let cmd = ctl.step(&mut st, &[y[0], y[1]]);
            let e = ctl.law().evaluate(&x).unwrap();
            assert_eq!(cmd.u_target, e.u.clamp(-3000.0, 3000.0), "{name}");
            assert!((800.0..=3000.0).contains(&cmd.f));
            assert!(
                cmd.region >= 1 && cmd.status == StepStatus::Ok,
                "{name} {cmd:?}"
            );
        }
    }
}

#[test]
fn observer_converges_in_closed_loop() {
    // Plant: exact ZOH of the 4th-order model; controller from x_hat = 0.
    let model = QuarterCar4::default();
    let (g, h) = model.discretize().unwrap();
    let c = model.c();
    let l = observer_gain(&model, None, None).unwrap();
    let dvsc = design_dvsc(
        &model,
        &DvscSettings::paper(&model, DvscTime::Discrete).unwrap(),
    )
    .unwrap();
    let blob = write_table(&model, dvsc.tables(), &l, Mode::Active, Float::F64).unwrap();
    let buf = AlignedBytes::new(&blob);
    let ctl = Controller::<f64>::from_bytes(&buf).unwrap();
    let mut x = DVector::from_vec(model.x0());
    let mut st = State::<f64>::default();
    let mut first_err = None;
    for k in 0..400 {
        let y = &c * &x;
        let xh = DVector::from_column_slice(&st.x_hat[..4]);
        let err = (&x - xh).norm();
        first_err.get_or_insert(err);
        let cmd = ctl.step(&mut st, &[y[0], y[1]]);
        assert!(cmd.u_target.abs() <= 3000.0, "step {k}");
        x = &g * &x + &h * cmd.u_target;
    }
    let xh = DVector::from_column_slice(&st.x_hat[..4]);
    assert!(
        (&x - xh).norm() < 1e-6 * first_err.unwrap(),
        "estimate did not converge"
    );
    assert!(x.norm() < 1e-3, "loop did not settle: {x}");
}

#[test]
fn every_truncation_is_rejected() {
    for (name, _, blob) in paper_tables(Float::F32).into_iter().take(2) {
        let buf = AlignedBytes::new(&blob);
        for len in 0..blob.len() {
            let r = Controller::<f32>::from_bytes(&buf[..len]);
            assert!(r.is_err(), "{name}: truncation at {len} accepted");
            if len >= HEADER {
                assert_eq!(r.err(), Some(TableError::Truncated), "{name} at {len}");
            }
        }
        // One byte too many is rejected too.
        let mut long = blob.clone();
        long.push(0);
        let buf = AlignedBytes::new(&long);
        assert_eq!(
            Controller::<f32>::from_bytes(&buf).err(),
            Some(TableError::TrailingBytes)
        );
    }
}

#[test]
fn every_header_byte_change_is_rejected() {
    for (name, _, blob) in paper_tables(Float::F64) {
        for at in 0..HEADER {
            for delta in [1u8, 0x80] {
                let mut bad = blob.clone();
                bad[at] = bad[at].wrapping_add(delta);
                let buf = AlignedBytes::new(&bad);
                let r = Controller::<f64>::from_bytes(&buf);
                assert!(r.is_err(), "{name}: header byte {at} + {delta} accepted");
            }
        }
    }
}

#[test]
fn every_payload_bit_flip_is_rejected() {
    for (name, _, blob) in paper_tables(Float::F32) {
        // Exhaustive for the small 2nd-order tables, every 61st byte otherwise.
        let stride = if blob.len() < 4096 { 1 } else { 61 };
        for at in (HEADER..blob.len()).step_by(stride) {
            for bit in 0..8 {
                let mut bad = blob.clone();
                bad[at] ^= 1 << bit;
                let buf = AlignedBytes::new(&bad);
                match Controller::<f32>::from_bytes(&buf) {
                    Err(TableError::Checksum { .. }) => {}
                    other => panic!("{name}: flip at byte {at} bit {bit}: {other:?}"),
                }
            }
        }
    }
}

#[test]
fn wrong_type_and_alignment_are_rejected() {
    let (_, _, blob) = paper_tables(Float::F32).remove(0);
    let buf = AlignedBytes::new(&blob);
    let r = Controller::<f64>::from_bytes(&buf);
    assert_eq!(
        r.err(),
        Some(TableError::FloatType {
            expected: 8,
            found: 4
        })
    );
    // Shift by one byte: misaligned.
    let mut shifted = vec![0u8];
    shifted.extend_from_slice(&blob);
    let buf = AlignedBytes::new(&shifted);
    let r = Controller::<f32>::from_bytes(&buf[1..]);
    assert_eq!(r.err(), Some(TableError::Misaligned));
    let msg = TableError::Checksum {
        stored: 1,
        computed: 2,
    }
    .to_string();
    assert!(msg.contains("corrupted"), "{msg}");
}

#[test]
fn non_finite_measurements_fail_safe_without_poisoning() {
    let (_, model, blob) = paper_tables(Float::F64).remove(1);
    let buf = AlignedBytes::new(&blob);
    let ctl = Controller::<f64>::from_bytes(&buf).unwrap();
    let mut st = State::<f64>::default();
    st.x_hat[..2].copy_from_slice(&model.x0());
    for y in [
        [f64::NAN, 0.0],
        [0.0, f64::INFINITY],
        [f64::NEG_INFINITY, f64::NAN],
    ] {
        let cmd = ctl.step(&mut st, &y);
        assert_eq!(cmd.status, StepStatus::MeasurementFault);
        assert_eq!((cmd.f, cmd.u_target, cmd.region), (3000.0, 0.0, 0));
        assert!(st.x_hat.iter().all(|v| v.is_finite()));
    }
    // A reading of the wrong length is a fault too (the table reads 2).
    for y in [&[0.0][..], &[0.0, 0.0, 0.0][..]] {
        assert_eq!(ctl.step(&mut st, y).status, StepStatus::MeasurementFault);
    }
    // And the next good measurement is used normally.
    let cmd = ctl.step(&mut st, &[0.0, 0.0]);
    assert_ne!(cmd.status, StepStatus::MeasurementFault);
}

/// `blob` with byte `at` set to `v` and its checksum made right again.
fn patched(blob: &[u8], at: usize, v: u8) -> AlignedBytes {
    let mut bad = blob.to_vec();
    bad[at] = v;
    let crc = checksum(&bad);
    bad[36..40].copy_from_slice(&crc.to_le_bytes());
    AlignedBytes::new(&bad)
}

#[test]
fn versions_measurement_counts_and_sensors_are_checked() {
    let model = QuarterCar4::default();
    let ogs = design_ogs(&model, &OgsSettings::defaults(&model)).unwrap();
    let sensors = [
        Sensor::Deflection,
        Sensor::BodyVelocity,
        Sensor::WheelAcceleration,
    ];
    let l = sensed_observer_gain(&model, &sensors, None, None).unwrap();
    let blob = write_sensed_table(
        &model,
        &sensors,
        ogs.tables(),
        &l,
        Mode::Semiactive,
        Float::F64,
        None,
    )
    .unwrap();
    let ctl = Controller::<f64>::from_bytes(&AlignedBytes::new(&blob))
        .map(|c| (c.header().measurements, c.sensor(2)))
        .unwrap();
    assert_eq!(ctl, (3, Some(Sensor::WheelAcceleration)));
    // A version-6 table (before law leaves) is refused naming its version.
    assert_eq!(
        Controller::<f64>::from_bytes(&patched(&blob, 8, 6)).err(),
        Some(TableError::UnsupportedVersion(6))
    );
    // More measurements than a table may hold, or none.
    for p in [0, 5] {
        assert_eq!(
            Controller::<f64>::from_bytes(&patched(&blob, 14, p)).err(),
            Some(TableError::BadDimensions),
            "p = {p}"
        );
    }
    // An unknown sensor code: the codes follow params, the deflection rows, G, H, C, D and L.
    let (n, p) = (4, 3);
    let codes = HEADER
        + [5, 2 * n, n * n, n, p * n, p, n * p]
            .iter()
            .map(|&k| padded(k, 8))
            .sum::<usize>();
    assert_eq!(&blob[codes..codes + 3], &[1, 2, 4]);
    let bad = patched(&blob, codes + 2, 9);
    let r = Controller::<f64>::from_bytes(&bad).map(|_| ());
    assert!(
        matches!(r, Err(TableError::BadValue(what)) if what.contains("sensor")),
        "{r:?}"
    );
    // The writer wants the paper's two first.
    let wrong = [Sensor::BodyVelocity, Sensor::Deflection];
    let err = write_sensed_table(
        &model,
        &wrong,
        ogs.tables(),
        &observer_gain(&model, None, None).unwrap(),
        Mode::Semiactive,
        Float::F64,
        None,
    )
    .unwrap_err();
    assert!(err.to_string().contains("sensors"), "{err}");
}

#[test]
fn rust_source_embeds_the_bytes() {
    let (_, _, blob) = paper_tables(Float::F32).remove(0);
    let src = rust_source(&blob, "ogs2", Float::F32).unwrap();
    assert!(src.contains("pub static OGS2: OGS2Aligned") && src.contains("pub fn ogs2()"));
    assert_eq!(src.matches("0x").count(), blob.len());
    assert!(rust_source(&blob, "1bad", Float::F32).is_err());
}

fn sample_blobs() -> Vec<Vec<u8>> {
    paper_tables(Float::F64)
        .into_iter()
        .map(|(_, _, b)| b)
        .collect()
}

proptest! {
    // A fixed seed: CI explores the same 2,000 cases per property every run.
    #![proptest_config(ProptestConfig { cases: 2000, rng_seed: proptest::test_runner::RngSeed::Fixed(2026), ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        let buf = AlignedBytes::new(&bytes);
        let _ = Controller::<f64>::from_bytes(&buf);
        let _ = Controller::<f32>::from_bytes(&buf);
    }

    #[test]
    fn mutated_tables_never_panic(which in 0usize..6, at in 0usize..100_000, val in any::<u8>()) {
        let blobs = BLOBS.with(|b| b.clone());
        let mut bad = blobs[which].clone();
        let i = at % bad.len();
        bad[i] = val;
        let buf = AlignedBytes::new(&bad);
        let _ = Controller::<f64>::from_bytes(&buf);
    }

    #[test]
    fn arbitrary_measurements_give_bounded_commands(
        which in 0usize..6,
        ys in proptest::collection::vec((any::<f64>(), any::<f64>()), 1..40),
        x0 in proptest::collection::vec(-1e3f64..1e3, MAX_STATES),
    ) {
        let blobs = BLOBS.with(|b| b.clone());
        let buf = AlignedBytes::new(&blobs[which]);
        let ctl = Controller::<f64>::from_bytes(&buf).unwrap();
        let mut st = State::<f64>::default();
        st.x_hat.copy_from_slice(&x0);
        for (a, b) in ys {
            let cmd = ctl.step(&mut st, &[a, b]);
            prop_assert!(cmd.f.is_finite() && (800.0..=3000.0).contains(&cmd.f));
            prop_assert!(cmd.u_target.is_finite() && cmd.u_target.abs() <= 3000.0);
            prop_assert!(st.x_hat.iter().all(|v| v.is_finite()));
        }
    }
}

thread_local! {
    static BLOBS: Vec<Vec<u8>> = sample_blobs();
}
