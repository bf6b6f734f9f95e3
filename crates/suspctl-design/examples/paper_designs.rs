//! Designs the paper's OGS and dVSC controllers and prints their reports.
//! Run: `cargo run --release -p suspctl-design --example paper_designs`
use std::time::Instant;
use suspctl_design::laws::{design_dvsc, design_ogs, DvscSettings, DvscTime, OgsSettings};
use suspctl_design::solver::LpMax;
use suspctl_design::{Model, QuarterCar2, QuarterCar4, Result};

fn main() -> Result<()> {
    let models: [&dyn Model; 2] = [&QuarterCar2::default(), &QuarterCar4::default()];
    for model in models {
        let n = model.order();
        let t0 = Instant::now();
        let ogs = design_ogs(model, &OgsSettings::defaults(model))?;
        println!(
            "order {n} OGS ({:.2?}): rhos {:.3?}",
            t0.elapsed(),
            ogs.rhos()
        );
        println!(
            "  rows {:?} horizons {:?} nested {:?}",
            ogs.regions().iter().map(|r| r.rows()).collect::<Vec<_>>(),
            ogs.horizons(),
            ogs.nested()
        );
        println!("  x0 region {:?}", ogs.evaluate(&model.x0())?);
        // How far each region sticks out of the one before it (<= 0: nested).
        for w in ogs.regions().windows(2) {
            let mut worst = f64::NEG_INFINITY;
            for i in 0..w[0].rows() {
                if let LpMax::Optimal(v, _) = w[1].maximize(&w[0].a().row(i).transpose())? {
                    worst = worst.max(v - w[0].b()[i]);
                }
            }
            println!("    gap {worst:.3e}");
        }
        for time in [DvscTime::Continuous, DvscTime::Discrete] {
            let d = design_dvsc(model, &DvscSettings::paper(model, time)?)?;
            println!("  dVSC {time:?}: levels {:.3?}", d.levels());
            println!("    nesting {:.3?}", d.nesting());
            println!(
                "    sampled rho {:.4?}",
                d.sampled()
                    .iter()
                    .map(|s| s.spectral_radius)
                    .collect::<Vec<_>>()
            );
            println!(
                "    invariant when sampled {:?}",
                d.sampled().iter().map(|s| s.ok()).collect::<Vec<_>>()
            );
            println!("    x0 region {:?}", d.evaluate(&model.x0())?);
        }
    }
    Ok(())
}
