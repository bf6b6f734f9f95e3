//! Tables: round trip through the core's zero-copy reader, rejection of
//! every corruption, and a property suite over arbitrary bytes and inputs.
// Test helpers unwrap as the tests do; exact float comparisons here are the point (bit identity, exact values).
#![allow(clippy::unwrap_used, clippy::float_cmp)]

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

#[test]
fn explicit_mpc_tables_give_the_design_law_bit_for_bit_in_f64() {
    for (order, online) in empc_online() {
        let model = model_of(*order);
        let l = observer_gain(model.as_ref(), None, None).unwrap();
        let (b64, b32) = (
            write_table(
                model.as_ref(),
                online.tables(),
                &l,
                Mode::Semiactive,
                Float::F64,
            )
            .unwrap(),
            write_table(
                model.as_ref(),
                online.tables(),
                &l,
                Mode::Semiactive,
                Float::F32,
            )
            .unwrap(),
        );
        let (buf64, buf32) = (AlignedBytes::new(&b64), AlignedBytes::new(&b32));
        let (c64, c32) = (
            Controller::<f64>::from_bytes(&buf64).unwrap(),
            Controller::<f32>::from_bytes(&buf32).unwrap(),
        );
        let hd = c64.header();
        assert_eq!(
            (
                hd.regions,
                hd.tree.nodes,
                hd.tree.leaves,
                hd.tree.hyperplanes,
                hd.tree.mirror
            ),
            (
                online.regions(),
                online.tree.nodes,
                online.tree.leaves,
                online.hyperplanes(),
                online.mirror
            )
        );
        let mut rng = suspctl_design::Rng::new(5);
        let scale = if *order == 2 { 0.3 } else { 0.05 };
        for _ in 0..2000 {
            let x: Vec<f64> = (0..*order).map(|_| rng.range(-scale, scale)).collect();
            let e = online.evaluate(&x).unwrap();
            assert_eq!(c64.law().evaluate(&x).unwrap(), e, "{x:?}");
            // f32: the same law to float rounding (the law is continuous inside).
            let x32: Vec<f32> = x.iter().map(|&v| v as f32).collect();
            let e32 = c32.law().evaluate(&x32).unwrap();
            assert!(
                (f64::from(e32.u) - e.u).abs() <= 1e-3 * 3000.0 && e32.status == e.status,
                "{x:?}: {e32:?} vs {e:?}"
            );
        }
    }
}

#[test]
fn explicit_mpc_tables_with_a_broken_tree_are_rejected_with_a_reason() {
    let (order, online) = &empc_online()[1];
    let model = model_of(*order);
    let l = observer_gain(model.as_ref(), None, None).unwrap();
    let suspctl_design::export::LawTables::PiecewiseAffine {
        starts,
        planes,
        rows,
        hot_rows,
        gains,
        affine,
        fallback,
        nodes,
        children,
        leaf_starts,
        leaf_regions,
        hot,
        mirror,
        laws,
    } = online.tables()
    else {
        panic!("kind 3")
    };
    let count = nodes.len() as u32;
    let leaves = leaf_starts.len() as u32 - 1;
    let no_plane = 2 * (planes.len() / (order + 1)) as u32;
    // Each corruption keeps the sizes (so the checksum is valid) and breaks one rule.
    let cycle = {
        let mut c = children.to_vec();
        c[3] = 0;
        c
    };
    let beyond = {
        let mut c = children.to_vec();
        c[0] = count + leaves;
        c
    };
    let no_region = {
        let mut r = leaf_regions.to_vec();
        r[0] = starts.len() as u32 - 1;
        r
    };
    let unordered = {
        let mut s = leaf_starts.to_vec();
        s.swap(1, 2);
        if s[1] == s[2] {
            s[1] += 1;
        }
        s
    };
    let node_off_pool = {
        let mut v = nodes.to_vec();
        v[0] = no_plane;
        v
    };
    let row_off_pool = {
        let mut v = rows.to_vec();
        v[0] = no_plane + 1;
        v
    };
    let hot_off_pool = {
        let mut v = hot_rows.to_vec();
        v[1] *= 1.0 + 4.0 * f64::EPSILON;
        v
    };
    let written = |hot_rows, rows, nodes, children, leaf_starts, leaf_regions, hot, mirror| {
        let law = suspctl_design::export::LawTables::PiecewiseAffine {
            starts,
            planes,
            rows,
            hot_rows,
            gains,
            affine,
            fallback,
            nodes,
            children,
            leaf_starts,
            leaf_regions,
            hot,
            mirror,
            laws,
        };
        AlignedBytes::new(
            &write_table(model.as_ref(), law, &l, Mode::Semiactive, Float::F64).unwrap(),
        )
    };
    let table = |rows, nodes, children, leaf_starts, leaf_regions, hot, mirror| {
        written(
            hot_rows,
            rows,
            nodes,
            children,
            leaf_starts,
            leaf_regions,
            hot,
            mirror,
        )
    };
    assert!(
        hot > 0 && hot_rows[1] != 0.0,
        "the benchmark has hot regions"
    );
    match Controller::<f64>::from_bytes(&written(
        &hot_off_pool,
        rows,
        nodes,
        children,
        leaf_starts,
        leaf_regions,
        hot,
        mirror,
    )) {
        Err(TableError::BadValue(reason)) => assert!(reason.starts_with("hot rows"), "{reason}"),
        other => panic!("hot rows off the pool: {other:?}"),
    }
    for (what, why, rows, nodes, children, leaf_starts, leaf_regions) in [
        (
            "cycle",
            "search tree",
            rows,
            nodes,
            &cycle[..],
            leaf_starts,
            leaf_regions,
        ),
        (
            "child out of range",
            "search tree",
            rows,
            nodes,
            &beyond[..],
            leaf_starts,
            leaf_regions,
        ),
        (
            "leaf names no region",
            "search tree",
            rows,
            nodes,
            children,
            leaf_starts,
            &no_region[..],
        ),
        (
            "leaf ranges out of order",
            "search tree",
            rows,
            nodes,
            children,
            &unordered[..],
            leaf_regions,
        ),
        (
            "node names no hyperplane",
            "search tree",
            rows,
            &node_off_pool[..],
            children,
            leaf_starts,
            leaf_regions,
        ),
        (
            "row names no hyperplane",
            "regions",
            &row_off_pool[..],
            nodes,
            children,
            leaf_starts,
            leaf_regions,
        ),
    ] {
        match Controller::<f64>::from_bytes(&table(
            rows,
            nodes,
            children,
            leaf_starts,
            leaf_regions,
            hot,
            mirror,
        )) {
            Err(TableError::BadValue(reason)) => {
                assert!(reason.starts_with(why), "{what}: {reason}")
            }
            other => panic!("{what}: {other:?}"),
        }
    }
    // More regions tried before the walk than there are, or a mirror axis past n: the header is inconsistent.
    assert_eq!(
        Controller::<f64>::from_bytes(&table(
            rows,
            nodes,
            children,
            leaf_starts,
            leaf_regions,
            starts.len(),
            mirror
        ))
        .err(),
        Some(TableError::BadDimensions),
        "hot regions beyond the table"
    );
    assert_eq!(
        Controller::<f64>::from_bytes(&table(
            rows,
            nodes,
            children,
            leaf_starts,
            leaf_regions,
            hot,
            Some(*order)
        ))
        .err(),
        Some(TableError::BadDimensions),
        "mirror axis beyond the state"
    );
}

#[test]
fn a_law_leaf_table_with_a_broken_leaf_is_rejected_and_a_sound_one_read_back() {
    use suspctl_design::mpqp::{Leaves, TreeSettings};
    let model = QuarterCar2::default();
    let settings = OnlineSettings {
        tree: TreeSettings {
            leaves: Leaves::Law,
            ..TreeSettings::default()
        },
        ..OnlineSettings::default()
    };
    let online = design_empc(
        &model,
        &EmpcSettings::benchmark(&model, 5, Terminal::LqrInvariant),
        &mut |_| {},
    )
    .unwrap()
    .online(&settings)
    .unwrap();
    let l = observer_gain(&model, None, None).unwrap();
    let suspctl_design::export::LawTables::PiecewiseAffine {
        starts,
        planes,
        rows,
        hot_rows,
        gains,
        affine,
        fallback,
        nodes,
        children,
        leaf_starts,
        leaf_regions,
        hot,
        mirror,
        laws,
    } = online.tables()
    else {
        panic!("kind 3")
    };
    assert!(laws);
    let table = |leaf_regions: &[u32]| {
        let law = suspctl_design::export::LawTables::PiecewiseAffine {
            starts,
            planes,
            rows,
            hot_rows,
            gains,
            affine,
            fallback,
            nodes,
            children,
            leaf_starts,
            leaf_regions,
            hot,
            mirror,
            laws,
        };
        AlignedBytes::new(&write_table(&model, law, &l, Mode::Semiactive, Float::F64).unwrap())
    };
    let sound = table(leaf_regions);
    assert!(
        Controller::<f64>::from_bytes(&sound)
            .unwrap()
            .header()
            .tree
            .laws
    );
    // A leaf with a region and a check: break each.
    let leaf = (0..leaf_starts.len() - 1)
        .find(|&j| leaf_starts[j + 1] - leaf_starts[j] >= 2)
        .expect("a leaf that checks a facet");
    let at = leaf_starts[leaf] as usize;
    let no_region = {
        let mut r = leaf_regions.to_vec();
        r[at] = starts.len() as u32 - 1;
        r
    };
    let no_plane = {
        let mut r = leaf_regions.to_vec();
        r[at + 1] = 2 * (planes.len() / 3) as u32;
        r
    };
    for (what, broken) in [
        ("law leaf names no region", no_region),
        ("check names no hyperplane", no_plane),
    ] {
        match Controller::<f64>::from_bytes(&table(&broken)) {
            Err(TableError::BadValue(reason)) => {
                assert!(reason.starts_with("search tree"), "{what}: {reason}")
            }
            other => panic!("{what}: {other:?}"),
        }
    }
}

#[test]
fn every_lookup_path_has_a_state_the_lookup_finds_there() {
    for (order, online) in empc_online() {
        let law = online.law().unwrap();
        let (parts, tree) = (law.parts(), law.tree());
        let n = *order;
        // The walk written plainly from the table's arrays: a node's row
        // reference `r` names plane `r / 2`, `a' x <= b` (r even) or `>= b`
        // (r odd) holding to the left.
        let leaf_of = |x: &[f64]| -> usize {
            let count = tree.nodes.len();
            let mut i = 0;
            while i < count {
                let r = tree.nodes.get(i);
                let p = &parts.planes[(r / 2) * (n + 1)..(r / 2 + 1) * (n + 1)];
                let s: f64 = p[..n].iter().zip(x).map(|(a, v)| a * v).sum::<f64>() - p[n];
                let left = if r % 2 == 0 { s <= 0.0 } else { s >= 0.0 };
                i = tree.children[2 * i + usize::from(!left)] as usize;
            }
            i - count
        };
        let states = online.path_states().unwrap();
        // Every stored region is on some path; a leaf entry meets its cell
        // in a ball, but for a mirrored law perhaps only where x_j < 0 (not looked up there).
        let mut reached = vec![false; law.regions()];
        states.iter().for_each(|s| reached[s.region] = true);
        assert!(
            reached.iter().all(|&r| r),
            "order {n}: unreached {:?}",
            (0..law.regions())
                .filter(|&i| !reached[i])
                .collect::<Vec<_>>()
        );
        assert!(states.len() <= tree.hot + tree.regions.len());
        for s in &states {
            match s.leaf {
                None => assert!(s.region < tree.hot),
                Some(l) => {
                    assert_eq!(leaf_of(&s.x), l, "{s:?}");
                    let mut listed = (tree.starts[l] as usize..tree.starts[l + 1] as usize)
                        .map(|e| tree.regions.get(e));
                    assert!(listed.any(|r| r == s.region), "{s:?}");
                }
            }
            let e = law.evaluate(&s.x).unwrap();
            assert_eq!(
                (e.region, e.status),
                (s.region + 1, suspctl_core::Status::Inside),
                "{s:?}"
            );
            assert_eq!(law.evaluate_sequential(&s.x).unwrap(), e, "{s:?}");
        }
    }
}
