//! On-line latency of suspctl-core: the damper rule and the region lookup of
//! the paper's OGS and dVSC controllers, f64 and f32, over seeded states.
//!
//! Run: `cargo bench -p suspctl-benches --bench online`
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::DVector;
use std::hint::black_box;
use suspctl_core::table::MAX_STATES;
use suspctl_core::{Controller, Damper, EllipsoidLaw, Mode, PolytopeLaw, Real, State};
use suspctl_design::export::{observer_gain, write_table, AlignedBytes, Float, LawTables};
use suspctl_design::geometry::Polytope;
use suspctl_design::laws::{
    design_dvsc, design_ogs, Dvsc, DvscSettings, DvscTime, Ogs, OgsSettings,
};
use suspctl_design::{Model, QuarterCar2, QuarterCar4, Rng};

/// Number of seeded states cycled through (a power of two).
const STATES: usize = 1024;

/// States uniformly along random rays from the origin (inside `p`) to the
/// boundary of `p`: all inside the region.
fn states_in_polytope(p: &Polytope, rng: &mut Rng) -> Vec<Vec<f64>> {
    (0..STATES)
        .map(|_| {
            let d = DVector::from_fn(p.dim(), |_, _| rng.normal());
            let t = (p.a() * &d)
                .iter()
                .zip(p.b().iter())
                .filter(|(ad, _)| **ad > 0.0)
                .map(|(ad, b)| b / ad)
                .fold(f64::INFINITY, f64::min);
            (d * (t * rng.uniform())).iter().copied().collect()
        })
        .collect()
}

fn to_f32(v: &[f64]) -> Vec<f32> {
    v.iter().map(|&x| x as f32).collect()
}

fn lookups(c: &mut Criterion) {
    let models: [(&str, &dyn Model); 2] = [
        ("order2", &QuarterCar2::default()),
        ("order4", &QuarterCar4::default()),
    ];
    for (name, model) in models {
        let n = model.order();
        // One generator per model, drawn from in this order: the OGS lookup
        // states, the dVSC ones, then the OGS step states.
        let mut rng = Rng::new(0x5eed_0000 + n as u64);
        // One cursor through the states, shared by the four lookups.
        let mut i = 0;
        let ogs = design_ogs(model, &OgsSettings::defaults(model)).expect("paper OGS");
        let region1 = &ogs.regions()[0];
        let ogs_xs = states_in_polytope(region1, &mut rng);
        bench_ogs_lookups(c, name, n, &ogs, &ogs_xs, &mut i);

        let dvsc = design_dvsc(
            model,
            &DvscSettings::paper(model, DvscTime::Discrete).expect("paper data"),
        )
        .expect("paper dVSC");
        let dvsc_xs = states_in_first_ellipsoid(&dvsc, n, &mut rng);
        bench_dvsc_lookups(c, name, n, &dvsc, &dvsc_xs, &mut i);

        // The full controller step over the exported tables, from the same states.
        let ogs_states = states_in_polytope(region1, &mut rng);
        bench_steps(
            c,
            name,
            model,
            [
                ("ogs", ogs.tables(), &ogs_states),
                ("dvsc", dvsc.tables(), &dvsc_xs),
            ],
        );
    }
}

/// Benchmarks `evaluate` on each of `xs` in turn, moving the cursor `i`
/// one state on per call.
fn bench_cycle<X, R>(
    c: &mut Criterion,
    id: &str,
    i: &mut usize,
    xs: &[X],
    mut evaluate: impl FnMut(&X) -> R,
) {
    c.bench_function(id, |b| {
        b.iter(|| {
            *i = (*i + 1) % STATES;
            evaluate(black_box(&xs[*i]))
        })
    });
}

/// `ogs_lookup_{name}_f64` (the design's law) and `_f32` (the core's
/// `PolytopeLaw` over the tables in f32), over `xs`.
fn bench_ogs_lookups(
    c: &mut Criterion,
    name: &str,
    n: usize,
    ogs: &Ogs,
    xs: &[Vec<f64>],
    i: &mut usize,
) {
    let law = ogs.law().expect("OGS law");
    bench_cycle(c, &format!("ogs_lookup_{name}_f64"), i, xs, |x| {
        law.evaluate(x)
    });
    let LawTables::Polytopes {
        starts,
        facets,
        offsets,
        gains,
        symmetric,
        ..
    } = ogs.tables()
    else {
        unreachable!("OGS has polytopes")
    };
    let (f, o, g) = (to_f32(facets), to_f32(offsets), to_f32(gains));
    let law32 = PolytopeLaw::new(n, 3000.0_f32, &f, &o, starts, &g)
        .expect("f32 OGS law")
        .symmetric(symmetric);
    let xs32: Vec<Vec<f32>> = xs.iter().map(|x| to_f32(x)).collect();
    bench_cycle(c, &format!("ogs_lookup_{name}_f32"), i, &xs32, |x| {
        law32.evaluate(x)
    });
}

/// States inside dVSC's G_1: x = sqrt(c_1) L^-T z with |z| <= 1 and R_1 = L L'.
fn states_in_first_ellipsoid(dvsc: &Dvsc, n: usize, rng: &mut Rng) -> Vec<Vec<f64>> {
    let l = dvsc.shapes()[0].clone().cholesky().expect("R_1 > 0").l();
    let lt_inv = l.transpose().try_inverse().expect("invertible");
    (0..STATES)
        .map(|_| {
            let z = unit_ball_point(n, rng);
            (&lt_inv * z * dvsc.levels()[0].sqrt())
                .iter()
                .copied()
                .collect()
        })
        .collect()
}

/// `dvsc_lookup_{name}_f64` (the design's law) and `_f32` (the core's
/// `EllipsoidLaw` over the tables in f32), over `xs`.
fn bench_dvsc_lookups(
    c: &mut Criterion,
    name: &str,
    n: usize,
    dvsc: &Dvsc,
    xs: &[Vec<f64>],
    i: &mut usize,
) {
    let law = dvsc.law().expect("dVSC law");
    bench_cycle(c, &format!("dvsc_lookup_{name}_f64"), i, xs, |x| {
        law.evaluate(x)
    });
    let LawTables::Ellipsoids {
        shapes,
        levels,
        gains,
        ..
    } = dvsc.tables()
    else {
        unreachable!("dVSC has ellipsoids")
    };
    let (r, lv, g) = (to_f32(shapes), to_f32(levels), to_f32(gains));
    let law32 = EllipsoidLaw::new(n, 3000.0_f32, &r, &lv, &g)
        .expect("f32 dVSC law")
        .assume_nested(dvsc.nested());
    let xs32: Vec<Vec<f32>> = xs.iter().map(|x| to_f32(x)).collect();
    bench_cycle(c, &format!("dvsc_lookup_{name}_f32"), i, &xs32, |x| {
        law32.evaluate(x)
    });
}

/// `step_{law}_{name}_f64` and `_f32` for each law's tables and states,
/// with the model's observer gain.
fn bench_steps(
    c: &mut Criterion,
    name: &str,
    model: &dyn Model,
    laws: [(&str, LawTables<'_>, &Vec<Vec<f64>>); 2],
) {
    let l = observer_gain(model, None, None).expect("observer");
    for (law_name, tables, states) in laws {
        let ys = measurements(model, states);
        bench_step::<f64>(
            c,
            &format!("step_{law_name}_{name}_f64"),
            model,
            tables,
            &l,
            Float::F64,
            states,
            &ys,
        );
        bench_step::<f32>(
            c,
            &format!("step_{law_name}_{name}_f32"),
            model,
            tables,
            &l,
            Float::F32,
            states,
            &ys,
        );
    }
}

/// The measurement `y = C x` of each state.
fn measurements(model: &dyn Model, states: &[Vec<f64>]) -> Vec<[f64; 2]> {
    let cm = model.c();
    states
        .iter()
        .map(|x| {
            let y = &cm * DVector::from_column_slice(x);
            [y[0], y[1]]
        })
        .collect()
}

/// Benchmarks `Controller::step` with the estimate set to each seeded state
/// and the matching measurement (the law sees the state itself).
#[allow(clippy::too_many_arguments)]
fn bench_step<T: Real>(
    c: &mut Criterion,
    id: &str,
    model: &dyn Model,
    tables: LawTables<'_>,
    l: &nalgebra::DMatrix<f64>,
    float: Float,
    states: &[Vec<f64>],
    ys: &[[f64; 2]],
) {
    let blob =
        AlignedBytes::new(&write_table(model, tables, l, Mode::Semiactive, float).expect("table"));
    let ctl = Controller::<T>::from_bytes(&blob).expect("valid table");
    let xs: Vec<[T; MAX_STATES]> = states
        .iter()
        .map(|x| {
            let mut a = [T::zero(); MAX_STATES];
            for (d, s) in a.iter_mut().zip(x) {
                *d = T::of(*s);
            }
            a
        })
        .collect();
    let ys: Vec<[T; 2]> = ys.iter().map(|y| [T::of(y[0]), T::of(y[1])]).collect();
    let mut i = 0;
    let mut st = State::<T>::default();
    c.bench_function(id, |b| {
        b.iter(|| {
            i = (i + 1) % STATES;
            st.x_hat = xs[i];
            ctl.step(black_box(&mut st), black_box(&ys[i]))
        })
    });
}

/// A random point of the unit ball in R^n.
fn unit_ball_point(n: usize, rng: &mut Rng) -> DVector<f64> {
    let d = DVector::from_fn(n, |_, _| rng.normal());
    let r = rng.uniform().powf(1.0 / n as f64);
    &d / d.norm() * r
}

fn damper(c: &mut Criterion) {
    let d64 = Damper::new(14345.0_f64, 800.0, 3000.0).expect("paper damper");
    let d32 = Damper::new(14345.0_f32, 800.0, 3000.0).expect("paper damper");
    c.bench_function("damper_coefficient_f64", |b| {
        b.iter(|| d64.coefficient(black_box(-250.0), black_box(0.004), black_box(-0.3)))
    });
    c.bench_function("damper_coefficient_f32", |b| {
        b.iter(|| d32.coefficient(black_box(-250.0), black_box(0.004), black_box(-0.3)))
    });
}

criterion_group!(benches, damper, lookups);
criterion_main!(benches);
