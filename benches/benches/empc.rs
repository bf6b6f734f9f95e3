//! On-line latency of explicit MPC: the search-tree lookup beside the
//! sequential search over the same regions, the full controller step, f64
//! and f32, and the same MPC QP solved on-line by Clarabel, all at seeded
//! states inside the feasible set. The tree's ratio to Clarabel comes from
//! one run of this file.
//!
//! Run: `cargo bench -p suspctl-benches --bench empc` (problems from
//! `SUSPCTL_EMPC_BENCH`, comma-separated, default `B2-N5-T1,B4-N5-T1`;
//! any of `suspctl_design::laws::empc::BENCHMARKS`; leaf kinds from
//! `SUSPCTL_EMPC_LEAVES`, default `candidates`, `law` for one law a leaf,
//! whose ids end in `_law`); then
//! `python benches/scripts/empc_medians.py` prints the run's medians and
//! the tree's ratio to Clarabel.
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::DVector;
use std::hint::black_box;
use std::time::Duration;
use suspctl_core::table::MAX_STATES;
use suspctl_core::{Controller, Mode, Real, State};
use suspctl_design::export::{observer_gain, write_table, AlignedBytes, Float};
use suspctl_design::laws::empc::{design_empc, EmpcSettings, OnlineSettings, BENCHMARKS};
use suspctl_design::mpqp::{sample_feasible, Leaves, TreeSettings};
use suspctl_design::solver::qp;
use suspctl_design::{Model, QuarterCar2, QuarterCar4};

/// Seeded feasible states cycled through (a power of two).
const STATES: usize = 1024;

fn empc(c: &mut Criterion) {
    let chosen = std::env::var("SUSPCTL_EMPC_BENCH").unwrap_or_else(|_| "B2-N5-T1,B4-N5-T1".into());
    for name in chosen.split(',').map(str::trim) {
        let Some(&(_, order, horizon, terminal)) = BENCHMARKS.iter().find(|b| b.0 == name) else {
            panic!("unknown problem {name}")
        };
        let model: Box<dyn Model> = if order == 2 {
            Box::new(QuarterCar2::default())
        } else {
            Box::new(QuarterCar4::default())
        };
        let e = design_empc(
            model.as_ref(),
            &EmpcSettings::benchmark(model.as_ref(), horizon, terminal),
            &mut |_| {},
        )
        .expect("benchmark design");
        let xs: Vec<Vec<f64>> = sample_feasible(&e.condensed().problem, STATES, 2026)
            .expect("states")
            .iter()
            .map(|x| x.iter().copied().collect())
            .collect();
        let l = observer_gain(model.as_ref(), None, None).expect("observer");
        let leaves = std::env::var("SUSPCTL_EMPC_LEAVES").unwrap_or_else(|_| "candidates".into());
        for kind in leaves.split(',').map(str::trim) {
            let leaves = Leaves::from_name(kind).expect("SUSPCTL_EMPC_LEAVES");
            let id = if leaves == Leaves::Law {
                format!("{name}_law")
            } else {
                name.to_string()
            };
            let online = e
                .online(&OnlineSettings {
                    tree: TreeSettings {
                        leaves,
                        ..TreeSettings::default()
                    },
                    ..OnlineSettings::default()
                })
                .expect("merge and tree");
            let b64 = AlignedBytes::new(
                &write_table(
                    model.as_ref(),
                    online.tables(),
                    &l,
                    Mode::Semiactive,
                    Float::F64,
                )
                .expect("table"),
            );
            let b32 = AlignedBytes::new(
                &write_table(
                    model.as_ref(),
                    online.tables(),
                    &l,
                    Mode::Semiactive,
                    Float::F32,
                )
                .expect("table"),
            );
            println!(
            "{id}: {} regions merged to {}, {} stored (mirror axis {:?}) on {} hyperplanes, tree {:?}; table {} bytes f32, {} bytes f64",
            online.merge.before,
            online.merge.after,
            online.regions(),
            online.mirror,
            online.hyperplanes(),
            online.tree,
            b32.len(),
            b64.len()
        );
            let cm = model.c();
            lookups::<f64>(c, &format!("{id}_f64"), &b64, &xs, &cm);
            lookups::<f32>(c, &format!("{id}_f32"), &b32, &xs, &cm);
        }
        // The same QP solved on-line with Clarabel (interior point, from cold).
        let p = &e.condensed().problem;
        let mut group = c.benchmark_group("empc_clarabel");
        group
            .measurement_time(Duration::from_secs(5))
            .sample_size(20);
        let mut i = 0;
        group.bench_function(format!("{name}_qp"), |b| {
            b.iter(|| {
                i = (i + 1) % STATES;
                let (h, f, a, bb) = p.qp_at(&xs[i]);
                qp(&h, &f, &a, &bb).expect("Clarabel")
            })
        });
        group.finish();
    }
}

/// Tree lookup, sequential search and the full step over one table.
fn lookups<T: Real>(
    c: &mut Criterion,
    id: &str,
    blob: &[u8],
    xs: &[Vec<f64>],
    cm: &nalgebra::DMatrix<f64>,
) {
    let ctl = Controller::<T>::from_bytes(blob).expect("valid table");
    let suspctl_core::Law::PiecewiseAffine(law) = *ctl.law() else {
        panic!("kind 3")
    };
    let xt: Vec<Vec<T>> = xs
        .iter()
        .map(|x| x.iter().map(|&v| T::of(v)).collect())
        .collect();
    let mut i = 0;
    c.bench_function(&format!("empc_tree_{id}"), |b| {
        b.iter(|| {
            i = (i + 1) % STATES;
            law.evaluate(black_box(&xt[i]))
        })
    });
    c.bench_function(&format!("empc_sequential_{id}"), |b| {
        b.iter(|| {
            i = (i + 1) % STATES;
            law.evaluate_sequential(black_box(&xt[i]))
        })
    });
    let n = law.order();
    let states: Vec<[T; MAX_STATES]> = xt
        .iter()
        .map(|x| {
            let mut a = [T::zero(); MAX_STATES];
            a[..n].copy_from_slice(x);
            a
        })
        .collect();
    let ys: Vec<[T; 2]> = xs
        .iter()
        .map(|x| {
            let y = cm * DVector::from_column_slice(x);
            [T::of(y[0]), T::of(y[1])]
        })
        .collect();
    let mut st = State::<T>::default();
    c.bench_function(&format!("empc_step_{id}"), |b| {
        b.iter(|| {
            i = (i + 1) % STATES;
            st.x_hat = states[i];
            ctl.step(black_box(&mut st), black_box(&ys[i]))
        })
    });
}

criterion_group!(benches, empc);
criterion_main!(benches);
