//! Solves the explicit-MPC benchmark problems of `shared/benchmarks/empc.json`
//! (`laws::empc::BENCHMARKS`: model, N, terminal) and prints region
//! counts, offline times and the search report; `verify` with `--verify K`,
//! the search on K threads with `--threads K`, the search tree of the
//! merged law with `--tree` (slow and large on the largest problems).
//! With `--monotonic`, checks that every state feasible at N = 10 is covered
//! at N = 15 with the terminal set, for both models (10,000 seeded states).
//! With `--itoc N0`, the infinite-horizon controller of both models
//! (`design_itoc` from N0, default 10, up to 40).
//! Run: `cargo run --release -p suspctl-design --example empc_benchmarks -- [--verify 10000] [--threads 2] [--tree] [--monotonic | --itoc N0] [names...]`
use std::time::Instant;
use suspctl_design::laws::empc::{design_empc, EmpcSettings, Terminal, BENCHMARKS};
use suspctl_design::mpqp::sample_feasible;
use suspctl_design::{Model, QuarterCar2, QuarterCar4, Result};

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let verify = arg_after(&args, "--verify").unwrap_or(0usize);
    let threads = arg_after(&args, "--threads").unwrap_or(1usize);
    let names: Vec<&String> = args.iter().filter(|a| a.starts_with('B')).collect();
    if args.iter().any(|a| a == "--itoc") {
        // Initial states X0 = feasible set of lqr_invariant at N0.
        return itoc(arg_after(&args, "--itoc").unwrap_or(10usize));
    }
    if args.iter().any(|a| a == "--monotonic") {
        return monotonic();
    }
    println!("| problem | regions | offline s | candidates | LPs | LICQ fail | lower-dim | repairs | pruned | neighbour pairs | overlaps | overlap conflicts | max err N | uncovered | conflicts | merged | merge s |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let tree = args.iter().any(|a| a == "--tree");
    for (name, order, n, terminal) in BENCHMARKS {
        if !names.is_empty() && !names.iter().any(|s| s.as_str() == name) {
            continue;
        }
        benchmark_row(name, order, n, terminal, verify, threads, tree)?;
    }
    Ok(())
}

/// The number after `flag` in `args`, if any parses.
fn arg_after(args: &[String], flag: &str) -> Option<usize> {
    args.iter()
        .position(|a| a == flag)
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok())
}

/// `--itoc N0`: the infinite-horizon controller of both models from `n0`.
fn itoc(n0: usize) -> Result<()> {
    for model in [
        &QuarterCar2::default() as &dyn Model,
        &QuarterCar4::default(),
    ] {
        let t = Instant::now();
        let it = suspctl_design::laws::empc::design_itoc(
            model,
            &EmpcSettings::benchmark(model, n0, Terminal::None),
            40,
            &mut |_| {},
        )?;
        println!(
            "order {}: horizon {} ({:?}) in {:.2} s; tried (N, regions, escaping) {:?}",
            model.order(),
            it.settings().horizon,
            it.partial(),
            t.elapsed().as_secs_f64(),
            it.itoc().map(|r| &r.tried)
        );
    }
    Ok(())
}

/// `--monotonic`: the states feasible at N = 10 that N = 15 with the
/// terminal set does not cover, for both models.
fn monotonic() -> Result<()> {
    for model in [
        &QuarterCar2::default() as &dyn Model,
        &QuarterCar4::default(),
    ] {
        let design = |n| {
            design_empc(
                model,
                &EmpcSettings::benchmark(model, n, Terminal::LqrInvariant),
                &mut |_| {},
            )
        };
        let (short, long) = (design(10)?, design(15)?);
        let xs = sample_feasible(&short.condensed().problem, 10_000, 2026)?;
        let lost = xs
            .iter()
            .filter(|x| long.evaluate(x.as_slice()).map_or(true, |e| e.region == 0))
            .count();
        println!(
            "order {}: {} states feasible at N = 10, {lost} not covered at N = 15",
            model.order(),
            xs.len()
        );
    }
    Ok(())
}

/// One benchmark's row of the table: its design, report, verification
/// (with `verify` states) and merge; with `tree`, its tree's report on stderr.
fn benchmark_row(
    name: &str,
    order: usize,
    n: usize,
    terminal: Terminal,
    verify: usize,
    threads: usize,
    tree: bool,
) -> Result<()> {
    let model: Box<dyn Model> = if order == 2 {
        Box::new(QuarterCar2::default())
    } else {
        Box::new(QuarterCar4::default())
    };
    let mut s = EmpcSettings::benchmark(model.as_ref(), n, terminal);
    s.mpqp.threads = threads;
    let t = Instant::now();
    let e = design_empc(model.as_ref(), &s, &mut |_| {})?;
    let secs = t.elapsed().as_secs_f64();
    let r = &e.solution().report;
    let v = if verify > 0 {
        Some(e.verify(Some(verify), 7)?)
    } else {
        None
    };
    let (merged, merge) = e.merged()?;
    if tree {
        let (_, tree) = suspctl_design::mpqp::Tree::build(merged, &Default::default())?;
        eprintln!("{name}: tree {tree:?}");
    }
    println!(
        "| {name} | {} | {secs:.3} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.2} |{}",
        r.regions,
        r.candidates,
        r.lps,
        r.licq_failures,
        r.lower_dimensional,
        r.repairs,
        r.redundant_constraints,
        r.neighbour_pairs,
        r.overlaps,
        r.overlap_conflicts,
        v.map_or("-".into(), |v| format!("{:.2e}", v.max_error)),
        v.map_or("-".into(), |v| v.uncovered.to_string()),
        v.map_or("-".into(), |v| v.conflicts.to_string()),
        merge.after,
        merge.seconds,
        r.partial.as_ref().map_or(String::new(), |p| format!(" PARTIAL: {p}")),
    );
    Ok(())
}
