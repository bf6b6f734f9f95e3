//! Control primitives against closed forms and residual identities.

use nalgebra::DMatrix;
use suspctl_design::control::*;
use suspctl_design::*;

fn m(r: usize, c: usize, v: &[f64]) -> DMatrix<f64> {
    DMatrix::from_row_slice(r, c, v)
}

fn rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).norm() / b.norm().max(1e-300)
}

#[test]
fn c2d_double_integrator_closed_form() {
    // x'' = u / M: G = [1 T; 0 1], H = [T^2 / (2M); T / M].
    let model = QuarterCar2::default();
    let (g, h) = model.discretize().unwrap();
    let (t, ms) = (0.01, 288.90);
    assert!(rel(&g, &m(2, 2, &[1.0, t, 0.0, 1.0])) < 1e-14);
    assert!(rel(&h, &m(2, 1, &[t * t / (2.0 * ms), t / ms])) < 1e-14);
}

#[test]
fn c2d_scalar_closed_form() {
    // x' = a x + b u: G = e^{aT}, H = b (e^{aT} - 1) / a.
    let (a, b, t) = (-3.0_f64, 2.0, 0.2);
    let (g, h) = c2d(&m(1, 1, &[a]), &m(1, 1, &[b]), t).unwrap();
    assert!((g[0] - (a * t).exp()).abs() < 1e-15);
    assert!((h[0] - b * ((a * t).exp() - 1.0) / a).abs() < 1e-15);
}

#[test]
fn scalar_dare_closed_form() {
    // a = 1, b = 1: S^2 - q S - q r = 0 -> S = (q + sqrt(q^2 + 4 q r)) / 2.
    let (q, r) = (2.0_f64, 3.0);
    let lqr = dlqr(
        &m(1, 1, &[1.0]),
        &m(1, 1, &[1.0]),
        &m(1, 1, &[q]),
        &m(1, 1, &[r]),
    )
    .unwrap();
    let s = (q + (q * q + 4.0 * q * r).sqrt()) / 2.0;
    assert!((lqr.s[0] - s).abs() < 1e-12 * s);
    assert!((lqr.k[0] - s / (r + s)).abs() < 1e-12);
    assert!((lqr.e[0].re - (1.0 - s / (r + s))).abs() < 1e-12);
}

#[test]
fn dare_residual_on_paper_models() {
    for (model, q) in [
        (
            &QuarterCar4::default() as &dyn Model,
            DMatrix::from_diagonal(&nalgebra::dvector![1e6, 1e6, 1e4, 1e4]),
        ),
        (
            &QuarterCar2::default() as &dyn Model,
            DMatrix::from_diagonal(&nalgebra::dvector![1e6, 1e4]),
        ),
    ] {
        let (g, h) = model.discretize().unwrap();
        let r = m(1, 1, &[1.0]);
        let lqr = dlqr(&g, &h, &q, &r).unwrap();
        let res = riccati_residual(&g, &h, &q, &r, &lqr.s);
        assert!(res < 1e-9 * lqr.s.norm(), "residual {res}");
        assert!(lqr.e.iter().all(|l| l.norm() < 1.0));
    }
}

#[test]
fn lyapunov_residuals() {
    let a = m(3, 3, &[-1.0, 2.0, 0.0, -2.0, -1.0, 0.5, 0.0, 0.3, -4.0]);
    let q = m(3, 3, &[2.0, 0.1, 0.0, 0.1, 1.0, 0.2, 0.0, 0.2, 3.0]);
    let x = lyap(&a, &q).unwrap();
    assert!((&a * &x + &x * a.transpose() + &q).norm() < 1e-13 * x.norm());
    let ad = &a * 0.2;
    let xd = dlyap(&ad, &q).unwrap();
    assert!((&ad * &xd * ad.transpose() - &xd + &q).norm() < 1e-13 * xd.norm());
}

#[test]
fn lyapunov_singular_operator_is_an_error() {
    let a = m(2, 2, &[0.0, 1.0, 0.0, 0.0]); // eigenvalues 0 + 0 = 0
    assert!(matches!(
        lyap(&a, &DMatrix::identity(2, 2)),
        Err(DesignError::Singular(_))
    ));
    let a = m(2, 2, &[1.0, 0.0, 0.0, 0.5]); // 1 * 1 = 1
    assert!(matches!(
        dlyap(&a, &DMatrix::identity(2, 2)),
        Err(DesignError::Singular(_))
    ));
}

#[test]
fn place_puts_poles_including_at_open_loop_eigenvalues() {
    let model = QuarterCar4::default();
    let (a, b) = (model.a(), model.b());
    let want = [
        C64::new(-4.5893, 73.7067),
        C64::new(-4.5893, -73.7067),
        C64::new(-2.9243, 2.2560),
        C64::new(-2.9243, -2.2560),
    ];
    let k = place(&a, &b, &want).unwrap();
    let mut got = eigenvalues(&(&a - &b * &k)).unwrap();
    for w in want {
        let (i, d) = got
            .iter()
            .enumerate()
            .map(|(i, g)| (i, (g - w).norm()))
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .unwrap();
        assert!(d < 1e-9 * w.norm(), "pole {w} missed by {d}");
        got.remove(i);
    }
    // A pole at an open-loop eigenvalue (0 for the double integrator).
    let m2 = QuarterCar2::default();
    let k = place(&m2.a(), &m2.b(), &[C64::new(0.0, 0.0), C64::new(-3.0, 0.0)]).unwrap();
    let e = eigenvalues(&(m2.a() - m2.b() * k)).unwrap();
    assert!(e.iter().any(|l| l.norm() < 1e-12) && e.iter().any(|l| (l.re + 3.0).abs() < 1e-12));
}

/// A single-input system whose exact gain is known and exact in `f64`: the
/// companion form `A0` of `s^n + a_(n-1) s^(n-1) + ... + a_0` with `b0 = e_n`,
/// whose gain `K0 = d - a` gives the closed-loop coefficients `d` of the
/// (dyadic) poles, moved by an integer unimodular `T = L U` (unit triangular,
/// seeded entries in {-1, 0, 1}): `A = T A0 T^-1`, `b = T e_n`, `K = K0 T^-1`.
/// Returns `(A, b, K, X)`, `X` the closed-loop eigenvectors `T [1, p, ..., p^(n-1)]'`.
fn known_gain_system(
    a: &[i64],
    poles: &[C64],
    seed: u64,
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, DMatrix<C64>) {
    let n = a.len();
    let mut rng = Rng::new(seed);
    let mut tri = |lower: bool| {
        DMatrix::<i64>::from_fn(n, n, |i, j| match (i == j, (i > j) == lower) {
            (true, _) => 1,
            (false, true) => (rng.next_u64() % 3) as i64 - 1,
            _ => 0,
        })
    };
    let (l, u) = (tri(true), tri(false));
    // Inverses of unit triangular integer matrices, by substitution (exact).
    let unit_inverse = |m: &DMatrix<i64>, lower: bool| {
        let mut inv = DMatrix::<i64>::identity(n, n);
        for c in 0..n {
            let order: Vec<usize> = if lower {
                (0..n).collect()
            } else {
                (0..n).rev().collect()
            };
            for &i in &order {
                let s: i64 = (0..n)
                    .filter(|&k| k != i && ((k < i) == lower))
                    .map(|k| m[(i, k)] * inv[(k, c)])
                    .sum();
                inv[(i, c)] = i64::from(i == c) - s;
            }
        }
        inv
    };
    let t = &l * &u;
    let t_inv = unit_inverse(&u, false) * unit_inverse(&l, true);
    assert_eq!(&t * &t_inv, DMatrix::<i64>::identity(n, n));
    let mut a0 = DMatrix::<i64>::zeros(n, n);
    for i in 0..n - 1 {
        a0[(i, i + 1)] = 1;
    }
    for j in 0..n {
        a0[(n - 1, j)] = -a[j];
    }
    // Monic closed-loop polynomial, ascending: dyadic poles keep it exact.
    let mut d = vec![C64::new(1.0, 0.0)];
    for p in poles {
        let mut next = vec![C64::new(0.0, 0.0); d.len() + 1];
        for (j, c) in d.iter().enumerate() {
            next[j + 1] += c;
            next[j] -= c * p;
        }
        d = next;
    }
    let k0 = DMatrix::from_fn(1, n, |_, j| d[j].re - a[j] as f64);
    let f = |m: &DMatrix<i64>| m.map(|v| v as f64);
    let x = DMatrix::from_fn(n, n, |i, j| {
        (0..n)
            .map(|k| poles[j].powi(k as i32) * t[(i, k)] as f64)
            .sum::<C64>()
    });
    (
        f(&(&t * a0 * &t_inv)),
        f(&t.columns(n - 1, 1).into_owned()),
        k0 * f(&t_inv),
        x,
    )
}

#[test]
fn place_returns_the_exact_gain_on_ill_conditioned_systems() {
    // Clustered poles make the closed-loop eigenvectors nearly dependent (large
    // eigenvalue condition numbers), which amplifies the rounding of a plain f64
    // solve; the gain itself is exactly representable, so the refined solve must
    // return it to about its own rounding. One pole is an eigenvalue of A.
    let re = |v: &[f64]| v.iter().map(|&r| C64::new(r, 0.0)).collect::<Vec<_>>();
    let pair = |r: f64, i: f64| [C64::new(r, i), C64::new(r, -i)];
    let cases: Vec<(Vec<i64>, Vec<C64>, u64)> = vec![
        (vec![2, -1, 3, 0, 1], re(&[-1.0, -1.5, -2.0, -2.5, -3.0]), 1),
        (
            vec![1, 0, -2, 1, 3, -1],
            re(&[-1.0, -1.25, -1.5, -1.75, -2.0, -2.25]),
            2,
        ),
        (
            vec![1, 2, 0, -1, 1, 0, 2, -3],
            [
                pair(-1.0, 1.0).to_vec(),
                re(&[-1.5, -2.0, -2.5, -3.0, -3.5, -4.0]),
            ]
            .concat(),
            3,
        ),
        (
            vec![0, 1, 1, 0, -1, 2, 0, 1],
            re(&[-0.5, -0.75, -1.0, -1.25, -1.5, -1.75, -2.0, -2.25]),
            4,
        ),
        // (s + 2)(s - 1)(s^2 + 1): the pole -2 stays where A has it.
        (
            vec![-2, 1, -1, 1],
            [re(&[-2.0, -1.0]), pair(-1.5, 0.5).to_vec()].concat(),
            5,
        ),
    ];
    for (a_coeffs, poles, seed) in cases {
        let (a, b, k_exact, x) = known_gain_system(&a_coeffs, &poles, seed);
        let k = place(&a, &b, &poles).unwrap();
        assert!(
            (&k - &k_exact).norm() <= 4.0 * f64::EPSILON * k_exact.norm(),
            "{k} vs exact {k_exact}"
        );
        // The eigenvalues of A - B K, from the f64 eigensolver: each within the
        // first-order bound of a backward-stable solver, eps |A - B K| times the
        // eigenvalue's condition number |x_i| |row i of X^-1|.
        let x_inv = x.clone().try_inverse().unwrap();
        let closed = &a - &b * &k;
        let mut got = eigenvalues(&closed).unwrap();
        for (i, w) in poles.iter().enumerate() {
            let kappa = x.column(i).norm() * x_inv.row(i).norm();
            let bound = 8.0 * f64::EPSILON * closed.norm() * kappa;
            let (j, dist) = got
                .iter()
                .enumerate()
                .map(|(j, g)| (j, (g - w).norm()))
                .min_by(|p, q| p.1.total_cmp(&q.1))
                .unwrap();
            assert!(
                dist <= bound,
                "pole {w} missed by {dist:.3e} > {bound:.3e} (kappa {kappa:.2e})"
            );
            got.remove(j);
        }
    }
}

#[test]
fn place_rejects_impossible_requests() {
    let m2 = QuarterCar2::default();
    let (a, b) = (m2.a(), m2.b());
    let p = |v: &[(f64, f64)]| v.iter().map(|&(r, i)| C64::new(r, i)).collect::<Vec<_>>();
    assert!(matches!(
        place(&a, &b, &p(&[(-1.0, 0.0), (-1.0, 0.0)])),
        Err(DesignError::PoleRequest(_))
    ));
    assert!(matches!(
        place(&a, &b, &p(&[(-1.0, 1.0), (-2.0, 0.0)])),
        Err(DesignError::PoleRequest(_))
    ));
    assert!(matches!(
        place(&a, &b, &p(&[(-1.0, 0.0)])),
        Err(DesignError::PoleRequest(_))
    ));
    let unctrb = m(2, 1, &[1.0, 0.0]); // only x1 driven, x2' = 0 untouched
    assert!(matches!(
        place(&a, &unctrb, &p(&[(-1.0, 0.0), (-2.0, 0.0)])),
        Err(DesignError::PoleRequest(_))
    ));
}

#[test]
fn controllability_and_observability() {
    let car = QuarterCar4::default();
    assert!(is_controllable(&car.a(), &car.b()).unwrap());
    assert!(is_observable(&car.a(), &car.c()).unwrap());
    // Body position alone does not see the wheel (no coupling in the active model).
    assert!(!is_observable(&car.a(), &m(1, 4, &[0.0, 1.0, 0.0, 0.0])).unwrap());
    let a = m(2, 2, &[2.0, 0.0, 0.0, 0.5]);
    let b = m(2, 1, &[1.0, 0.0]);
    assert!(!is_controllable(&a, &b).unwrap());
    assert!(is_stabilisable(&a, &b, Domain::Discrete).unwrap());
    assert!(!is_stabilisable(&a, &m(2, 1, &[0.0, 1.0]), Domain::Discrete).unwrap());
    assert_eq!(ctrb(&a, &b).unwrap(), m(2, 2, &[1.0, 2.0, 0.0, 0.0]));
}

#[test]
fn dlqr_errors() {
    let a = m(2, 2, &[2.0, 0.0, 0.0, 0.5]);
    let q = DMatrix::identity(2, 2);
    let r = m(1, 1, &[1.0]);
    assert!(matches!(
        dlqr(&a, &m(2, 1, &[0.0, 1.0]), &q, &r),
        Err(DesignError::NotStabilisable(_))
    ));
    assert!(matches!(
        dlqr(&a, &m(3, 1, &[0.0, 1.0, 1.0]), &q, &r),
        Err(DesignError::Shape { name: "H", .. })
    ));
    assert!(matches!(
        dlqr(&a, &m(2, 1, &[1.0, 1.0]), &q, &m(1, 1, &[-1.0])),
        Err(DesignError::Invalid { name: "R", .. })
    ));
    assert!(matches!(
        dlqr(&a, &m(2, 1, &[1.0, f64::NAN]), &q, &r),
        Err(DesignError::NonFinite { name: "H" })
    ));
    assert!(matches!(
        dlqr(
            &a,
            &m(2, 1, &[1.0, 1.0]),
            &m(2, 2, &[1.0, 1.0, 0.0, 1.0]),
            &r
        ),
        Err(DesignError::Invalid { name: "Q", .. })
    ));
    // Q = 0 leaves the unstable mode 2 undetectable.
    assert!(matches!(
        dlqr(&a, &m(2, 1, &[1.0, 1.0]), &DMatrix::zeros(2, 2), &r),
        Err(DesignError::NotStabilisable(_))
    ));
}

/// Composite Simpson's rule of `f` over `[0, t]` with `steps` (even) intervals.
fn simpson(f: impl Fn(f64) -> DMatrix<f64>, t: f64, steps: usize) -> DMatrix<f64> {
    let h = t / steps as f64;
    let mut sum = f(0.0) + f(t);
    for i in 1..steps {
        sum += f(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    sum * (h / 3.0)
}

#[test]
fn sampled_cost_and_noise_are_the_integrals_they_state() {
    // Against quadrature of e^{F t}' M_c e^{F t} and e^{A s} E q E' e^{A' s} on a fine grid.
    use suspctl_design::control::{sampled_cost, sampled_noise};
    use suspctl_design::{Model, QuarterCar4Ride};
    let car = QuarterCar4Ride::default();
    let (a, b, dt) = (car.a(), car.b(), car.params.sample_time);
    let mut rng = suspctl_design::Rng::new(8);
    let l = DMatrix::from_fn(5, 5, |_, _| rng.normal());
    let m_c = &l * l.transpose();
    let mut f = DMatrix::zeros(5, 5);
    f.view_mut((0, 0), (4, 4)).copy_from(&a);
    f.view_mut((0, 4), (4, 1)).copy_from(&b);
    let want = simpson(
        |t| (&f * t).exp().transpose() * &m_c * (&f * t).exp(),
        dt,
        2000,
    );
    let got = sampled_cost(&a, &b, &m_c, dt).unwrap();
    assert!(
        (&got - &want).norm() <= 1e-8 * want.norm(),
        "{got} vs {want}"
    );
    let e = DMatrix::from_column_slice(4, 1, &[0.0, 0.0, -1.0, 0.0]);
    let want = simpson(
        |s| (&a * s).exp() * &e * e.transpose() * 0.3 * (&a * s).exp().transpose(),
        dt,
        2000,
    );
    let got = sampled_noise(&a, &e, 0.3, dt).unwrap();
    assert!(
        (&got - &want).norm() <= 1e-8 * want.norm(),
        "{got} vs {want}"
    );
}
