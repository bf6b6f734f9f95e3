//! Designs the paper's OGS and dVSC controllers and prints their reports.
//! Run: `cargo run --release -p suspctl-design --example paper_designs`
use std::time::Instant;
use suspctl_design::*;

fn main() -> Result<()> {
    let models: [&dyn QuarterCar; 2] = [&QuarterCar2::default(), &QuarterCar4::default()];
    for model in models {
        let n = model.order();
        let t0 = Instant::now();
        let ogs = design_ogs(model, &OgsSettings::paper(model))?;
        println!("order {n} OGS ({:.2?}): rhos {:.3?}", t0.elapsed(), ogs.rhos);
        println!("  rows {:?} horizons {:?} nested {:?}", ogs.regions.iter().map(|r| r.rows()).collect::<Vec<_>>(), ogs.horizons, ogs.nested);
        let x0 = model.paper_x0();
        println!("  x0 region {:?}", ogs.evaluate(&x0)?);
        nesting_gap(&ogs);
        for time in [DvscTime::Continuous, DvscTime::Discrete] {
            let d = design_dvsc(model, &DvscSettings::paper(n, time)?)?;
            println!("  dVSC {time:?}: levels {:.3?}", d.levels);
            println!("    nesting {:.3?}", d.nesting);
            println!("    sampled rho {:.4?}", d.sampled.iter().map(|s| s.spectral_radius).collect::<Vec<_>>());
            println!("    lyap incr ok {:?}", d.sampled.iter().map(|s| s.ok()).collect::<Vec<_>>());
            println!("    x0 region {:?}", d.evaluate(&x0)?);
        }
    }
    Ok(())
}
#[allow(dead_code)]
fn nesting_gap(ogs: &Ogs) {
    for w in ogs.regions.windows(2) {
        let mut worst: f64 = f64::NEG_INFINITY;
        for i in 0..w[0].rows() {
            if let Ok(LpMax::Optimal(v, _)) = w[1].maximize(&w[0].a.row(i).transpose()) {
                worst = worst.max(v - w[0].b[i]);
            }
        }
        println!("    gap {worst:.3e}");
    }
}
