//! The mpQP solver against closed forms, brute-force enumeration of active
//! sets (with an independent KKT formula and Clarabel LPs), Clarabel QPs,
//! and the explicit MPC against its own simulation and a direct QP.
//! The brute-force comparisons are in `brute_force.rs`, the explicit MPC's
//! in `empc.rs`.
// Test helpers unwrap as the tests do; exact float comparisons here are the point (bit identity, exact values).
#![allow(clippy::unwrap_used, clippy::float_cmp)]

mod brute_force;
mod empc;

use nalgebra::{dmatrix, dvector, DMatrix, DVector};
use suspctl_design::geometry::Polytope;
use suspctl_design::laws::empc::{condense, design_empc, EmpcSettings, Terminal};
use suspctl_design::mpqp::{solve_mpqp, Mpqp, Settings, Solution};
use suspctl_design::solver::{qp, Outcome};
use suspctl_design::{DesignError, QuarterCar2, QuarterCar4, Rng};

fn solve(p: &Mpqp) -> Solution {
    solve_mpqp(p, &Settings::default(), &mut |_| {}).unwrap()
}

fn boxed(n: usize, half: f64) -> Polytope {
    Polytope::from_box(&vec![-half; n], &vec![half; n]).unwrap()
}

/// `min 1/2 z'z + th'z s.t. |z_i| <= 1`: `z = clip(-th)`, 3^n regions on `|th_i| <= 2`.
fn clipped(n: usize) -> Mpqp {
    let mut a = DMatrix::zeros(2 * n, n);
    for i in 0..n {
        a[(2 * i, i)] = 1.0;
        a[(2 * i + 1, i)] = -1.0;
    }
    Mpqp::new(
        DMatrix::identity(n, n),
        DVector::zeros(n),
        DMatrix::identity(n, n),
        a,
        DVector::from_element(2 * n, 1.0),
        DMatrix::zeros(2 * n, n),
        boxed(n, 2.0),
    )
    .unwrap()
}

#[test]
fn clipped_identity_has_the_closed_form_partition() {
    for n in [1, 2] {
        let sol = solve(&clipped(n));
        assert_eq!(sol.regions.len(), 3usize.pow(n as u32), "n = {n}");
        let mut rng = Rng::new(1);
        for _ in 0..2000 {
            let th: Vec<f64> = (0..n).map(|_| rng.range(-2.0, 2.0)).collect();
            let (i, z) = sol.evaluate(&th).expect("the whole box is feasible");
            for k in 0..n {
                assert!(
                    (z[k] - (-th[k]).clamp(-1.0, 1.0)).abs() < 1e-12,
                    "{th:?} -> {z}"
                );
            }
            // Value function 1/2 z'z + th'z.
            let r = &sol.regions[i];
            let t = DVector::from_column_slice(&th);
            let v = 0.5 * (t.transpose() * &r.value_q * &t)[0] + r.value_l.dot(&t) + r.value_c;
            let exact = 0.5 * z.norm_squared() + t.dot(&z);
            assert!((v - exact).abs() < 1e-12, "{v} vs {exact}");
        }
        // The regions of the 1-D case are the intervals [-2,-1], [-1,1], [1,2].
        if n == 1 {
            let mut ends: Vec<(f64, f64)> =
                sol.regions.iter().map(|r| interval(&r.polytope)).collect();
            ends.sort_by(|a, b| a.0.total_cmp(&b.0));
            for (got, want) in ends.iter().zip([(-2.0, -1.0), (-1.0, 1.0), (1.0, 2.0)]) {
                assert!(
                    (got.0 - want.0).abs() < 1e-12 && (got.1 - want.1).abs() < 1e-12,
                    "{ends:?}"
                );
            }
        }
    }
}

fn interval(p: &Polytope) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for i in 0..p.rows() {
        let (a, b) = (p.a()[(i, 0)], p.b()[i]);
        if a > 0.0 {
            hi = hi.min(b / a);
        } else {
            lo = lo.max(b / a);
        }
    }
    (lo, hi)
}

/// A random mpQP; `degenerate` adds a duplicated row and a row that is the
/// sum of two others through their common point.
fn random(seed: u64, degenerate: bool) -> Mpqp {
    let mut r = Rng::new(seed);
    let (nz, m, n) = (3, 6, 2);
    let g = DMatrix::from_fn(nz, nz, |_, _| r.normal());
    let h = &g * g.transpose() + DMatrix::identity(nz, nz) * 0.5;
    let f_th = DMatrix::from_fn(nz, n, |_, _| r.normal());
    let mut a = DMatrix::from_fn(m, nz, |_, _| r.normal());
    let mut b = DVector::from_fn(m, |_, _| r.range(0.2, 1.0));
    let mut b_th = DMatrix::from_fn(m, n, |_, _| 0.5 * r.normal());
    if degenerate {
        let extra = 2;
        a = a.insert_rows(m, extra, 0.0);
        b = b.insert_rows(m, extra, 0.0);
        b_th = b_th.insert_rows(m, extra, 0.0);
        let (a0, b0, t0) = (a.row(0).into_owned(), b[0], b_th.row(0).into_owned());
        a.set_row(m, &a0);
        b[m] = b0;
        b_th.set_row(m, &t0);
        let (s, sb, st) = (a.row(1) + a.row(2), b[1] + b[2], b_th.row(1) + b_th.row(2));
        a.set_row(m + 1, &s);
        b[m + 1] = sb;
        b_th.set_row(m + 1, &st);
    }
    Mpqp::new(h, DVector::zeros(nz), f_th, a, b, b_th, boxed(n, 1.5)).unwrap()
}

/// `(H, f, F, A, b, B)` of an mpQP.
type Parts = (
    DMatrix<f64>,
    DVector<f64>,
    DMatrix<f64>,
    DMatrix<f64>,
    DVector<f64>,
    DMatrix<f64>,
);

/// `(H, f, F, A, b, B)` of a 2-parameter mpQP, from three evaluations of
/// `qp_at` (affine in th).
fn parts(p: &Mpqp) -> Parts {
    let (h, f, a, b) = p.qp_at(&[0.0, 0.0]);
    let (_, f1, _, b1) = p.qp_at(&[1.0, 0.0]);
    let (_, f2, _, b2) = p.qp_at(&[0.0, 1.0]);
    let f_th = DMatrix::from_columns(&[&f1 - &f, &f2 - &f]);
    let b_th = DMatrix::from_columns(&[&b1 - &b, &b2 - &b]);
    (h, f, f_th, a, b, b_th)
}

/// Clarabel's optimiser of `p`'s QP at `th`, or `None` if it reports no solution.
fn clarabel_at(p: &Mpqp, th: &[f64]) -> Option<DVector<f64>> {
    let (h, f, a, b) = p.qp_at(th);
    match qp(&h, &f, &a, &b).unwrap() {
        Outcome::Solved { x, .. } => Some(DVector::from_vec(x)),
        _ => None,
    }
}

/// A QP whose optimiser `z*` is known by construction (KKT): `2 nz` rows
/// through `z*` (so LICQ fails there), one duplicated, some with a zero
/// multiplier (weakly active), and rows with slack; `q = -H z* - A_S' lambda`.
#[test]
fn the_direct_qp_solves_primal_degenerate_vertices_exactly() {
    for seed in 1..=40 {
        let mut r = Rng::new(seed);
        let nz = 2 + (seed as usize % 5);
        let g = DMatrix::from_fn(nz, nz, |_, _| r.normal());
        let h = &g * g.transpose() + DMatrix::identity(nz, nz) * 0.1;
        let z_star = DVector::from_fn(nz, |_, _| r.normal());
        let (through, loose) = (2 * nz, 6);
        let mut a = DMatrix::from_fn(through + loose, nz, |_, _| r.normal());
        let row1 = a.row(1).into_owned();
        a.set_row(0, &row1);
        let lambda = DVector::from_fn(
            through,
            |i, _| if i % 3 == 2 { 0.0 } else { r.range(0.1, 2.0) },
        );
        let b = DVector::from_fn(through + loose, |i, _| {
            (a.row(i) * &z_star)[0] + if i < through { 0.0 } else { r.range(0.1, 1.0) }
        });
        let q = -(&h * &z_star) - a.rows(0, through).transpose() * &lambda;
        let th = boxed(1, 1.0);
        let p = Mpqp::new(
            h,
            q,
            DMatrix::zeros(nz, 1),
            a.clone(),
            b,
            DMatrix::zeros(through + loose, 1),
            th,
        )
        .unwrap();
        let z = p
            .solve_at(&[0.0])
            .unwrap()
            .expect("feasible by construction");
        assert!(
            (&z - &z_star).amax() < 1e-9 * (1.0 + z_star.amax()),
            "seed {seed}: {z} vs {z_star}"
        );
        // The same rows shifted so that two of them contradict: infeasible.
        let (h, q, _, mut b) = p.qp_at(&[0.0]);
        let (ai, bi) = (a.row(3).into_owned(), b[3]);
        let mut a2 = a.insert_row(0, 0.0);
        a2.set_row(0, &(-ai));
        b = b.insert_row(0, -bi - 0.5);
        let m = a2.nrows();
        let p = Mpqp::new(
            h,
            q,
            DMatrix::zeros(nz, 1),
            a2,
            b,
            DMatrix::zeros(m, 1),
            boxed(1, 1.0),
        )
        .unwrap();
        assert_eq!(
            p.solve_at(&[0.0]).unwrap(),
            None,
            "seed {seed}: a_3 z <= b_3 and a_3 z >= b_3 + 0.5 cannot both hold"
        );
    }
}

#[test]
fn bounds_give_a_partial_result_that_says_so() {
    let p = clipped(2);
    let mut calls = 0;
    let s = Settings {
        max_regions: Some(4),
        ..Settings::default()
    };
    let sol = solve_mpqp(&p, &s, &mut |_| calls += 1).unwrap();
    assert!(
        sol.regions.len() <= 4
            && sol
                .report
                .partial
                .as_deref()
                .is_some_and(|w| w.contains("max_regions")),
        "{:?}",
        sol.report
    );
    assert!(calls >= 1, "progress is reported at least at the end");
    assert!(solve(&p).report.partial.is_none());
}

#[test]
fn bad_problems_are_named_errors() {
    let th = boxed(1, 1.0);
    let e = Mpqp::new(
        dmatrix![1.0, 0.0; 0.0, -1.0],
        dvector![0.0, 0.0],
        DMatrix::zeros(2, 1),
        DMatrix::zeros(0, 2),
        DVector::zeros(0),
        DMatrix::zeros(0, 1),
        th.clone(),
    )
    .unwrap_err();
    assert!(matches!(e, DesignError::Invalid { name: "H", .. }), "{e}");
    let e = Mpqp::new(
        dmatrix![1.0],
        dvector![0.0],
        DMatrix::zeros(1, 2),
        DMatrix::zeros(0, 1),
        DVector::zeros(0),
        DMatrix::zeros(0, 1),
        th.clone(),
    )
    .unwrap_err();
    assert!(matches!(e, DesignError::Shape { name: "F", .. }), "{e}");
    // No z satisfies z <= -1 and -z <= -1.
    let e = Mpqp::new(
        dmatrix![1.0],
        dvector![0.0],
        dmatrix![0.0],
        dmatrix![1.0; -1.0],
        dvector![-1.0, -1.0],
        DMatrix::zeros(2, 1),
        th,
    )
    .unwrap();
    assert!(matches!(
        solve_mpqp(&e, &Settings::default(), &mut |_| {}),
        Err(DesignError::Invalid { .. })
    ));
}

#[test]
fn threads_give_the_identical_partition_in_the_same_order() {
    let model = QuarterCar4::default();
    let mut s = EmpcSettings::benchmark(&model, 3, Terminal::None);
    let serial = design_empc(&model, &s, &mut |_| {}).unwrap();
    s.mpqp.threads = 2;
    let parallel = design_empc(&model, &s, &mut |_| {}).unwrap();
    assert!(serial.solution().regions.len() > 100);
    assert!(
        serial.solution().regions == parallel.solution().regions,
        "regions differ between 1 and 2 threads"
    );
    let seconds_free = |e: &suspctl_design::laws::empc::Empc| suspctl_design::mpqp::Report {
        seconds: 0.0,
        ..e.solution().report.clone()
    };
    assert_eq!(seconds_free(&serial), seconds_free(&parallel));
    s.mpqp.threads = 0;
    assert!(matches!(
        design_empc(&model, &s, &mut |_| {}),
        Err(DesignError::Invalid {
            name: "threads",
            ..
        })
    ));
}

#[test]
fn symmetric_data_make_an_odd_problem_and_any_asymmetry_is_caught() {
    let p = clipped(2);
    assert!(p.is_odd());
    // The closed form z = clip(-th) is odd indeed.
    let sol = solve(&p);
    let mut rng = Rng::new(4);
    for _ in 0..200 {
        let th = [rng.range(-2.0, 2.0), rng.range(-2.0, 2.0)];
        let (za, zb) = (
            sol.evaluate(&th).unwrap().1,
            sol.evaluate(&[-th[0], -th[1]]).unwrap().1,
        );
        assert!((za + zb).amax() < 1e-12, "{th:?}");
    }
    let (h, f, f_th, a, b, b_th) = p.data();
    let with = |f: DVector<f64>, b: DVector<f64>, theta: Polytope| {
        Mpqp::new(
            h.clone(),
            f,
            f_th.clone(),
            a.clone(),
            b,
            b_th.clone(),
            theta,
        )
        .unwrap()
    };
    let mut shifted = b.clone();
    shifted[0] = 0.5;
    assert!(
        !with(f.clone(), shifted, boxed(2, 2.0)).is_odd(),
        "z_1 <= 0.5 but >= -1"
    );
    assert!(
        !with(dvector![0.1, 0.0], b.clone(), boxed(2, 2.0)).is_odd(),
        "a linear cost term"
    );
    let off_centre = Polytope::from_box(&[-2.0, -2.0], &[2.0, 1.0]).unwrap();
    assert!(
        !with(f.clone(), b.clone(), off_centre).is_odd(),
        "parameter box not about 0"
    );
    // The paper's MPC (box bounds about 0, quadratic cost, symmetric terminal set) is odd.
    let car = QuarterCar2::default();
    assert!(design_empc(
        &car,
        &EmpcSettings::benchmark(&car, 5, Terminal::LqrInvariant),
        &mut |_| {}
    )
    .unwrap()
    .condensed()
    .problem
    .is_odd());
}

#[test]
fn a_constraint_stated_twice_gives_the_partition_of_it_stated_once() {
    // B2-N3-T0 has no repeated row; stating every row twice (in a new order)
    // must find the same regions, not one per copy.
    let model = QuarterCar2::default();
    let c = condense(&model, &EmpcSettings::benchmark(&model, 3, Terminal::None)).unwrap();
    let (h, f, f_th, a, b, b_th) = c.problem.data();
    let m = a.nrows();
    let twice: Vec<usize> = (0..m).chain((0..m).rev()).collect();
    let p2 = Mpqp::new(
        h.clone(),
        f.clone(),
        f_th.clone(),
        a.select_rows(&twice),
        DVector::from_iterator(2 * m, twice.iter().map(|&i| b[i])),
        b_th.select_rows(&twice),
        c.problem.theta().clone(),
    )
    .unwrap();
    let (once, doubled) = (solve(&c.problem), solve(&p2));
    assert_eq!(
        doubled.regions.len(),
        once.regions.len(),
        "{:?} vs {:?}",
        doubled.report,
        once.report
    );
    // Region by region, in the order found: the same polytope and optimiser;
    // a copy's index (>= m) never names an active row.
    for (r2, r1) in doubled.regions.iter().zip(&once.regions) {
        assert!(
            r2.active.iter().all(|&i| i < m) && r2.active == r1.active,
            "{:?} vs {:?}",
            r2.active,
            r1.active
        );
        assert!(
            (r2.polytope.b() - r1.polytope.b()).amax() <= 1e-12
                && (r2.polytope.a() - r1.polytope.a()).amax() <= 1e-12
        );
        assert!(
            (&r2.k_th - &r1.k_th).amax() <= 1e-9 * (1.0 + r1.k_th.amax())
                && (&r2.k_0 - &r1.k_0).amax() <= 1e-9 * (1.0 + r1.k_0.amax())
        );
    }
}
