//! Switching-law lookup on hand-built tables with known answers.
// Test helpers unwrap as the tests do; exact float comparisons here are the point (bit identity, exact values).
#![allow(clippy::unwrap_used, clippy::float_cmp)]

mod pwa;

use suspctl_core::{EllipsoidLaw, Error, Input, PolytopeLaw, Status, OUTSIDE};

// Region 1: box |x_i| <= 2; region 2: box |x_i| <= 1, shifted to x0 in [0, 2]
// (not nested in region 1 everywhere: x0 = 1.5, x1 = 0 lies in both; x0 = 2.5 in neither).
const FACETS: [f64; 16] = [
    1.0, 0.0, -1.0, 0.0, 0.0, 1.0, 0.0, -1.0, 1.0, 0.0, -1.0, 0.0, 0.0, 1.0, 0.0, -1.0,
];
const OFFSETS: [f64; 8] = [2.0, 2.0, 2.0, 2.0, 2.0, 0.0, 1.0, 1.0];
const STARTS: [u32; 3] = [0, 4, 8];
const GAINS: [f64; 4] = [10.0, 1.0, 100.0, 10.0];

fn boxes() -> PolytopeLaw<'static, f64> {
    PolytopeLaw::new(2, 50.0, &FACETS, &OFFSETS, &STARTS, &GAINS).unwrap()
}

#[test]
fn highest_index_region_wins() {
    let law = boxes();
    let e = law.evaluate(&[1.5, 0.5]).unwrap();
    assert_eq!((e.region, e.status), (2, Status::Inside));
    assert_eq!(e.u, -(100.0 * 1.5 + 10.0 * 0.5));
    let e = law.evaluate(&[-1.0, 0.5]).unwrap(); // only in region 1
    assert_eq!((e.region, e.u), (1, -(-10.0 + 0.5)));
    // On a facet counts as inside.
    assert_eq!(law.evaluate(&[0.0, 1.0]).unwrap().region, 2);
}

#[test]
fn outside_every_region_is_flagged_and_saturated() {
    let law = boxes();
    // -k1 x = -25 N: outside, but no clipping needed.
    let e = law.evaluate(&[2.5, 0.0]).unwrap();
    // Reported as OUTSIDE (0), never as region 1, although region 1's gain acts.
    assert_eq!((e.region, e.status, e.u), (OUTSIDE, Status::Outside, -25.0));
    assert_eq!(OUTSIDE, 0);
    // -k1 x = -60 N: clipped to -u_max.
    assert_eq!(law.evaluate(&[6.0, 0.0]).unwrap().u, -50.0);
    let e = law.evaluate(&[-3.0, 0.0]).unwrap();
    assert_eq!(e.u, 30.0); // -k1 x = 30 < u_max: no clipping needed
}

#[test]
fn polytope_table_errors() {
    assert_eq!(
        PolytopeLaw::new(2, 50.0, &FACETS[..15], &OFFSETS, &STARTS, &GAINS).err(),
        Some(Error::Length(Input::Facets))
    );
    assert_eq!(
        PolytopeLaw::new(2, 50.0, &FACETS, &OFFSETS, &[0, 5, 4], &GAINS).err(),
        Some(Error::Inconsistent(Input::RegionStarts))
    );
    assert_eq!(
        PolytopeLaw::new(2, 50.0, &FACETS, &OFFSETS, &[0], &GAINS).err(),
        Some(Error::NoRegions)
    );
    assert_eq!(
        PolytopeLaw::new(2, -1.0, &FACETS, &OFFSETS, &STARTS, &GAINS).err(),
        Some(Error::Negative(Input::UMax))
    );
    let mut bad = OFFSETS;
    bad[3] = f64::NAN;
    assert_eq!(
        PolytopeLaw::new(2, 50.0, &FACETS, &bad, &STARTS, &GAINS).err(),
        Some(Error::NonFinite(Input::Offsets))
    );
    let law = boxes();
    assert_eq!(
        law.evaluate(&[0.0]).err(),
        Some(Error::Length(Input::State))
    );
    assert_eq!(
        law.evaluate(&[0.0, f64::INFINITY]).err(),
        Some(Error::NonFinite(Input::State))
    );
}

#[test]
fn smallest_ellipsoid_wins() {
    // G1: x'x <= 4 (radius 2), G2: x'x <= 1 (radius 1), G3: 4 x'x <= 1 (radius 0.5).
    let shapes = [1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 4.0, 0.0, 0.0, 4.0];
    let levels = [4.0, 1.0, 1.0];
    let gains = [1.0, 0.0, 2.0, 0.0, 3.0, 0.0];
    let law = EllipsoidLaw::new(2, 5.0_f32.into(), &shapes, &levels, &gains).unwrap();
    assert_eq!(law.evaluate(&[0.3, 0.3]).unwrap().region, 3);
    assert_eq!(law.evaluate(&[0.9, 0.0]).unwrap().region, 2);
    let e = law.evaluate(&[1.5, 0.0]).unwrap();
    assert_eq!((e.region, e.u), (1, -1.5));
    let e = law.evaluate(&[10.0, 0.0]).unwrap();
    assert_eq!((e.region, e.status, e.u), (OUTSIDE, Status::Outside, -5.0));
    assert_eq!(
        EllipsoidLaw::new(2, 5.0, &shapes[..11], &levels, &gains).err(),
        Some(Error::Length(Input::Shapes))
    );
    assert_eq!(
        EllipsoidLaw::<f64>::new(2, 5.0, &[], &[], &[]).err(),
        Some(Error::NoRegions)
    );
}

#[test]
fn f32_tables_work() {
    let shapes = [1.0_f32, 0.0, 0.0, 1.0];
    let law = EllipsoidLaw::new(2, 5.0_f32, &shapes, &[1.0], &[1.0, 1.0]).unwrap();
    let e = law.evaluate(&[0.5, 0.5]).unwrap();
    assert_eq!((e.region, e.u), (1, -1.0));
}

#[test]
fn crc32_matches_the_standard_check_value() {
    // The CRC-32/ISO-HDLC check value of "123456789" (zlib, PNG).
    assert_eq!(
        suspctl_core::table::crc32(&[b"1234", b"56789"]),
        0xCBF4_3926
    );
}

#[test]
fn nested_bisection_agrees_with_the_scan() {
    // Ten nested circles of radius 10 / (p + 1): bisection and scan agree everywhere.
    let shapes: Vec<f64> = (0..10).flat_map(|_| [1.0, 0.0, 0.0, 1.0]).collect();
    let levels: Vec<f64> = (0..10).map(|p| (10.0 / (p as f64 + 1.0)).powi(2)).collect();
    let gains: Vec<f64> = (0..10).flat_map(|p| [p as f64, 1.0]).collect();
    let scan = EllipsoidLaw::new(2, 100.0, &shapes, &levels, &gains).unwrap();
    let bisect = scan.assume_nested(true);
    for i in 0..400 {
        let r = i as f64 * 0.03;
        let x = [r * 0.6, r * 0.8];
        assert_eq!(
            scan.evaluate(&x).unwrap(),
            bisect.evaluate(&x).unwrap(),
            "r = {r}"
        );
    }
}
