//! Polytope LPs and the maximal output admissible set against closed forms.

use nalgebra::{dmatrix, dvector, DMatrix, DVector};
use suspctl_design::geometry::*;
use suspctl_design::*;

#[test]
fn box_chebyshev_redundancy_containment() {
    let b = Polytope::from_box(&[-1.0, -2.0], &[3.0, 2.0]).unwrap();
    let (c, r) = b.chebyshev(1e3).unwrap().unwrap();
    assert!((r - 2.0).abs() < 1e-6, "radius {r}");
    assert!((c[1]).abs() < 1e-6);
    // A redundant row x + y <= 10 is removed; the box rows stay.
    let extra = Polytope::new(dmatrix![1.0, 1.0], dvector![10.0]).unwrap();
    let m = b.intersect(&extra).unwrap().minimal().unwrap();
    assert_eq!(m.rows(), 4);
    let small = Polytope::from_box(&[0.0, 0.0], &[1.0, 1.0]).unwrap();
    assert!(b.contains(&small).unwrap());
    assert!(!small.contains(&b).unwrap());
    // Disjoint boxes intersect to an empty set.
    let far = Polytope::from_box(&[5.0, 5.0], &[6.0, 6.0]).unwrap();
    assert!(b.intersect(&far).unwrap().is_empty().unwrap());
    assert!(!b.is_empty().unwrap());
}

#[test]
fn cut_and_vertices() {
    // Unit cube cut at z = 0.5 is the unit square.
    let cube = Polytope::from_box(&[0.0; 3], &[1.0; 3]).unwrap();
    let sq = cube.cut(&[(2, 0.5)]).unwrap();
    let v = sq.vertices_2d().unwrap();
    assert_eq!(v.len(), 4);
    for corner in [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]] {
        assert!(v
            .iter()
            .any(|p| (p[0] - corner[0]).abs() < 1e-12 && (p[1] - corner[1]).abs() < 1e-12));
    }
    // A cut outside the cube is the empty set (not a polytope without rows,
    // which would be the whole plane), and has no vertices.
    let empty = cube.cut(&[(2, 2.0)]).unwrap();
    assert!(empty.is_empty().unwrap() && !empty.contains_point(&[0.5, 0.5], 1e-9));
    assert!(empty.vertices_2d().unwrap().is_empty());
}

#[test]
fn vertices_2d_recovers_a_hexagon_from_its_edges_with_repeated_redundant_and_degenerate_rows() {
    // Known corners; the edges as rows, one repeated, one redundant row
    // through a corner, one far redundant row.
    let corners: Vec<[f64; 2]> = (0..6)
        .map(|k| f64::from(k) * std::f64::consts::PI / 3.0 + 0.2)
        .map(|t| [2.0 + 1e-3 * t.cos(), -1.0 + 5e-2 * t.sin()])
        .collect();
    let mut rows = Vec::new();
    for k in 0..6 {
        let (p, q) = (corners[k], corners[(k + 1) % 6]);
        let a = [q[1] - p[1], p[0] - q[0]]; // outward normal of a CCW polygon
        rows.push((a, a[0] * p[0] + a[1] * p[1]));
    }
    rows.push(rows[2]);
    let top = corners.iter().map(|v| v[0] + v[1]).fold(f64::MIN, f64::max);
    rows.push(([1.0, 1.0], top));
    rows.push(([0.0, 1.0], 100.0));
    let a = DMatrix::from_row_iterator(rows.len(), 2, rows.iter().flat_map(|r| r.0));
    let b = DVector::from_iterator(rows.len(), rows.iter().map(|r| r.1));
    let v = Polytope::new(a, b).unwrap().vertices_2d().unwrap();
    for c in &corners {
        assert!(
            v.iter().any(|p| (p[0] - c[0]).hypot(p[1] - c[1]) < 1e-12),
            "corner {c:?} missing from {v:?}"
        );
    }
    assert_eq!(
        v.len(),
        6,
        "no extra vertex from the repeated or redundant rows: {v:?}"
    );
    // Counter-clockwise: positive shoelace area.
    let area: f64 = (0..v.len())
        .map(|i| v[i][0] * v[(i + 1) % v.len()][1] - v[(i + 1) % v.len()][0] * v[i][1])
        .sum();
    assert!(area > 0.0);
    // A segment (two opposite rows meeting) has no area and no vertices.
    let flat = Polytope::from_box(&[0.0, 1.0], &[1.0, 1.0]).unwrap();
    assert!(flat.vertices_2d().unwrap().is_empty());
    // An unbounded set is an error, not a huge polygon.
    let half = Polytope::new(
        DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
        DVector::from_element(1, 1.0),
    )
    .unwrap();
    assert!(half.vertices_2d().is_err());
}

#[test]
fn moas_of_a_scalar_contraction_is_the_constraint() {
    // x+ = 0.5 x, |x| <= 1: admissible forever iff |x| <= 1; horizon 0.
    let (o, t) = max_output_admissible(
        &dmatrix![0.5],
        &dmatrix![1.0; -1.0],
        &dvector![1.0, 1.0],
        MoasSettings::default(),
    )
    .unwrap();
    assert_eq!((o.rows(), t), (2, 0));
}

#[test]
fn moas_of_a_rotation_needs_more_rows() {
    // x+ = 0.9 R(45 deg) x with |x1| <= 1: a known finitely determined set;
    // check it against direct simulation of its vertices and just outside them.
    let (c, s) = (
        std::f64::consts::FRAC_1_SQRT_2,
        std::f64::consts::FRAC_1_SQRT_2,
    );
    let a: DMatrix<f64> = dmatrix![c, -s; s, c] * 0.9;
    let (o, t) = max_output_admissible(
        &a,
        &dmatrix![1.0, 0.0; -1.0, 0.0],
        &dvector![1.0, 1.0],
        MoasSettings::default(),
    )
    .unwrap();
    assert!(t >= 1 && o.rows() > 2);
    let admissible = |x: [f64; 2]| {
        let mut x = nalgebra::Vector2::new(x[0], x[1]);
        let a2 = nalgebra::Matrix2::new(c, -s, s, c) * 0.9;
        (0..200).all(|_| {
            let ok = x[0].abs() <= 1.0 + 1e-9;
            x = a2 * x;
            ok
        })
    };
    for v in o.vertices_2d().unwrap() {
        assert!(admissible(v));
        assert!(!admissible([v[0] * 1.001, v[1] * 1.001]));
    }
}

#[test]
fn moas_errors() {
    let r = max_output_admissible(
        &dmatrix![1.5],
        &dmatrix![1.0; -1.0],
        &dvector![1.0, 1.0],
        MoasSettings::default(),
    );
    assert!(matches!(r, Err(DesignError::Invalid { name: "A", .. })));
    // A slowly contracting rotation needs many steps: a cap of 3 ends in a clear error.
    let rot: DMatrix<f64> = dmatrix![0.99, -0.1; 0.1, 0.99];
    let r = max_output_admissible(
        &rot,
        &dmatrix![1.0, 0.0; -1.0, 0.0],
        &dvector![1.0, 1.0],
        MoasSettings {
            max_steps: 3,
            ..Default::default()
        },
    );
    assert!(matches!(r, Err(DesignError::NoConvergence(_))), "{r:?}");
    let r = max_output_admissible(
        &dmatrix![0.5],
        &dmatrix![1.0],
        &dvector![0.0],
        MoasSettings::default(),
    );
    assert!(matches!(r, Err(DesignError::Invalid { name: "d", .. })));
}
