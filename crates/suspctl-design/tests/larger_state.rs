//! Tables, laws and `Controller::step` beyond the paper's 2 and 4 states: a
//! random 6-state plant, checked step by step against the step written out
//! here with nalgebra; and the region rule through core, design and tables.

use nalgebra::{DMatrix, DVector};
use suspctl_core::{Controller, Mode, State, Status, StepStatus, OUTSIDE};
use suspctl_design::export::{observer_gain, write_table, AlignedBytes, Float};
use suspctl_design::geometry::Polytope;
use suspctl_design::laws::{design_ogs, ControlLaw, OgsOptions, Passive};
use suspctl_design::sim::{simulate, simulate_table};
use suspctl_design::{Model, Params, QuarterCar2, Rng};

/// A random plant with one force input and two measurements.
struct Random {
    params: Params,
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    cd: DMatrix<f64>,
    cv: DMatrix<f64>,
}

impl Random {
    fn new(n: usize, seed: u64) -> Self {
        let mut r = Rng::new(seed);
        let mut m = |rows, cols, s: f64| DMatrix::from_fn(rows, cols, |_, _| s * r.normal());
        // Fast stable modes (eigenvalues near -40 +- 25 /s) keep the admissible
        // sets finitely determined within a few samples.
        let a = m(n, n, 10.0) - DMatrix::identity(n, n) * 40.0;
        Self {
            params: Params::default(),
            a,
            b: m(n, 1, 3e-3),
            c: m(2, n, 1.0),
            cd: m(1, n, 1.0),
            cv: m(1, n, 1.0),
        }
    }
}

impl Model for Random {
    fn params(&self) -> &Params {
        &self.params
    }
    fn a(&self) -> DMatrix<f64> {
        self.a.clone()
    }
    fn b(&self) -> DMatrix<f64> {
        self.b.clone()
    }
    fn c(&self) -> DMatrix<f64> {
        self.c.clone()
    }
    fn deflection_rows(&self) -> (DMatrix<f64>, DMatrix<f64>) {
        (self.cd.clone(), self.cv.clone())
    }
    fn x0(&self) -> Vec<f64> {
        vec![0.01; self.a.nrows()]
    }
}

#[test]
fn six_state_table_steps_like_the_written_out_controller() {
    let model = Random::new(6, 6);
    let n = 6;
    // A state box keeps every set bounded, so each LP has a finite optimum.
    let state_box = Some(Polytope::from_box(&[-1.0; 6], &[1.0; 6]).unwrap());
    let opts = OgsOptions {
        rho: Some(vec![1e8, 1e10]),
        state_constraints: state_box,
        ..OgsOptions::default()
    };
    let ogs = design_ogs(&model, &opts.settings(&model).unwrap()).unwrap();
    let l = observer_gain(&model, None, None).unwrap();
    let blob = AlignedBytes::new(
        &write_table(&model, ogs.tables(), &l, Mode::Semiactive, Float::F64).unwrap(),
    );
    let ctl = Controller::<f64>::from_bytes(&blob).unwrap();
    assert_eq!(ctl.header().n, 6);
    let (g, h) = model.discretize().unwrap();
    let (c, p) = (model.c(), model.params);
    let damper = p.damper().unwrap();
    let mut rng = Rng::new(60);
    // States on the scale of the largest region, so some fall outside it.
    let scale = 0.5 * ogs.regions()[0].b().amin();
    let (mut inside, mut outside) = (0, 0);
    for _ in 0..500 {
        let x = DVector::from_fn(n, |_, _| scale * rng.normal());
        let y = &c * &x + DVector::from_fn(2, |_, _| 1e-3 * rng.normal());
        let mut st = State::<f64>::default();
        st.x_hat[..n].copy_from_slice(x.as_slice());
        let cmd = ctl.step(&mut st, &[y[0], y[1]]);
        // Written out: correction, highest region holding x_c, clip, damper rule, prediction.
        let xc = &x + &l * (&y - &c * &x);
        let found = (0..ogs.regions().len())
            .rev()
            .find(|&i| ogs.regions()[i].contains_point(xc.as_slice(), 0.0));
        let k = &ogs.gains()[found.unwrap_or(0)];
        let u = (-k.dot(&xc)).clamp(-p.u_max, p.u_max);
        let (d, v) = model.deflection(xc.as_slice());
        let f = damper.coefficient(u, d, v).unwrap();
        let x_next = &g * &xc + &h * damper.force(f, d, v).unwrap();
        assert_eq!(cmd.region, found.map_or(OUTSIDE, |i| i + 1));
        assert!(
            (cmd.u_target - u).abs() <= 1e-9 * u.abs().max(1.0),
            "{} vs {u}",
            cmd.u_target
        );
        assert!((cmd.f - f).abs() <= 1e-9 * f, "{} vs {f}", cmd.f);
        assert!(
            (DVector::from_column_slice(&st.x_hat[..n]) - &x_next).amax()
                <= 1e-12 * x_next.amax().max(1.0)
        );
        if found.is_some() {
            inside += 1
        } else {
            outside += 1
        }
    }
    assert!(
        inside > 25 && outside > 25,
        "both cases exercised: {inside} inside, {outside} outside"
    );
}

#[test]
fn outside_every_region_is_region_zero_everywhere_and_never_one() {
    let model = QuarterCar2::default();
    let ogs = design_ogs(&model, &OgsOptions::default().settings(&model).unwrap()).unwrap();
    let far = [0.5, 5.0]; // well outside the largest region
    assert!(!ogs.regions()[0].contains_point(&far, 0.0));
    // Core law and design evaluation.
    let e = ogs.law().unwrap().evaluate(&far).unwrap();
    assert_eq!((e.region, e.status), (OUTSIDE, Status::Outside));
    assert_eq!(ogs.evaluate(&far).unwrap().region, 0);
    assert_eq!(ogs.demand(&far).unwrap().region, 0);
    // Simulation records, of the law and of its table.
    assert_eq!(
        simulate(&model, &ogs, &far, 1, Mode::Active, None)
            .unwrap()
            .region,
        vec![0]
    );
    let l = observer_gain(&model, None, None).unwrap();
    let blob = AlignedBytes::new(
        &write_table(&model, ogs.tables(), &l, Mode::Active, Float::F64).unwrap(),
    );
    let ctl = Controller::<f64>::from_bytes(&blob).unwrap();
    let mut st = State::<f64>::default();
    st.x_hat[..2].copy_from_slice(&far);
    let cmd = ctl.step(&mut st, &far); // C = I, so no innovation
    assert_eq!((cmd.region, cmd.status), (0, StepStatus::OutsideRegions));
    assert_eq!(
        simulate_table(&model, &ctl, &far, 1, None).unwrap().region[0],
        0
    );
    // A law without regions reports the same 0; inside, regions count from 1.
    assert_eq!(
        Passive::new(1500.0).unwrap().demand(&far).unwrap().region,
        0
    );
    assert_eq!(
        ogs.evaluate(&[0.0, 0.0]).unwrap().region,
        ogs.regions().len()
    );
}
