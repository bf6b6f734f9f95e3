//! A designed law with what its table needs: the model it was designed on
//! and the observer its table reads, and the one path from a design to its
//! table bytes ([`Design::table`]).

use super::{sensed_observer_gain, write_sensed_table, Float, LawTables, ValveGrid};
use crate::laws::empc::{Empc, TableOptions};
use crate::laws::{ClippedLqr, Dvsc, Ogs};
use crate::{Model, Result, Sensor};
use nalgebra::DMatrix;
use std::sync::Arc;
use suspctl_core::Mode;

/// A model shared by the designs made on it (and sent across threads).
pub type ModelArc = Arc<dyn Model + Send + Sync>;

/// Observer noise covariances `(W, V)`: process (n x n) and measurement (p x p).
pub type Noise = (DMatrix<f64>, DMatrix<f64>);

/// The observer a design's table takes unless its caller says otherwise:
/// the sensors it reads and the noise `(W, V)` its Kalman gain is made for.
#[derive(Debug, Clone, PartialEq)]
pub struct Observer {
    /// The table's sensors: [`Sensor::PAPER`]'s two, then any accelerometers.
    pub sensors: Vec<Sensor>,
    /// The design's noise (a ride design's road and sensors); `None` takes
    /// the documented defaults of [`sensed_observer_gain`].
    pub noise: Option<Noise>,
}

impl Observer {
    /// The paper's two sensors with the default noise.
    pub fn paper() -> Self {
        Self {
            sensors: Sensor::PAPER.to_vec(),
            noise: None,
        }
    }

    /// The steady-state Kalman gain (n x p) on `model`, with `w` and `v`
    /// replacing the observer's own noise where given.
    pub fn gain(
        &self,
        model: &dyn Model,
        w: Option<&DMatrix<f64>>,
        v: Option<&DMatrix<f64>>,
    ) -> Result<DMatrix<f64>> {
        let own = self.noise.as_ref();
        let w = w.or(own.map(|n| &n.0));
        let v = v.or(own.map(|n| &n.1));
        sensed_observer_gain(model, &self.sensors, w, v)
    }
}

/// What a table is asked for.
#[derive(Debug, Clone, PartialEq)]
pub struct TableRequest {
    /// The table's float.
    pub float: Float,
    /// The damper mode it commands in.
    pub mode: Mode,
    /// Process noise `W` (n x n) of its observer; `None` takes the design's.
    pub w: Option<DMatrix<f64>>,
    /// Measurement noise `V` (p x p); `None` takes the design's.
    pub v: Option<DMatrix<f64>>,
    /// Explicit MPC's search-tree knobs (other laws have no tree).
    pub tree: TableOptions,
    /// Write a partial explicit-MPC design's table ([`Empc::check_complete`]).
    pub allow_partial: bool,
    /// The damper's valve map, for a table that commands a valve current
    /// ([`suspctl_core::Command::current`]; a semiactive mode); `None`: the
    /// map of the design's car if its damper takes a current (a valve, the
    /// MR damper's ECU map), else none and the table commands a coefficient.
    pub valve: Option<ValveGrid>,
}

impl TableRequest {
    /// A request for `float` with every other field at its default: the
    /// semiactive mode, the design's observer, the default tree, complete
    /// designs only, no valve map.
    pub fn new(float: Float) -> Self {
        Self {
            float,
            mode: Mode::default(),
            w: None,
            v: None,
            tree: TableOptions::default(),
            allow_partial: false,
            valve: None,
        }
    }
}

/// A law a table can hold: it hands its arrays, in the core's layout, to `write`.
pub trait TableLaw {
    /// Calls `write` with the law's arrays for `request` (errors for a
    /// request the law refuses, as a partial explicit MPC without `allow_partial`).
    fn write_with(
        &self,
        request: &TableRequest,
        write: &mut dyn FnMut(LawTables<'_>) -> Result<Vec<u8>>,
    ) -> Result<Vec<u8>>;
}

impl TableLaw for Ogs {
    fn write_with(
        &self,
        _: &TableRequest,
        write: &mut dyn FnMut(LawTables<'_>) -> Result<Vec<u8>>,
    ) -> Result<Vec<u8>> {
        write(self.tables())
    }
}

impl TableLaw for Dvsc {
    fn write_with(
        &self,
        _: &TableRequest,
        write: &mut dyn FnMut(LawTables<'_>) -> Result<Vec<u8>>,
    ) -> Result<Vec<u8>> {
        write(self.tables())
    }
}

impl TableLaw for Empc {
    fn write_with(
        &self,
        request: &TableRequest,
        write: &mut dyn FnMut(LawTables<'_>) -> Result<Vec<u8>>,
    ) -> Result<Vec<u8>> {
        self.check_complete(request.allow_partial)?;
        let form = self.online(&request.tree.settings()?)?;
        write(form.tables())
    }
}

impl TableLaw for ClippedLqr {
    /// One region without facets (everywhere) holding `K`.
    fn write_with(
        &self,
        _: &TableRequest,
        write: &mut dyn FnMut(LawTables<'_>) -> Result<Vec<u8>>,
    ) -> Result<Vec<u8>> {
        write(LawTables::Polytopes {
            starts: &[0, 0],
            facets: &[],
            offsets: &[],
            gains: self.k().as_slice(),
            nested: true,
            symmetric: false,
        })
    }
}

/// A designed law with the model it was designed on and its observer.
#[derive(Clone)]
pub struct Design<L> {
    /// The law.
    pub law: L,
    /// The model it was designed on (its table's observer model).
    pub model: ModelArc,
    /// The observer its table takes by default.
    pub observer: Observer,
}

impl<L: std::fmt::Debug> std::fmt::Debug for Design<L> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Design")
            .field("law", &self.law)
            .field("order", &self.model.order())
            .field("observer", &self.observer)
            .finish()
    }
}

impl<L> Design<L> {
    /// `law` on `model` with the paper's observer.
    pub fn paper(law: L, model: ModelArc) -> Self {
        Self {
            law,
            model,
            observer: Observer::paper(),
        }
    }
}

impl<L: TableLaw> Design<L> {
    /// The table's bytes: the law's arrays, the model, the observer's
    /// Kalman gain (with the request's noise where given) and its sensors.
    pub fn table(&self, request: &TableRequest) -> Result<Vec<u8>> {
        let model = self.model.as_ref();
        // A semiactive table on a car whose damper takes a current holds that damper's map.
        let carried = model
            .damper()
            .ecu_map()
            .filter(|_| request.mode.is_semiactive());
        let valve = request.valve.as_ref().or(carried.map(|d| d.grid()));
        let l = self
            .observer
            .gain(model, request.w.as_ref(), request.v.as_ref())?;
        self.law.write_with(request, &mut |law| {
            write_sensed_table(
                model,
                &self.observer.sensors,
                law,
                &l,
                request.mode,
                request.float,
                valve.map(ValveGrid::map),
            )
        })
    }
}
