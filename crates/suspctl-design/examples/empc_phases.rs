//! Times the phases of one explicit-MPC design (terminal set, condensing, search).
use std::time::Instant;
use suspctl_design::laws::empc::{condense, terminal_set, EmpcSettings, Terminal};
use suspctl_design::mpqp::{solve_mpqp, Settings};
use suspctl_design::{Model, QuarterCar4, Result};
fn main() -> Result<()> {
    let model = QuarterCar4::default();
    let s = EmpcSettings::benchmark(&model, 5, Terminal::LqrInvariant);
    let (g, h) = model.discretize()?;
    let t = Instant::now();
    let set = terminal_set(&g, &h, &s.lqr(&g, &h)?.k, 3000.0, &s.state_box)?;
    println!(
        "terminal set {} rows: {:.3} s",
        set.rows(),
        t.elapsed().as_secs_f64()
    );
    let t = Instant::now();
    let c = condense(&model, &s)?;
    println!(
        "condense (with terminal set): {:.3} s",
        t.elapsed().as_secs_f64()
    );
    for (name, st) in [
        (
            "no repair",
            Settings {
                repair_samples: 0,
                ..Settings::default()
            },
        ),
        ("default", Settings::default()),
    ] {
        let t = Instant::now();
        let sol = solve_mpqp(&c.problem, &st, &mut |_| {})?;
        println!(
            "search {name}: {} regions {:.3} s",
            sol.regions.len(),
            t.elapsed().as_secs_f64()
        );
    }
    Ok(())
}
