//! Piecewise-affine laws: merging against hand-built partitions whose
//! merged form is known, and on an explicit MPC against the unmerged law.

use nalgebra::{dvector, DVector};
use suspctl_design::geometry::Polytope;
use suspctl_design::laws::empc::{design_empc, EmpcSettings, Terminal};
use suspctl_design::mpqp::{sample_feasible, Piece, Pwa};
use suspctl_design::{QuarterCar2, Rng};

fn square(lo: [f64; 2], hi: [f64; 2], gain: DVector<f64>, offset: f64) -> Piece {
    let polytope = Polytope::from_box(&lo, &hi).unwrap();
    let (centre, radius) = polytope.chebyshev(10.0).unwrap().unwrap();
    Piece { polytope, gain, offset, centre, radius }
}

#[test]
fn two_halves_of_a_rectangle_with_one_law_merge_into_the_rectangle() {
    let k = dvector![1.0, -2.0];
    let pwa = Pwa { pieces: vec![square([0.0, 0.0], [1.0, 1.0], k.clone(), 0.5), square([1.0, 0.0], [2.0, 1.0], k.clone(), 0.5)] };
    let (m, rep) = pwa.merge(1e-12, &[2.0, 2.0]).unwrap();
    assert_eq!((rep.before, rep.after), (2, 1));
    let whole = Polytope::from_box(&[0.0, 0.0], &[2.0, 1.0]).unwrap();
    let p = &m.pieces[0].polytope;
    assert!(p.contains(&whole).unwrap() && whole.contains(p).unwrap(), "merged {p:?}");
    assert_eq!(p.rows(), 4, "irredundant: the shared facet is gone");
    // A different offset keeps them apart.
    let pwa = Pwa { pieces: vec![square([0.0, 0.0], [1.0, 1.0], k.clone(), 0.5), square([1.0, 0.0], [2.0, 1.0], k, 0.6)] };
    assert_eq!(pwa.merge(1e-12, &[2.0, 2.0]).unwrap().1.after, 2);
}

#[test]
fn an_l_shape_is_not_convex_so_three_squares_become_two_regions() {
    let k = dvector![0.0, 0.0];
    let pieces = vec![square([0.0, 0.0], [1.0, 1.0], k.clone(), 1.0), square([1.0, 0.0], [2.0, 1.0], k.clone(), 1.0), square([0.0, 1.0], [1.0, 2.0], k, 1.0)];
    let (m, rep) = Pwa { pieces }.merge(0.0, &[2.0, 2.0]).unwrap();
    assert_eq!(rep.after, 2, "square 0 takes square 1 (lowest index first); the L with square 2 is not convex");
    let bottom = Polytope::from_box(&[0.0, 0.0], &[2.0, 1.0]).unwrap();
    assert!(m.pieces[0].polytope.contains(&bottom).unwrap() && bottom.contains(&m.pieces[0].polytope).unwrap());
}

#[test]
fn merging_an_explicit_mpc_keeps_its_law_and_its_domain() {
    let model = QuarterCar2::default();
    let e = design_empc(&model, &EmpcSettings::benchmark(&model, 5, Terminal::LqrInvariant), &mut |_| {}).unwrap();
    let (law, (merged, rep)) = (e.law(), e.merged().unwrap());
    assert!(rep.after < rep.before && rep.before == law.pieces.len(), "{rep:?}");
    for x in sample_feasible(&e.condensed().problem, 10_000, 5).unwrap() {
        let (_, u) = law.evaluate(x.as_slice()).expect("feasible states are covered");
        let (_, v) = merged.evaluate(x.as_slice()).expect("merging keeps every feasible state covered");
        assert!((u - v).abs() <= 1e-9 * e.u_max(), "{x}: {u} vs {v}");
    }
    // States outside the feasible set stay outside.
    let mut rng = Rng::new(9);
    for _ in 0..10_000 {
        let x = [rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)];
        assert_eq!(law.evaluate(&x).is_some(), merged.evaluate(&x).is_some(), "{x:?}");
    }
}
