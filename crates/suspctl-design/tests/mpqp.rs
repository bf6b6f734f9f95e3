//! The mpQP solver against closed forms, brute-force enumeration of active
//! sets (with an independent KKT formula and Clarabel LPs), Clarabel QPs,
//! and the explicit MPC against its own simulation and a direct QP.
// Test helpers unwrap as the tests do; exact float comparisons here are the point (bit identity, exact values).
#![allow(clippy::unwrap_used, clippy::float_cmp)]

use nalgebra::{dmatrix, dvector, DMatrix, DVector};
use std::collections::BTreeSet;
use suspctl_design::geometry::Polytope;
use suspctl_design::laws::empc::{condense, design_empc, EmpcSettings, Terminal};
use suspctl_design::mpqp::{sample_feasible, solve_mpqp, Mpqp, Settings, Solution};
use suspctl_design::solver::{lp_max, qp, LpMax, Outcome};
use suspctl_design::{DesignError, Model, QuarterCar2, QuarterCar4, Rng};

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

/// Every subset of `0..m` with at most `k` elements, in lexicographic order.
fn subsets(m: usize, k: usize) -> Vec<Vec<usize>> {
    let mut out = vec![Vec::new()];
    let mut frontier = vec![Vec::new()];
    for _ in 0..k {
        let mut next = Vec::new();
        for s in &frontier {
            let from = s.last().map_or(0, |&l: &usize| l + 1);
            for i in from..m {
                let mut t: Vec<usize> = s.clone();
                t.push(i);
                next.push(t);
            }
        }
        out.extend(next.iter().cloned());
        frontier = next;
    }
    out
}

/// Every active set of at most nz rows whose region, by the KKT formula
/// written out here and Clarabel's Chebyshev LP, has a ball of radius > `r_min`;
/// and the sets whose LP Clarabel could not solve (undecided).
fn brute_force(
    p: &Mpqp,
    h: &DMatrix<f64>,
    f_th: &DMatrix<f64>,
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    b_th: &DMatrix<f64>,
    r_min: f64,
) -> (BTreeSet<Vec<usize>>, BTreeSet<Vec<usize>>) {
    let (nz, m, n) = (h.nrows(), a.nrows(), p.parameters());
    let hinv = h.clone().try_inverse().unwrap();
    let mut out = (BTreeSet::new(), BTreeSet::new());
    for act in subsets(m, nz) {
        let aa = a.select_rows(&act);
        if aa.nrows() > 0 && aa.clone().svd(false, false).singular_values.min() < 1e-8 {
            continue; // LICQ fails
        }
        // lambda(th) = -(A_a H^-1 A_a')^-1 (A_a H^-1 F th + b_a + B_a th) (f = 0).
        let (lt, l0, z_th, z_0) = if act.is_empty() {
            (
                DMatrix::zeros(0, n),
                DVector::zeros(0),
                -(&hinv * f_th),
                DVector::zeros(nz),
            )
        } else {
            let minv = (&aa * &hinv * aa.transpose()).try_inverse().unwrap();
            let lt = -(&minv * (&aa * &hinv * f_th + b_th.select_rows(&act)));
            let l0 = -(&minv * DVector::from_iterator(act.len(), act.iter().map(|&i| b[i])));
            let z_th = -(&hinv * (f_th + aa.transpose() * &lt));
            let z_0 = -(&hinv * (aa.transpose() * &l0));
            (lt, l0, z_th, z_0)
        };
        // Rows: primal A_i z <= b_i + B_i th for i not active; lambda >= 0; the box.
        let mut rows: Vec<(Vec<f64>, f64)> = Vec::new();
        for i in (0..m).filter(|i| !act.contains(i)) {
            let row = a.row(i) * &z_th - b_th.row(i);
            rows.push((row.iter().copied().collect(), b[i] - (a.row(i) * &z_0)[0]));
        }
        for k in 0..act.len() {
            rows.push(((-lt.row(k)).iter().copied().collect(), l0[k]));
        }
        for i in 0..p.theta().rows() {
            rows.push((
                p.theta().a().row(i).iter().copied().collect(),
                p.theta().b()[i],
            ));
        }
        // Unit rows for Clarabel; a row with a (numerically) zero normal is a
        // constant: dropped if it holds, else the region is empty.
        let norm = |r: &[f64]| r.iter().map(|v| v * v).sum::<f64>().sqrt();
        if rows
            .iter()
            .any(|(r, b)| norm(r) <= 1e-9 * (1.0 + b.abs()) && *b < -1e-9)
        {
            continue;
        }
        let rows: Vec<(Vec<f64>, f64)> = rows
            .into_iter()
            .filter(|(r, b)| norm(r) > 1e-9 * (1.0 + b.abs()))
            .map(|(r, b)| (r.iter().map(|v| v / norm(&r)).collect(), b / norm(&r)))
            .collect();
        // Chebyshev LP in (th, r), r in [-10, 10] so that Clarabel sees a bounded problem.
        let k = rows.len();
        let mut am = DMatrix::zeros(k + 2, n + 1);
        let mut bm = DVector::zeros(k + 2);
        for (q, (r, rhs)) in rows.iter().enumerate() {
            am.view_mut((q, 0), (1, n)).copy_from_slice(r);
            am[(q, n)] = 1.0;
            bm[q] = *rhs;
        }
        (am[(k, n)], bm[k], am[(k + 1, n)], bm[k + 1]) = (1.0, 10.0, -1.0, 10.0);
        let mut cost = DVector::zeros(n + 1);
        cost[n] = 1.0;
        match lp_max(&cost, &am, &bm) {
            Ok(LpMax::Optimal(r, _)) if r > r_min => _ = out.0.insert(act),
            Ok(_) => {}
            Err(_) => _ = out.1.insert(act),
        }
    }
    out
}

fn clarabel_at(p: &Mpqp, th: &[f64]) -> Option<DVector<f64>> {
    let (h, f, a, b) = p.qp_at(th);
    match qp(&h, &f, &a, &b).unwrap() {
        Outcome::Solved { x, .. } => Some(DVector::from_vec(x)),
        _ => None,
    }
}

#[test]
fn random_mpqps_match_brute_force_and_clarabel_including_degenerate_ones() {
    for seed in 1..=12 {
        for degenerate in [false, true] {
            let p = random(seed, degenerate);
            let (h, _, f_th, a, b, b_th) = parts(&p);
            let sol = solve(&p);
            let found: BTreeSet<Vec<usize>> =
                sol.regions.iter().map(|r| r.active.clone()).collect();
            // Every region found is a region by brute force. Without degeneracy
            // every region with a clear interior is found; with it, several
            // active sets can describe one region (the solver drops the
            // duplicated and the implied rows), so each brute-force region
            // must instead be covered, with the same optimiser, at its centre.
            let (clear, undecided) = brute_force(&p, &h, &f_th, &a, &b, &b_th, 1e-6);
            let (any, _) = brute_force(&p, &h, &f_th, &a, &b, &b_th, 1e-10);
            assert!(
                undecided.is_empty(),
                "seed {seed}: Clarabel failed on {undecided:?}"
            );
            assert!(
                found.is_subset(&any),
                "seed {seed} degenerate {degenerate}: spurious {:?}",
                found.difference(&any).collect::<Vec<_>>()
            );
            if !degenerate {
                assert!(
                    clear.is_subset(&found),
                    "seed {seed}: missing {:?}",
                    clear.difference(&found).collect::<Vec<_>>()
                );
            }
            // Coverage, and the optimiser against the direct active-set QP
            // (sharp) and Clarabel (interior point, to its 1e-8 tolerance).
            let direct = p.direct().unwrap();
            for th in sample_feasible(&p, 300, seed).unwrap() {
                let zc = clarabel_at(&p, th.as_slice()).expect("sampled parameters are feasible");
                let z = direct.solve(th.as_slice()).unwrap().expect("feasible");
                assert!(
                    (&zc - &z).amax() < 1e-3 * (1.0 + z.amax()),
                    "seed {seed}: Clarabel {zc} vs direct {z}"
                );
                let (_, ze) = sol.evaluate(th.as_slice()).unwrap_or_else(|| {
                    let near: Vec<(Vec<usize>, f64)> = sol.regions.iter().map(|r| (r.active.clone(), (r.polytope.a() * &th - r.polytope.b()).max())).filter(|x| x.1 < 1e-3).collect();
                    panic!("seed {seed} degenerate {degenerate}: {th} uncovered; z {z}; near {near:?}; brute {any:?}; found {found:?}")
                });
                assert!(
                    (&ze - &z).amax() < 1e-9 * (1.0 + z.amax()),
                    "seed {seed}: {ze} vs {z}"
                );
            }
        }
    }
}

#[test]
fn an_mpc_partition_with_dependent_active_sets_matches_brute_force() {
    // The 2nd-order MPC at N = 3 with the terminal set: rows of the input
    // bound, the state box and the terminal set are often dependent (LICQ
    // fails), so the exchanges decide which regions are reached.
    let model = QuarterCar2::default();
    let c = condense(
        &model,
        &EmpcSettings::benchmark(&model, 3, Terminal::LqrInvariant),
    )
    .unwrap();
    let p = &c.problem;
    let (h, f, f_th, a, b, b_th) = parts(p);
    assert!(f.amax() == 0.0, "the brute force assumes f = 0");
    let sol = solve(p);
    assert!(sol.report.licq_failures > 0, "{:?}", sol.report);
    let found: BTreeSet<Vec<usize>> = sol.regions.iter().map(|r| r.active.clone()).collect();
    let (clear, undecided) = brute_force(p, &h, &f_th, &a, &b, &b_th, 1e-6);
    let (any, _) = brute_force(p, &h, &f_th, &a, &b, &b_th, 1e-10);
    // The terminal set repeats rows of the state box: a region where such
    // a row is active is one region whichever copy is named. The solver
    // keeps the first copy, so name every copy by its first.
    let joint = |i: usize| -> Vec<f64> {
        let row: Vec<f64> = a
            .row(i)
            .iter()
            .chain(b_th.row(i).iter())
            .chain([b[i]].iter())
            .copied()
            .collect();
        let norm = row[..row.len() - 1]
            .iter()
            .map(|v| v * v)
            .sum::<f64>()
            .sqrt();
        row.iter().map(|v| v / norm).collect()
    };
    let first: Vec<usize> = (0..a.nrows())
        .map(|i| {
            (0..=i)
                .find(|&k| {
                    joint(k)
                        .iter()
                        .zip(joint(i))
                        .all(|(x, y)| (x - y).abs() <= 1e-9)
                })
                .unwrap_or(i)
        })
        .collect();
    assert!(
        (0..a.nrows()).any(|i| first[i] != i),
        "the benchmark repeats a row"
    );
    let named = |sets: &BTreeSet<Vec<usize>>| -> BTreeSet<Vec<usize>> {
        sets.iter()
            .map(|s| {
                let mut v: Vec<usize> = s.iter().map(|&i| first[i]).collect();
                v.sort_unstable();
                v
            })
            .collect()
    };
    let (clear, undecided, any) = (named(&clear), named(&undecided), named(&any));
    // Clarabel stalls on a few of the ~4000 sets (ill-conditioned rows): those are left out.
    assert!(undecided.len() < 50, "{} undecided", undecided.len());
    assert!(clear.len() > 20, "{clear:?}");
    assert!(
        clear.is_subset(&found),
        "missing {:?}",
        clear.difference(&found).collect::<Vec<_>>()
    );
    let decided: BTreeSet<Vec<usize>> = found.difference(&undecided).cloned().collect();
    assert!(
        decided.is_subset(&any),
        "spurious {:?}",
        decided.difference(&any).collect::<Vec<_>>()
    );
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

/// Closed-loop cost and states of a model under the input sequence `u` from `x0`.
fn simulate_cost(
    model: &dyn Model,
    s: &EmpcSettings,
    p: &DMatrix<f64>,
    x0: &[f64],
    u: &[f64],
) -> (f64, Vec<DVector<f64>>) {
    let (g, h) = model.discretize().unwrap();
    let mut x = DVector::from_column_slice(x0);
    let (mut cost, mut xs) = (0.0, Vec::new());
    for &uk in u {
        cost += (x.transpose() * &s.q * &x)[0] + s.r * uk * uk;
        x = &g * &x + &h * uk;
        xs.push(x.clone());
    }
    cost += (x.transpose() * p * &x)[0];
    (cost, xs)
}

#[test]
fn condensing_matches_the_simulated_cost_and_constraints() {
    let model = QuarterCar4::default();
    let s = EmpcSettings::benchmark(&model, 4, Terminal::None);
    let c = condense(&model, &s).unwrap();
    let mut rng = Rng::new(5);
    let x0: Vec<f64> = (0..4).map(|_| rng.range(-0.05, 0.05)).collect();
    let (h, f, a, b) = c.problem.qp_at(&x0);
    let us: Vec<Vec<f64>> = (0..3)
        .map(|_| (0..4).map(|_| rng.range(-3000.0, 3000.0)).collect())
        .collect();
    let q = |u: &[f64]| {
        let u = DVector::from_column_slice(u);
        0.5 * (u.transpose() * &h * &u)[0] + f.dot(&u)
    };
    // The condensed objective equals the simulated cost up to a constant in U.
    let (j0, _) = simulate_cost(&model, &s, &c.p, &x0, &us[0]);
    for u in &us[1..] {
        let (j, xs) = simulate_cost(&model, &s, &c.p, &x0, u);
        assert!(
            ((j - j0) - (q(u) - q(&us[0]))).abs() <= 1e-9 * j.abs().max(1e-12),
            "{} vs {}",
            j - j0,
            q(u) - q(&us[0])
        );
        // Rows 8.. are the state box on x_1..x_N: slack = 1 - |x_k,i|, signed.
        let slack = &b - &a * DVector::from_column_slice(u);
        for (k, x) in xs.iter().enumerate() {
            for i in 0..4 {
                let row = 2 * 4 + (k * 4 + i) * 2;
                assert!(
                    (slack[row] - (1.0 - x[i])).abs() < 1e-9
                        && (slack[row + 1] - (1.0 + x[i])).abs() < 1e-9
                );
            }
        }
    }
}

#[test]
fn explicit_mpc_equals_the_direct_qp_at_feasible_states() {
    for (model, n, terminal) in [
        (
            &QuarterCar2::default() as &dyn Model,
            5,
            Terminal::LqrInvariant,
        ),
        (&QuarterCar4::default(), 3, Terminal::None),
    ] {
        let e = design_empc(
            model,
            &EmpcSettings::benchmark(model, n, terminal),
            &mut |_| {},
        )
        .unwrap();
        let v = e.verify(None, 11).unwrap();
        assert_eq!(
            (v.samples, v.uncovered, v.conflicts),
            (10_000, 0, 0),
            "{v:?}"
        );
        // Neighbours checked by LP: no shared interior with another law.
        let r = &e.solution().report;
        assert!(r.neighbour_pairs > 100 && r.overlap_conflicts == 0, "{r:?}");
        assert!(v.max_error <= 1e-6 * e.u_max(), "{v:?}");
        // And against Clarabel (a different method) at a few of those states.
        for x in sample_feasible(&e.condensed().problem, 200, 12).unwrap() {
            let z = clarabel_at(&e.condensed().problem, x.as_slice()).unwrap();
            let u = e.evaluate(x.as_slice()).unwrap();
            // With R = 1e-10 the cost is tiny next to Clarabel's gap tolerance:
            // it lands within ~1 N (seen: 0.6 N); the active-set QP above is the sharp check.
            assert!(
                (u.u - z[0].clamp(-3000.0, 3000.0)).abs() < 1e-3 * e.u_max(),
                "{} vs {}",
                u.u,
                z[0]
            );
        }
    }
}

#[test]
fn the_partition_does_not_depend_on_the_force_unit() {
    let model = QuarterCar2::default();
    let c = condense(
        &model,
        &EmpcSettings::benchmark(&model, 5, Terminal::LqrInvariant),
    )
    .unwrap();
    let p = &c.problem;
    let (h, f, f_th, a, b, b_th) = parts(p);
    // u in kN: z' = z / 1000.
    let kn = Mpqp::new(
        &h * 1e6,
        &f * 1e3,
        &f_th * 1e3,
        &a * 1e3,
        b.clone(),
        b_th.clone(),
        p.theta().clone(),
    )
    .unwrap();
    let (s_n, s_kn) = (solve(p), solve(&kn));
    assert_eq!(s_n.regions.len(), s_kn.regions.len());
    for (r, q) in s_n.regions.iter().zip(&s_kn.regions) {
        assert_eq!(r.active, q.active);
        assert!((&r.centre - &q.centre).amax() < 1e-9 && (r.radius - q.radius).abs() < 1e-9);
        let (u, v) = (
            r.optimiser(r.centre.as_slice()),
            q.optimiser(r.centre.as_slice()) * 1e3,
        );
        assert!((&u - &v).amax() <= 1e-9 * 3000.0, "{u} vs {v}");
    }
}

#[test]
fn with_the_terminal_set_a_longer_horizon_keeps_every_feasible_state() {
    let model = QuarterCar2::default();
    let short = design_empc(
        &model,
        &EmpcSettings::benchmark(&model, 10, Terminal::LqrInvariant),
        &mut |_| {},
    )
    .unwrap();
    let long = design_empc(
        &model,
        &EmpcSettings::benchmark(&model, 15, Terminal::LqrInvariant),
        &mut |_| {},
    )
    .unwrap();
    for x in sample_feasible(&short.condensed().problem, 5000, 3).unwrap() {
        assert_eq!(
            long.evaluate(x.as_slice()).unwrap().status,
            suspctl_core::Status::Inside,
            "{x} feasible at N = 10, not covered at 15"
        );
    }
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
