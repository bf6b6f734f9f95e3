//! The mpQP solver against brute-force enumeration of active sets, with an
//! independent KKT formula and Clarabel's LPs and QPs.

use crate::{clarabel_at, parts, random, solve};
use nalgebra::{DMatrix, DVector};
use std::collections::BTreeSet;
use suspctl_design::laws::empc::{condense, EmpcSettings, Terminal};
use suspctl_design::mpqp::{sample_feasible, Mpqp};
use suspctl_design::solver::{lp_max, LpMax};
use suspctl_design::QuarterCar2;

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
