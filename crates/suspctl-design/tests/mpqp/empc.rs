//! The explicit MPC against its own simulation and a direct QP.

use crate::{clarabel_at, parts, solve};
use nalgebra::{DMatrix, DVector};
use suspctl_design::laws::empc::{condense, design_empc, EmpcSettings, Terminal};
use suspctl_design::mpqp::{sample_feasible, Mpqp};
use suspctl_design::{Model, QuarterCar2, QuarterCar4, Rng};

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
