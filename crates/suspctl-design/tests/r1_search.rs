//! The automatic R_1 search (feature `sdp`): every condition of the result
//! re-checked through the ordinary dVSC design.
#![cfg(feature = "sdp")]

use nalgebra::DVector;
use suspctl_design::laws::*;
use suspctl_design::*;

fn check(model: &dyn Model, time: DvscTime) {
    let mut s = DvscSettings::paper(model, time).unwrap();
    let cover = vec![model.x0()];
    let out = search_r1(
        model,
        &s,
        &R1Search {
            cover: cover.clone(),
            max_rounds: 30,
        },
    )
    .unwrap();
    let R1Outcome::Found { r1, rounds } = out else {
        panic!("order {} {time:?}: {out:?}", model.order())
    };
    eprintln!("order {} {time:?}: found in {rounds} rounds", model.order());
    s.r1 = r1;
    let d = design_dvsc(model, &s).unwrap(); // errors if Q_1 is not > 0
    assert!(d.nested(), "nesting {:?}", d.nesting());
    let x = DVector::from_column_slice(&cover[0]);
    assert!((x.transpose() * &d.shapes()[0] * &x)[0] <= d.levels()[0]);
    assert_eq!(
        d.evaluate(&cover[0]).unwrap().status,
        suspctl_core::Status::Inside
    );
}

#[test]
fn finds_r1_for_both_models() {
    check(&QuarterCar2::default(), DvscTime::Continuous);
    check(&QuarterCar4::default(), DvscTime::Continuous);
    check(&QuarterCar2::default(), DvscTime::Discrete);
    check(&QuarterCar4::default(), DvscTime::Discrete);
}

#[test]
fn impossible_cover_is_reported() {
    // A state far beyond what u_max can hold: no R_1 puts it in G_1.
    let model = QuarterCar2::default();
    let s = DvscSettings::paper(&QuarterCar2::default(), DvscTime::Continuous).unwrap();
    let out = search_r1(
        &model,
        &s,
        &R1Search {
            cover: vec![vec![5.0, 50.0]],
            max_rounds: 10,
        },
    )
    .unwrap();
    assert!(matches!(out, R1Outcome::NotFound(_)), "{out:?}");
}
