//! Runs `Controller::step` of one paper controller over seeded states, one
//! call per state through `step_once`, for `scripts/instruction_counts.sh`
//! (valgrind callgrind counts the instructions of each call). OGS and dVSC
//! run from the paper's x0 scaled and perturbed; eMPC (B2-N5-T1 or
//! B4-N5-T1, table kind 3) from seeded states inside its feasible set,
//! then from one state per lookup path (`EmpcTables::path_states`: every walk, and
//! every candidate of every leaf), so its worst case covers every path.
//! `ogsvalve4` is the OGS table holding a valve map (the test fixture
//! `tests/fixtures/cdc_valve.rs`, as `export_tables` writes it), which
//! commands a current too.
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
//! Usage: `step_count <ogs|ogsvalve|dvsc|empc|empclaw><2|4>_<f32|f64> [states] [--copies K] [--hot-share S] [--problem NAME] [--prepare]`
use nalgebra::DMatrix;
use std::hint::black_box;
use std::path::{Path, PathBuf};
use suspctl_core::{Command, Controller, Mode, Real, State};
use suspctl_design::export::{observer_gain, write_sensed_table, write_table, AlignedBytes, Float};
use suspctl_design::laws::empc::{
    design_empc, EmpcSettings, EmpcTables, OnlineSettings, Terminal, BENCHMARKS,
};
use suspctl_design::laws::{design_dvsc, design_ogs, DvscSettings, DvscTime, OgsSettings};
use suspctl_design::mpqp::{sample_feasible, Leaves, TreeSettings};
use suspctl_design::{DesignError, Model, QuarterCar2, QuarterCar4, Result, Rng, Sensor};

include!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../tests/fixtures/cdc_valve.rs"
));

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

/// The command line: `<which> [states] [--copies K] [--hot-share S]
/// [--problem NAME] [--prepare]`.
struct Args {
    /// The controller, table precision and model order, as `empc4_f32`.
    which: String,
    /// How many seeded states (256 if absent or not a number).
    count: usize,
    copies: Option<usize>,
    hot_share: Option<f64>,
    problem: Option<String>,
    prepare: bool,
}

impl Args {
    /// Reads the process's arguments; a flag given without a value of its
    /// kind is an error naming the flag.
    fn parse() -> Result<Self> {
        let args: Vec<String> = std::env::args().collect();
        Ok(Self {
            which: args.get(1).cloned().unwrap_or_else(|| "ogs4_f32".into()),
            count: args.get(2).and_then(|s| s.parse().ok()).unwrap_or(256),
            copies: flag_value(&args, "--copies")?,
            hot_share: flag_value(&args, "--hot-share")?,
            problem: flag_value(&args, "--problem")?,
            prepare: args.iter().any(|a| a == "--prepare"),
        })
    }

    /// Whether `which` names an order-4 controller (the digit after its letters).
    fn order4(&self) -> bool {
        self.which
            .trim_start_matches(|c: char| c.is_ascii_alphabetic())
            .starts_with('4')
    }

    /// The paper's quarter car of `which`'s order.
    fn model(&self) -> Box<dyn Model> {
        if self.order4() {
            Box::new(QuarterCar4::default())
        } else {
            Box::new(QuarterCar2::default())
        }
    }

    fn float(&self) -> Float {
        if self.which.ends_with("f32") {
            Float::F32
        } else {
            Float::F64
        }
    }

    /// `empclaw<order>`: the law-leaf tree (`Leaves::Law`).
    fn leaves(&self) -> Leaves {
        if self.which.starts_with("empclaw") {
            Leaves::Law
        } else {
            Leaves::Candidates
        }
    }

    /// The eMPC search tree's settings: `--copies` and `leaves` over the defaults.
    fn tree(&self) -> TreeSettings {
        TreeSettings {
            copies: self.copies.unwrap_or(TreeSettings::default().copies),
            leaves: self.leaves(),
            ..TreeSettings::default()
        }
    }

    /// The cache of these arguments' table and states in the temp directory.
    fn cache_file(&self) -> PathBuf {
        let Self {
            which,
            count,
            copies,
            hot_share,
            problem,
            ..
        } = self;
        let tag = copies.map(|c| format!("_copies{c}")).unwrap_or_default()
            + &hot_share.map(|h| format!("_hot{h}")).unwrap_or_default()
            + &problem
                .as_ref()
                .map(|p| format!("_{p}"))
                .unwrap_or_default();
        std::env::temp_dir().join(format!("suspctl_step_count_{which}_{count}{tag}.bin"))
    }
}

/// The value after flag `name`, if the flag is given.
fn flag_value<V: std::str::FromStr>(args: &[String], name: &'static str) -> Result<Option<V>> {
    args.iter()
        .position(|a| a == name)
        .map(|k| {
            args.get(k + 1)
                .and_then(|s| s.parse::<V>().ok())
                .ok_or_else(|| DesignError::Invalid {
                    name,
                    reason: "needs a value of its kind".into(),
                })
        })
        .transpose()
}

/// An eMPC benchmark problem of `BENCHMARKS`.
struct Problem {
    name: String,
    horizon: usize,
    terminal: Terminal,
}

/// The problem `--problem` names (B2-N5-T1 / B4-N5-T1 by the model's order
/// if absent); it must be a benchmark problem of the model's order.
fn benchmark_problem(args: &Args, model: &dyn Model) -> Result<Problem> {
    let name = args.problem.clone().unwrap_or_else(|| {
        if args.order4() {
            "B4-N5-T1"
        } else {
            "B2-N5-T1"
        }
        .into()
    });
    let Some(&(_, order, horizon, terminal)) = BENCHMARKS.iter().find(|b| b.0 == name) else {
        return Err(DesignError::Invalid {
            name: "--problem",
            reason: format!("{name} is not a benchmark problem"),
        });
    };
    if order != model.order() {
        return Err(DesignError::Invalid {
            name: "--problem",
            reason: format!(
                "{name} is of order {order}, the controller of {}",
                model.order()
            ),
        });
    }
    Ok(Problem {
        name,
        horizon,
        terminal,
    })
}

/// Seeded states: the paper's x0 scaled and perturbed.
fn seeded_states(model: &dyn Model, count: usize) -> Vec<Vec<f64>> {
    let mut rng = Rng::new(0x5eed);
    (0..count)
        .map(|_| {
            let s = rng.range(-1.0, 1.0);
            model
                .x0()
                .iter()
                .map(|v| v * s + 0.01 * rng.range(-1.0, 1.0))
                .collect()
        })
        .collect()
}

/// The table `which` names and the states to run it from: OGS and dVSC
/// from the seeded states, eMPC from its own (`empc_table`).
fn table_for(
    args: &Args,
    model: &dyn Model,
    l: &DMatrix<f64>,
    problem: &Problem,
) -> Result<(Vec<u8>, Vec<Vec<f64>>)> {
    let float = args.float();
    if args.which.starts_with("ogs") {
        let ogs = design_ogs(model, &OgsSettings::defaults(model))?;
        let valve = args.which.starts_with("ogsvalve").then(cdc_valve);
        let map = valve.as_ref().map(|v| v.map());
        let (sensors, mode) = (&Sensor::PAPER, Mode::Semiactive);
        let table = write_sensed_table(model, sensors, ogs.tables(), l, mode, float, map)?;
        Ok((table, seeded_states(model, args.count)))
    } else if args.which.starts_with("dvsc") {
        let dvsc = design_dvsc(model, &DvscSettings::paper(model, DvscTime::Discrete)?)?;
        let table = write_table(model, dvsc.tables(), l, Mode::Semiactive, float)?;
        Ok((table, seeded_states(model, args.count)))
    } else {
        empc_table(args, model, l, problem)
    }
}

/// The explicit MPC of `problem` with the arguments' tree settings and hot
/// share, and its states: `count` seeded ones inside its feasible set, then
/// one per lookup path. With `--prepare` it prints the table's figures.
fn empc_table(
    args: &Args,
    model: &dyn Model,
    l: &DMatrix<f64>,
    problem: &Problem,
) -> Result<(Vec<u8>, Vec<Vec<f64>>)> {
    let start = std::time::Instant::now();
    let settings = EmpcSettings::benchmark(model, problem.horizon, problem.terminal);
    let e = design_empc(model, &settings, &mut |_| {})?;
    let designed = start.elapsed().as_secs_f64();
    let mut states: Vec<Vec<f64>> = sample_feasible(&e.condensed().problem, args.count, 0x5eed)?
        .iter()
        .map(|x| x.iter().copied().collect())
        .collect();
    let d = OnlineSettings::default();
    let online = e.online(&OnlineSettings {
        tree: args.tree(),
        hot_share: args.hot_share.unwrap_or(d.hot_share),
        ..d
    })?;
    let built = start.elapsed().as_secs_f64() - designed;
    states.extend(online.path_states()?.into_iter().map(|p| p.x));
    if args.prepare {
        print_figures(model, l, problem, args.leaves(), &online, designed, built)?;
    }
    let table = write_table(model, online.tables(), l, Mode::Semiactive, args.float())?;
    Ok((table, states))
}

/// The eMPC table's figures as one line of JSON (`--prepare`).
fn print_figures(
    model: &dyn Model,
    l: &DMatrix<f64>,
    problem: &Problem,
    leaves: Leaves,
    online: &EmpcTables,
    designed: f64,
    built: f64,
) -> Result<()> {
    let bytes = |f| write_table(model, online.tables(), l, Mode::Semiactive, f).map(|t| t.len());
    let t = &online.tree;
    let name = &problem.name;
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
    Ok(())
}

/// The cached table and states, unless `prepare` (which always designs
/// anew: a cache left by another build, an interrupted run, would
/// otherwise be counted as this one's).
fn cached(cache: &Path, prepare: bool, n: usize) -> Option<(Vec<u8>, Vec<Vec<f64>>)> {
    std::fs::read(cache)
        .ok()
        .filter(|_| !prepare)
        .and_then(|b| unpack(&b, n))
}

fn write_cache(cache: &Path, table: &[u8], states: &[Vec<f64>]) -> Result<()> {
    std::fs::write(cache, pack(table, states)).map_err(|e| DesignError::Invalid {
        name: "cache",
        reason: e.to_string(),
    })
}

fn main() -> Result<()> {
    let args = Args::parse()?;
    let model = args.model();
    let model = model.as_ref();
    let l = observer_gain(model, None, None)?;
    let problem = benchmark_problem(&args, model)?;
    let cache = args.cache_file();
    if let Some((table, states)) = cached(&cache, args.prepare, model.order()) {
        return run_table(&table, model, &states, args.float());
    }
    let (table, states) = table_for(&args, model, &l, &problem)?;
    if args.prepare {
        return write_cache(&cache, &table, &states);
    }
    run_table(&table, model, &states, args.float())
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
