//! Runs `Controller::step` of one paper controller over seeded states, one
//! call per state through `step_once`, for `scripts/instruction_counts.sh`
//! (valgrind callgrind counts the instructions of each call). OGS and dVSC
//! run from the paper's x0 scaled and perturbed; eMPC (B2-N5-T1 or
//! B4-N5-T1, table kind 3) from seeded states inside its feasible set,
//! then from one state per lookup path (`EmpcTables::path_states`: every walk, and
//! every candidate of every leaf), so its worst case covers every path.
//!
//! Designing an eMPC under valgrind would take minutes, so `--prepare`
//! designs natively and caches the table and states in the temp directory
//! (always anew, overwriting any cache); a later run with the same
//! arguments only loads them.
//!
//! `--copies K` builds the eMPC search tree with `TreeSettings::copies`
//! = K (default: the default settings), to measure what flash buys;
//! `empclaw` builds the law-leaf tree (`Leaves::Law`) of the same problem;
//! `--hot-share S` sets `OnlineSettings::hot_share` (1 tries no region
//! before the walk); `--problem NAME` designs that benchmark problem
//! (`BENCHMARKS`, of the name's order) instead of B2-N5-T1 / B4-N5-T1.
//! `--prepare` prints the table's figures as one line of JSON (regions
//! stored, tree nodes, leaves, depth, f32/f64 table bytes, design and
//! on-line seconds) for `benches/scripts/empc_structures.sh`.
//!
//! Usage: `step_count <ogs|dvsc|empc|empclaw><2|4>_<f32|f64> [states] [--copies K] [--hot-share S] [--problem NAME] [--prepare]`
use std::hint::black_box;
use suspctl_core::{Command, Controller, Mode, Real, State};
use suspctl_design::export::{observer_gain, write_table, AlignedBytes, Float};
use suspctl_design::laws::empc::{design_empc, EmpcSettings, OnlineSettings, BENCHMARKS};
use suspctl_design::laws::{design_dvsc, design_ogs, DvscSettings, DvscTime, OgsSettings};
use suspctl_design::mpqp::{sample_feasible, Leaves, TreeSettings};
use suspctl_design::{Model, QuarterCar2, QuarterCar4, Result, Rng};

/// One controller step; never inlined so callgrind can isolate it.
#[inline(never)]
fn step_once<T: Real>(ctl: &Controller<'_, T>, st: &mut State<T>, y: [T; 2]) -> Command<T> {
    ctl.step(st, &y)
}

fn run<T: Real>(blob: &AlignedBytes, model: &dyn Model, states: &[Vec<f64>]) {
    let ctl = Controller::<T>::from_bytes(blob).expect("valid table");
    let c = model.c();
    for x in states {
        let y = &c * nalgebra::DVector::from_column_slice(x);
        let mut st = State::<T>::default();
        for (d, v) in st.x_hat.iter_mut().zip(x) {
            *d = T::of(*v);
        }
        black_box(step_once(&ctl, &mut st, [T::of(y[0]), T::of(y[1])]));
    }
}

fn main() -> Result<()> {
    let which = std::env::args().nth(1).unwrap_or_else(|| "ogs4_f32".into());
    let count: usize = std::env::args()
        .nth(2)
        .and_then(|s| s.parse().ok())
        .unwrap_or(256);
    let order4 = which
        .trim_start_matches(|c: char| c.is_ascii_alphabetic())
        .starts_with('4');
    let model: Box<dyn Model> = if order4 {
        Box::new(QuarterCar4::default())
    } else {
        Box::new(QuarterCar2::default())
    };
    let model = model.as_ref();
    let l = observer_gain(model, None, None)?;
    let float = if which.ends_with("f32") {
        Float::F32
    } else {
        Float::F64
    };
    // Seeded states: the paper's x0 scaled and perturbed.
    let mut rng = Rng::new(0x5eed);
    let mut states: Vec<Vec<f64>> = (0..count)
        .map(|_| {
            let s = rng.range(-1.0, 1.0);
            model
                .x0()
                .iter()
                .map(|v| v * s + 0.01 * rng.range(-1.0, 1.0))
                .collect()
        })
        .collect();
    let args: Vec<String> = std::env::args().collect();
    // The value after flag `name`, if the flag is given.
    fn value<V: std::str::FromStr>(args: &[String], name: &'static str) -> Result<Option<V>> {
        args.iter()
            .position(|a| a == name)
            .map(|k| {
                args.get(k + 1)
                    .and_then(|s| s.parse::<V>().ok())
                    .ok_or_else(|| suspctl_design::DesignError::Invalid {
                        name,
                        reason: "needs a value of its kind".into(),
                    })
            })
            .transpose()
    }
    let copies: Option<usize> = value(&args, "--copies")?;
    let hot_share: Option<f64> = value(&args, "--hot-share")?;
    let problem: Option<String> = value(&args, "--problem")?;
    let name = problem
        .clone()
        .unwrap_or_else(|| if order4 { "B4-N5-T1" } else { "B2-N5-T1" }.into());
    let Some(&(_, order, horizon, terminal)) = BENCHMARKS.iter().find(|b| b.0 == name) else {
        return Err(suspctl_design::DesignError::Invalid {
            name: "--problem",
            reason: format!("{name} is not a benchmark problem"),
        });
    };
    if order != model.order() {
        return Err(suspctl_design::DesignError::Invalid {
            name: "--problem",
            reason: format!(
                "{name} is of order {order}, the controller of {}",
                model.order()
            ),
        });
    }
    // `empclaw<order>`: the law-leaf tree (`Leaves::Law`).
    let law_leaves = which.starts_with("empclaw");
    let leaves = if law_leaves {
        Leaves::Law
    } else {
        Leaves::Candidates
    };
    let tree = TreeSettings {
        copies: copies.unwrap_or(TreeSettings::default().copies),
        leaves,
        ..TreeSettings::default()
    };
    let tag = copies.map(|c| format!("_copies{c}")).unwrap_or_default()
        + &hot_share.map(|h| format!("_hot{h}")).unwrap_or_default()
        + &problem.map(|p| format!("_{p}")).unwrap_or_default();
    let cache = std::env::temp_dir().join(format!("suspctl_step_count_{which}_{count}{tag}.bin"));
    let prepare = args.iter().any(|a| a == "--prepare");
    // `--prepare` always designs anew: a cache left by another build (an
    // interrupted run) would otherwise be counted as this one's.
    if let Some((table, states)) = std::fs::read(&cache)
        .ok()
        .filter(|_| !prepare)
        .and_then(|b| unpack(&b, model.order()))
    {
        return run_table(&table, model, &states, float);
    }
    let table = if which.starts_with("ogs") {
        write_table(
            model,
            design_ogs(model, &OgsSettings::defaults(model))?.tables(),
            &l,
            Mode::Semiactive,
            float,
        )?
    } else if which.starts_with("dvsc") {
        write_table(
            model,
            design_dvsc(model, &DvscSettings::paper(model, DvscTime::Discrete)?)?.tables(),
            &l,
            Mode::Semiactive,
            float,
        )?
    } else {
        let start = std::time::Instant::now();
        let e = design_empc(
            model,
            &EmpcSettings::benchmark(model, horizon, terminal),
            &mut |_| {},
        )?;
        let designed = start.elapsed().as_secs_f64();
        states = sample_feasible(&e.condensed().problem, count, 0x5eed)?
            .iter()
            .map(|x| x.iter().copied().collect())
            .collect();
        let d = OnlineSettings::default();
        let online = e.online(&OnlineSettings {
            tree,
            hot_share: hot_share.unwrap_or(d.hot_share),
            ..d
        })?;
        let built = start.elapsed().as_secs_f64() - designed;
        states.extend(online.path_states()?.into_iter().map(|p| p.x));
        if prepare {
            let bytes =
                |f| write_table(model, online.tables(), &l, Mode::Semiactive, f).map(|t| t.len());
            let t = &online.tree;
            println!(
                "{{\"problem\": \"{name}\", \"leaves\": \"{}\", \"regions\": {}, \"stored\": {}, \"nodes\": {}, \"leaf_count\": {}, \"depth\": {}, \"worst_rows\": {}, \"bytes_f32\": {}, \"bytes_f64\": {}, \"design_s\": {designed:.1}, \"online_s\": {built:.1}, \"tree_s\": {:.1}}}",
                leaves.name(),
                online.merge.before,
                online.regions(),
                t.nodes,
                t.leaves,
                t.depth,
                t.worst_rows,
                bytes(Float::F32)?,
                bytes(Float::F64)?,
                t.seconds,
            );
        }
        write_table(model, online.tables(), &l, Mode::Semiactive, float)?
    };
    if prepare {
        std::fs::write(&cache, pack(&table, &states)).map_err(|e| {
            suspctl_design::DesignError::Invalid {
                name: "cache",
                reason: e.to_string(),
            }
        })?;
        return Ok(());
    }
    run_table(&table, model, &states, float)
}

fn run_table(table: &[u8], model: &dyn Model, states: &[Vec<f64>], float: Float) -> Result<()> {
    let blob = AlignedBytes::new(table);
    match float {
        Float::F32 => run::<f32>(&blob, model, states),
        Float::F64 => run::<f64>(&blob, model, states),
    }
    Ok(())
}

/// Table length (u64 LE), the table, then the states (f64 LE).
fn pack(table: &[u8], states: &[Vec<f64>]) -> Vec<u8> {
    let mut out = (table.len() as u64).to_le_bytes().to_vec();
    out.extend_from_slice(table);
    out.extend(states.iter().flatten().flat_map(|v| v.to_le_bytes()));
    out
}

fn unpack(b: &[u8], n: usize) -> Option<(Vec<u8>, Vec<Vec<f64>>)> {
    let len = u64::from_le_bytes(b.get(..8)?.try_into().ok()?) as usize;
    let table = b.get(8..8 + len)?.to_vec();
    let vals: Vec<f64> = b
        .get(8 + len..)?
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
        .collect();
    Some((table, vals.chunks_exact(n).map(<[f64]>::to_vec).collect()))
}
