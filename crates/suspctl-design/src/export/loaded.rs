//! A table loaded for analysis: its bytes and the controller read in place
//! from them, validated once, run in the table's own float behind an `f64`
//! interface (so a host tool steps an f32 table exactly as its firmware does).

use super::{rust_source, AlignedBytes, Float};
use crate::{DesignError, Result, Sensor};
use nalgebra::DMatrix;
use suspctl_core::table::{self, Header};
use suspctl_core::{Command, Controller, Evaluation, State};

// The bytes and the controller over them, validated once at load: a
// re-parse, checksum included, costs far more than a lookup.
self_cell::self_cell!(
    struct Parsed32 {
        owner: AlignedBytes,
        #[covariant]
        dependent: Controller32,
    }
);
self_cell::self_cell!(
    struct Parsed64 {
        owner: AlignedBytes,
        #[covariant]
        dependent: Controller64,
    }
);
type Controller32<'a> = Controller<'a, f32>;
type Controller64<'a> = Controller<'a, f64>;

/// The parsed table, in its own float.
enum Parsed {
    F32(Parsed32),
    F64(Parsed64),
}

/// A validated table and the controller over it.
pub struct LoadedTable {
    parsed: Parsed,
}

impl std::fmt::Debug for LoadedTable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LoadedTable")
            .field("header", &self.header())
            .finish()
    }
}

/// Most timed passes [`LoadedTable::latency`] makes: a median of this many is as good as any more.
pub const MAX_REPEATS: usize = 10_001;
/// Most states a latency pass takes (so the passes end within minutes).
pub const MAX_LATENCY_STATES: usize = 100_000;

impl LoadedTable {
    /// Validates `bytes` completely (header, length, checksum, every
    /// array) and keeps an aligned copy.
    pub fn load(bytes: &[u8]) -> Result<Self> {
        let bytes = AlignedBytes::new(bytes);
        // The float byte picks the reader; from_bytes validates everything, that byte included.
        let parsed = if bytes.get(table::at::FLOAT) == Some(&4) {
            Parsed::F32(Parsed32::try_new(bytes, |b| Controller::from_bytes(b))?)
        } else {
            Parsed::F64(Parsed64::try_new(bytes, |b| Controller::from_bytes(b))?)
        };
        Ok(Self { parsed })
    }

    /// Runs `f32_run` or `f64_run` on the controller, in the table's float.
    pub fn with<R>(
        &self,
        f32_run: impl FnOnce(&Controller<'_, f32>) -> R,
        f64_run: impl FnOnce(&Controller<'_, f64>) -> R,
    ) -> R {
        match &self.parsed {
            Parsed::F32(c) => f32_run(c.borrow_dependent()),
            Parsed::F64(c) => f64_run(c.borrow_dependent()),
        }
    }

    /// The table bytes, as loaded.
    pub fn bytes(&self) -> &[u8] {
        match &self.parsed {
            Parsed::F32(c) => c.borrow_owner(),
            Parsed::F64(c) => c.borrow_owner(),
        }
    }

    /// The validated header.
    pub fn header(&self) -> Header {
        self.with(|c| *c.header(), |c| *c.header())
    }

    /// The table's float.
    pub fn float(&self) -> Float {
        self.with(|_| Float::F32, |_| Float::F64)
    }

    /// The sensors the table reads, in `y`'s order.
    pub fn sensors(&self) -> Vec<Sensor> {
        let p = self.header().measurements;
        let names = |sensor: &dyn Fn(usize) -> Option<Sensor>| (0..p).filter_map(sensor).collect();
        self.with(|c| names(&|i| c.sensor(i)), |c| names(&|i| c.sensor(i)))
    }

    /// A fresh controller state: the estimate `x_hat` (the table's order,
    /// finite, state units; `None`: zero) and no command in force.
    pub fn reset(&self, x_hat: Option<&[f64]>) -> Result<State<f64>> {
        let n = self.header().n;
        let mut state = State::default();
        if let Some(x) = x_hat {
            if x.len() != n || x.iter().any(|v| !v.is_finite()) {
                return Err(DesignError::Invalid {
                    name: "x_hat",
                    reason: format!("must hold {n} finite values (the table's order), got {x:?}"),
                });
            }
            state.x_hat[..n].copy_from_slice(x);
        }
        Ok(state)
    }

    /// One sample of the on-line code from `state`: `y` holds the table's
    /// `p` measurements ([`LoadedTable::sensors`]).
    pub fn step(&self, state: &mut State<f64>, y: &[f64]) -> Result<Command<f64>> {
        let p = self.header().measurements;
        if y.len() != p {
            return Err(DesignError::Shape {
                name: "y",
                expected: format!("{p} entries (the table's sensors)"),
                found: (y.len(), 1),
            });
        }
        Ok(self.steps(state, y)[0])
    }

    /// Steps through the rows of `ys` (a sample a row, the table's `p`
    /// measurements a column) from `state`, which it leaves at the last sample's.
    pub fn run(&self, state: &mut State<f64>, ys: &DMatrix<f64>) -> Result<Vec<Command<f64>>> {
        let p = self.header().measurements;
        if ys.ncols() != p {
            return Err(DesignError::Shape {
                name: "Y",
                expected: format!("(N, {p}): a sample a row, the table's sensors"),
                found: ys.shape(),
            });
        }
        let flat: Vec<f64> = ys.transpose().iter().copied().collect();
        Ok(self.steps(state, &flat))
    }

    /// Steps through `ys` (`p` values a sample); an f32 table runs in f32,
    /// its state narrowed and widened back (exactly: every f32 is an f64).
    fn steps(&self, state: &mut State<f64>, ys: &[f64]) -> Vec<Command<f64>> {
        let p = self.header().measurements;
        let st0 = *state;
        let (out, st) = self.with(
            |c| {
                let mut st = State {
                    x_hat: st0.x_hat.map(|v| v as f32),
                    f: st0.f as f32,
                    u: st0.u as f32,
                    current: st0.current as f32,
                };
                let out = ys
                    .chunks(p)
                    .map(|y| {
                        let y: Vec<f32> = y.iter().map(|&v| v as f32).collect();
                        let k = c.step(&mut st, &y);
                        Command {
                            f: f64::from(k.f),
                            u_target: f64::from(k.u_target),
                            region: k.region,
                            status: k.status,
                            current: f64::from(k.current),
                        }
                    })
                    .collect();
                let wide = State {
                    x_hat: st.x_hat.map(f64::from),
                    f: f64::from(st.f),
                    u: f64::from(st.u),
                    current: f64::from(st.current),
                };
                (out, wide)
            },
            |c| {
                let mut st = st0;
                let out = ys.chunks(p).map(|y| c.step(&mut st, y)).collect();
                (out, st)
            },
        );
        *state = st;
        out
    }

    /// The table's law at state `x` by the on-line code (no observer), in its float.
    pub fn evaluate(&self, x: &[f64]) -> Result<Evaluation<f64>> {
        let named = |e: suspctl_core::Error| DesignError::Invalid {
            name: "x",
            reason: e.to_string(),
        };
        self.with(
            |c| {
                let x: Vec<f32> = x.iter().map(|&v| v as f32).collect();
                c.law()
                    .evaluate(&x)
                    .map(|e| Evaluation {
                        u: f64::from(e.u),
                        region: e.region,
                        status: e.status,
                    })
                    .map_err(named)
            },
            |c| c.law().evaluate(x).map_err(named),
        )
    }

    /// Median wall time of one law lookup over the states `xs` (each of the
    /// table's order), ns: `repeats` timed passes over every state, the
    /// median pass over the state count. Indicative: the criterion
    /// benchmarks give the project's latency figures.
    pub fn latency(&self, xs: &[Vec<f64>], repeats: usize) -> Result<f64> {
        if !(1..=MAX_REPEATS).contains(&repeats) {
            return Err(DesignError::Invalid {
                name: "repeats",
                reason: format!("must be an integer from 1 to {MAX_REPEATS}, got {repeats}"),
            });
        }
        if xs.is_empty() || xs.len() > MAX_LATENCY_STATES {
            return Err(DesignError::Invalid {
                name: "X",
                reason: format!(
                    "must have 1 to {MAX_LATENCY_STATES} states (rows), got {}",
                    xs.len()
                ),
            });
        }
        let named = |e: suspctl_core::Error| DesignError::Invalid {
            name: "X",
            reason: e.to_string(),
        };
        let narrow: Vec<Vec<f32>> = xs
            .iter()
            .map(|r| r.iter().map(|&v| v as f32).collect())
            .collect();
        let passes = self.with(
            |c| {
                time_passes(repeats, || {
                    narrow
                        .iter()
                        .try_fold(0, |n, x| c.law().evaluate(x).map(|e| n + e.region))
                })
            },
            |c| {
                time_passes(repeats, || {
                    xs.iter()
                        .try_fold(0, |n, x| c.law().evaluate(x).map(|e| n + e.region))
                })
            },
        );
        let mut ns = passes.map_err(named)?;
        ns.sort_by(f64::total_cmp);
        Ok(ns[ns.len() / 2] / xs.len() as f64)
    }

    /// The table as Rust source a firmware `include!`s ([`rust_source`], in the table's float).
    pub fn rust_source(&self, name: &str) -> Result<String> {
        rust_source(self.bytes(), name, self.float())
    }
}

/// Wall time of each of `repeats` runs of `pass`, ns; the first error ends it.
fn time_passes<E>(
    repeats: usize,
    pass: impl Fn() -> std::result::Result<usize, E>,
) -> std::result::Result<Vec<f64>, E> {
    (0..repeats)
        .map(|_| {
            let t = std::time::Instant::now();
            std::hint::black_box(pass()?);
            Ok(t.elapsed().as_nanos() as f64)
        })
        .collect()
}
