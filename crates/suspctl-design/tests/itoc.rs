//! The infinite-horizon controller: at the horizon it reports, a longer
//! horizon changes no move of the optimal plan at seeded states of its
//! initial set (the defining property, checked by a second design).

use suspctl_design::laws::empc::{design_empc, design_itoc, EmpcSettings, Terminal};
use suspctl_design::mpqp::sample_feasible;
use suspctl_design::QuarterCar2;

#[test]
fn the_infinite_horizon_law_does_not_change_five_steps_later() {
    let model = QuarterCar2::default();
    let start = EmpcSettings::benchmark(&model, 10, Terminal::None);
    let it = design_itoc(&model, &start, 30, &mut |_| {}).unwrap();
    let report = it.itoc().expect("an ITOC design says how it got there");
    assert!(it.partial().is_none(), "{:?}", report.tried);
    let n = it.settings().horizon;
    assert!(
        n >= 10 && report.tried.last().is_some_and(|t| t.0 == n && t.2 == 0),
        "{:?}",
        report.tried
    );
    let longer = design_empc(
        &model,
        &EmpcSettings::benchmark(&model, n + 5, Terminal::None),
        &mut |_| {},
    )
    .unwrap();
    // Initial states: the feasible set of the lqr_invariant problem at N0 = 10.
    let x0 = design_empc(
        &model,
        &EmpcSettings::benchmark(&model, 10, Terminal::LqrInvariant),
        &mut |_| {},
    )
    .unwrap();
    for x in sample_feasible(&x0.condensed().problem, 3000, 4).unwrap() {
        // The whole optimal input sequence, not only the first move: the
        // infinite-horizon plan's first N moves.
        let (_, a) = it.solution().evaluate(x.as_slice()).expect("X0 is covered");
        let (_, b) = longer
            .solution()
            .evaluate(x.as_slice())
            .expect("X0 is covered");
        let gap = (0..n).map(|k| (a[k] - b[k]).abs()).fold(0.0, f64::max);
        assert!(
            gap <= 1e-9 * 3000.0,
            "{x}: the first {n} moves differ by {gap} N from those at N = {}",
            n + 5
        );
    }
}

#[test]
fn empc_options_apply_to_the_benchmark_conventions_and_name_a_bad_box() {
    use suspctl_design::laws::empc::EmpcOptions;
    use suspctl_design::DesignError;
    let model = QuarterCar2::default();
    let base = EmpcOptions {
        horizon: 4,
        terminal: None,
        q: None,
        r: None,
        state_box: None,
        mpqp: Default::default(),
    };
    assert_eq!(
        base.settings(&model).unwrap(),
        EmpcSettings::benchmark(&model, 4, Terminal::LqrInvariant)
    );
    let q = nalgebra::DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![2.0, 0.5]));
    let s = EmpcOptions {
        q: Some(q.clone()),
        r: Some(3e-9),
        state_box: Some(vec![0.2]),
        ..base.clone()
    }
    .settings(&model)
    .unwrap();
    assert_eq!((s.q, s.r, s.state_box), (q, 3e-9, vec![0.2, 0.2]));
    assert_eq!(
        EmpcOptions {
            state_box: Some(vec![0.2, 0.3]),
            ..base.clone()
        }
        .settings(&model)
        .unwrap()
        .state_box,
        vec![0.2, 0.3]
    );
    let wrong = EmpcOptions {
        state_box: Some(vec![0.2; 3]),
        ..base
    };
    match wrong.settings(&model) {
        Err(DesignError::Shape { name, .. }) => assert_eq!(name, "state_box"),
        other => panic!("{other:?}"),
    }
}
