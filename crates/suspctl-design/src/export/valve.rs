//! A table's valve map section: the damper's static force map `F(v, i)`
//! (`suspctl_core::ValveMap`) written after the law, so the table commands
//! a valve current beside the coefficient.

use super::{put, put_u32, Float};
use crate::{DesignError, Result};
use suspctl_core::table::{ValveSize, MAX_VALVE_CURRENTS, MAX_VALVE_VELOCITIES};
use suspctl_core::{Mode, ValveMap};

/// A valve damper's force map, owned, as a [`super::TableRequest`] carries
/// it: validated by `suspctl_core::ValveMap::new` and within a table's caps.
#[derive(Debug, Clone, PartialEq)]
pub struct ValveGrid {
    velocities: Vec<f64>,
    currents: Vec<f64>,
    forces: Vec<f64>,
    fail_safe: f64,
}

impl ValveGrid {
    /// The map of rod `velocities` (m/s, increasing), valve `currents` (A,
    /// increasing), `forces` (N, row-major: `forces[r * currents.len() + c]
    /// = F(velocities[r], currents[c])`, the force the damper resists with)
    /// and the `fail_safe` current (A); see `suspctl_core::ValveMap::new`
    /// for what it refuses, and at most
    /// `suspctl_core::table::MAX_VALVE_VELOCITIES` velocities and
    /// `MAX_VALVE_CURRENTS` currents.
    pub fn new(
        velocities: Vec<f64>,
        currents: Vec<f64>,
        forces: Vec<f64>,
        fail_safe: f64,
    ) -> Result<Self> {
        let grid = Self {
            velocities,
            currents,
            forces,
            fail_safe,
        };
        check(&ValveMap::new(
            &grid.velocities,
            &grid.currents,
            &grid.forces,
            grid.fail_safe,
        )?)?;
        Ok(grid)
    }

    /// The map, borrowed.
    pub fn map(&self) -> ValveMap<'_, f64> {
        ValveMap::new(
            &self.velocities,
            &self.currents,
            &self.forces,
            self.fail_safe,
        )
        .expect("checked by ValveGrid::new")
    }
}

/// The grid of `map`, or an error if a table cannot hold it.
fn check(map: &ValveMap<'_, f64>) -> Result<ValveSize> {
    let (nv, nc) = (map.velocities().len(), map.currents().len());
    ValveSize::new(nv, nc).ok_or_else(|| DesignError::Invalid {
        name: "valve",
        reason: format!(
            "a table holds 2 to {MAX_VALVE_VELOCITIES} velocities and 2 to \
             {MAX_VALVE_CURRENTS} currents, the map has {nv} and {nc}"
        ),
    })
}

/// The grid of the valve map a table of `mode` and `float` is to hold:
/// within the caps, in a semiactive table, and still a valve map in the
/// table's float (an f32 table rounds it).
pub(super) fn valve_size(map: &ValveMap<'_, f64>, mode: Mode, float: Float) -> Result<ValveSize> {
    let size = check(map)?;
    if !mode.is_semiactive() {
        return Err(DesignError::Invalid {
            name: "valve",
            reason: "an active table commands a force, not a valve current".into(),
        });
    }
    if float == Float::F32 {
        let narrow = |v: &[f64]| v.iter().map(|&x| x as f32).collect::<Vec<f32>>();
        let (v, i, f) = (
            narrow(map.velocities()),
            narrow(map.currents()),
            narrow(map.forces()),
        );
        ValveMap::new(&v, &i, &f, map.fail_safe() as f32)?;
    }
    Ok(size)
}

/// Writes the valve map section (`suspctl_core::table`'s layout): the
/// sizes, the axes, the forces and the fail-safe current.
pub(super) fn put_valve(out: &mut Vec<u8>, map: &ValveMap<'_, f64>, float: Float) {
    put_u32(
        out,
        &[map.velocities().len() as u32, map.currents().len() as u32],
    );
    put(out, map.velocities(), float);
    put(out, map.currents(), float);
    put(out, map.forces(), float);
    put(out, &[map.fail_safe()], float);
}
