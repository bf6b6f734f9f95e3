//! The on-line tables of `suspctl_core::table`: writing them from a law and
//! a model (with its observer), Rust source for a firmware to `include!`,
//! and the 8-byte aligned buffer the core reads them from.

use crate::control::kalman_gain;
use crate::{check, DesignError, Model, Result};
use nalgebra::{DMatrix, DVector};
use suspctl_core::table::{
    padded, payload_len, seal, valve_len, Header, LawKind, Sensor, TreeSize, ValveSize, HEADER,
    MAX_MEASUREMENTS, MAX_STATES,
};
use suspctl_core::{Damper, Mode, ValveMap};

mod design;
mod loaded;
mod valve;
pub use design::{Design, ModelArc, Noise, Observer, TableLaw, TableRequest};
pub use loaded::LoadedTable;
pub use valve::ValveGrid;

/// Float type of an exported table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Float {
    /// 4-byte IEEE floats.
    F32,
    /// 8-byte IEEE floats.
    F64,
}

impl Float {
    /// Bytes per float.
    pub const fn bytes(self) -> usize {
        match self {
            Float::F32 => 4,
            Float::F64 => 8,
        }
    }

    /// The Rust type name (`f32`, `f64`), also the Python `dtype` name.
    pub const fn name(self) -> &'static str {
        match self {
            Float::F32 => "f32",
            Float::F64 => "f64",
        }
    }

    /// The float type of a name (`f32`/`float32`, `f64`/`float64`).
    pub fn from_name(name: &str) -> Result<Self> {
        match name {
            "f32" | "float32" => Ok(Float::F32),
            "f64" | "float64" => Ok(Float::F64),
            _ => Err(DesignError::Invalid {
                name: "dtype",
                reason: format!("must be 'f32' or 'f64', got {name:?}"),
            }),
        }
    }
}

/// The arrays of a switching law, in the core's layouts.
#[derive(Debug, Clone, Copy)]
pub enum LawTables<'a> {
    /// OGS polytopes.
    Polytopes {
        /// Region facet ranges (m + 1).
        starts: &'a [u32],
        /// Facet rows, row-major.
        facets: &'a [f64],
        /// Facet offsets.
        offsets: &'a [f64],
        /// Gains, n per region.
        gains: &'a [f64],
        /// Regions verified nested.
        nested: bool,
        /// Each facet row stands for `|a x| <= b`.
        symmetric: bool,
    },
    /// dVSC ellipsoids.
    Ellipsoids {
        /// Shapes, n x n per region, row-major.
        shapes: &'a [f64],
        /// Levels.
        levels: &'a [f64],
        /// Gains, n per region.
        gains: &'a [f64],
        /// Ellipsoids verified nested.
        nested: bool,
    },
    /// Explicit MPC: polytopes with affine laws and a search tree (see
    /// `suspctl_core::PwaLaw` and `suspctl_core::Tree` for each array).
    PiecewiseAffine {
        /// Region row ranges (m + 1).
        starts: &'a [u32],
        /// The hyperplane pool, `[a_p, b_p]` (n + 1 numbers) per hyperplane.
        planes: &'a [f64],
        /// Row references (`2 p` for `<=` plane `p`, `2 p + 1` for `>=`).
        rows: &'a [u32],
        /// The rows of regions `0..hot` written out (see
        /// `suspctl_core::Regions::hot_rows`), `(n + 1) starts[hot]`.
        hot_rows: &'a [f64],
        /// Gains `k_i`, n per region.
        gains: &'a [f64],
        /// Offsets `c_i` (N): `u = c_i - k_i' x`.
        affine: &'a [f64],
        /// Fallback `[k_f, c_f]` (n + 1).
        fallback: &'a [f64],
        /// A row reference per tree node.
        nodes: &'a [u32],
        /// Children, 2 per node.
        children: &'a [u32],
        /// Leaf ranges (leaves + 1).
        leaf_starts: &'a [u32],
        /// Leaf candidate regions.
        leaf_regions: &'a [u32],
        /// Regions tried before the walk (`0..hot`).
        hot: usize,
        /// The odd law's mirror axis, if any.
        mirror: Option<usize>,
        /// Each leaf holds one law: a region, then row references.
        laws: bool,
    },
}

/// Default measurement noise std: deflection 0.1 mm, body velocity 1 mm/s.
pub const DEFAULT_MEASUREMENT_STD: [f64; 2] = [1e-4, 1e-3];
/// Default accelerometer noise std, m/s^2 (a MEMS accelerometer at 100 Hz).
pub const DEFAULT_ACCELEROMETER_STD: f64 = 0.05;
/// Default process noise: a force disturbance of 100 N std through `H`.
pub const DEFAULT_FORCE_STD: f64 = 100.0;

/// The observer gain of a table on the paper's two measurements: [`sensed_observer_gain`] of [`Sensor::PAPER`].
pub fn observer_gain(
    model: &dyn Model,
    w: Option<&DMatrix<f64>>,
    v: Option<&DMatrix<f64>>,
) -> Result<DMatrix<f64>> {
    sensed_observer_gain(model, &Sensor::PAPER, w, v)
}

/// The observer gain (n x p) of a table reading `sensors`: [`kalman_gain`]
/// on the model's ZOH discretisation and the sensors' `C`
/// ([`crate::sensor_rows`]; the force in `D u` is known), with process noise
/// `W` (n x n) and measurement noise `V` (p x p); `None` takes the
/// documented defaults ([`DEFAULT_FORCE_STD`] through `H`, plus 1e-14 I;
/// [`DEFAULT_MEASUREMENT_STD`], then [`DEFAULT_ACCELEROMETER_STD`] per accelerometer).
pub fn sensed_observer_gain(
    model: &dyn Model,
    sensors: &[Sensor],
    w: Option<&DMatrix<f64>>,
    v: Option<&DMatrix<f64>>,
) -> Result<DMatrix<f64>> {
    let n = model.order();
    let (g, h) = model.discretize()?;
    let w = w.cloned().unwrap_or_else(|| {
        &h * h.transpose() * DEFAULT_FORCE_STD.powi(2) + DMatrix::identity(n, n) * 1e-14
    });
    let v = v.cloned().unwrap_or_else(|| {
        DMatrix::from_diagonal(&DVector::from_iterator(
            sensors.len(),
            sensors.iter().map(|s| default_std(*s).powi(2)),
        ))
    });
    kalman_gain(&g, &crate::sensor_rows(model, sensors)?.0, &w, &v)
}

/// The default noise std of `sensor` (m, m/s or m/s^2).
pub fn default_std(sensor: Sensor) -> f64 {
    match sensor {
        Sensor::Deflection => DEFAULT_MEASUREMENT_STD[0],
        Sensor::BodyVelocity => DEFAULT_MEASUREMENT_STD[1],
        Sensor::BodyAcceleration | Sensor::WheelAcceleration => DEFAULT_ACCELEROMETER_STD,
    }
}

/// A table's bytes in an 8-byte aligned buffer, as the core reads them (a
/// firmware's flash is aligned by the generated `#[repr(align(8))]`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AlignedBytes {
    words: Vec<u64>,
    len: usize,
}

impl AlignedBytes {
    /// A copy of `bytes`, 8-byte aligned.
    pub fn new(bytes: &[u8]) -> Self {
        let mut words = vec![0u64; bytes.len().div_ceil(8)];
        bytemuck::cast_slice_mut::<u64, u8>(&mut words)[..bytes.len()].copy_from_slice(bytes);
        Self {
            words,
            len: bytes.len(),
        }
    }

    /// The bytes (aligned to 8).
    pub fn as_bytes(&self) -> &[u8] {
        &bytemuck::cast_slice::<u64, u8>(&self.words)[..self.len]
    }
}

impl std::ops::Deref for AlignedBytes {
    type Target = [u8];
    fn deref(&self) -> &[u8] {
        self.as_bytes()
    }
}

fn put(out: &mut Vec<u8>, v: &[f64], float: Float) {
    let start = out.len();
    for &x in v {
        match float {
            Float::F32 => out.extend_from_slice(&(x as f32).to_le_bytes()),
            Float::F64 => out.extend_from_slice(&x.to_le_bytes()),
        }
    }
    out.resize(start + padded(v.len(), float.bytes()), 0);
}

fn put_u32(out: &mut Vec<u8>, v: &[u32]) {
    put_ints(out, v, 4);
}

/// `v` as `bytes`-byte little-endian integers (2 or 4; the caller checked they fit).
fn put_ints(out: &mut Vec<u8>, v: &[u32], bytes: usize) {
    let start = out.len();
    for x in v {
        out.extend_from_slice(&x.to_le_bytes()[..bytes]);
    }
    out.resize(start + padded(v.len(), bytes), 0);
}

fn row_major(m: &DMatrix<f64>) -> Vec<f64> {
    m.transpose().iter().copied().collect()
}

/// Writes a table (`suspctl_core::table` layout) for `law` on `model` with
/// observer gain `l` (n x 2, e.g. [`observer_gain`]) and the given mode,
/// reading the paper's two measurements ([`Sensor::PAPER`]), without a
/// valve map (it commands a coefficient).
pub fn write_table(
    model: &dyn Model,
    law: LawTables<'_>,
    l: &DMatrix<f64>,
    mode: Mode,
    float: Float,
) -> Result<Vec<u8>> {
    write_sensed_table(model, &Sensor::PAPER, law, l, mode, float, None)
}

/// [`write_table`] for a table reading `sensors` (the paper's two first,
/// then accelerometers; [`crate::sensor_rows`] gives their `C` and `D`),
/// with `l` n x p, and holding the damper's `valve` map if given (a
/// semiactive table, which then commands a valve current too; `None`
/// writes the same bytes as a table of before the valve map).
pub fn write_sensed_table(
    model: &dyn Model,
    sensors: &[Sensor],
    law: LawTables<'_>,
    l: &DMatrix<f64>,
    mode: Mode,
    float: Float,
    valve: Option<ValveMap<'_, f64>>,
) -> Result<Vec<u8>> {
    let (n, np) = check_table_inputs(model, sensors, l)?;
    // The model's sections come first after the header, and are made first:
    // a model that does not discretise fails before the law is looked at.
    let model_sections = model_sections(model, sensors, l, float)?;
    let size = valve
        .as_ref()
        .map(|map| valve::valve_size(map, mode, float))
        .transpose()?;
    let header = law_header(&law, n, np, mode, float, size)?;
    let mut out = Vec::with_capacity(HEADER + header.payload);
    out.extend_from_slice(&header.encode());
    out.extend_from_slice(&model_sections);
    put_law(&mut out, law, header.tree.index_bytes(), float);
    if let Some(map) = &valve {
        valve::put_valve(&mut out, map, float);
    }
    debug_assert_eq!(out.len(), HEADER + header.payload);
    seal(&mut out);
    Ok(out)
}

/// The state and measurement counts of a table of `model` reading
/// `sensors` with observer gain `l`, or an error naming the bad argument.
fn check_table_inputs(
    model: &dyn Model,
    sensors: &[Sensor],
    l: &DMatrix<f64>,
) -> Result<(usize, usize)> {
    let n = model.order();
    if n == 0 || n > MAX_STATES {
        return Err(DesignError::Invalid {
            name: "model",
            reason: format!("tables hold 1 to {MAX_STATES} states, the model has {n}"),
        });
    }
    let np = sensors.len();
    if sensors.get(..2) != Some(&Sensor::PAPER[..]) || np > MAX_MEASUREMENTS {
        return Err(DesignError::Invalid {
            name: "sensors",
            reason: format!(
                "a table reads deflection and body velocity first, then up to {} accelerometers",
                MAX_MEASUREMENTS - 2
            ),
        });
    }
    check::shape(
        "L",
        l,
        n,
        np,
        "observer gain, n x p (a column per measurement)",
    )?;
    Ok((n, np))
}

/// The payload's sections that describe the model, in order: the damper
/// parameters, the deflection and rate rows, the observer (`G`, `H`, `C`,
/// `D`, `L`) and the sensor codes.
fn model_sections(
    model: &dyn Model,
    sensors: &[Sensor],
    l: &DMatrix<f64>,
    float: Float,
) -> Result<Vec<u8>> {
    let p = model.params();
    let (g, h) = model.discretize()?;
    let (c, d) = crate::sensor_rows(model, sensors)?;
    let (cd, cv) = model.deflection_rows();
    let np = sensors.len();
    let mut out = Vec::new();
    let tol = Damper::<f64>::DEFAULT_RATE_TOLERANCE;
    put(
        &mut out,
        &[p.u_max, p.f_min, p.f_max, p.spring_stiffness, tol],
        float,
    );
    put(&mut out, &[cd.as_slice(), cv.as_slice()].concat(), float);
    put(&mut out, &row_major(&g), float);
    put(&mut out, h.as_slice(), float);
    put(&mut out, &row_major(&c), float);
    put(&mut out, d.as_slice(), float);
    put(&mut out, &row_major(l), float);
    let codes: Vec<u8> = sensors.iter().map(|s| *s as u8).collect();
    out.extend_from_slice(&codes);
    out.resize(out.len() + padded(np, 1) - np, 0);
    Ok(out)
}

/// The header of a table of `law` on `n` states and `np` measurements,
/// with a valve map of grid `valve` if given: the law's kind and sizes, and
/// the payload length they give.
fn law_header(
    law: &LawTables<'_>,
    n: usize,
    np: usize,
    mode: Mode,
    float: Float,
    valve: Option<ValveSize>,
) -> Result<Header> {
    let mut tree = TreeSize::default();
    let (kind, m, rows, nested, symmetric) = match *law {
        LawTables::Polytopes {
            starts,
            nested,
            symmetric,
            ..
        } => (
            LawKind::Polytopes,
            starts.len() - 1,
            *starts.last().unwrap_or(&0) as usize,
            nested,
            symmetric,
        ),
        LawTables::Ellipsoids { levels, nested, .. } => {
            (LawKind::Ellipsoids, levels.len(), 0, nested, false)
        }
        LawTables::PiecewiseAffine {
            starts,
            planes,
            rows,
            hot_rows,
            nodes,
            leaf_starts,
            leaf_regions,
            hot,
            mirror,
            laws,
            ..
        } => {
            if planes.is_empty() || planes.len() % (n + 1) != 0 {
                return Err(DesignError::Invalid {
                    name: "planes",
                    reason: format!(
                        "{} numbers, not a positive multiple of n + 1 = {}",
                        planes.len(),
                        n + 1
                    ),
                });
            }
            // 16-bit indices when every reference and leaf region fits.
            let narrow = rows
                .iter()
                .chain(nodes)
                .chain(leaf_regions)
                .all(|&v| v <= u32::from(u16::MAX));
            let hot_total = hot_rows.len() / (n + 1);
            tree = TreeSize {
                nodes: nodes.len(),
                leaves: leaf_starts.len() - 1,
                entries: leaf_regions.len(),
                hot,
                hot_rows: hot_total,
                hyperplanes: planes.len() / (n + 1),
                narrow,
                mirror,
                laws,
            };
            (
                LawKind::PiecewiseAffine,
                starts.len() - 1,
                rows.len(),
                false,
                false,
            )
        }
    };
    let fb = float.bytes();
    let payload =
        payload_len(fb, kind, n, np, m, rows, tree) + valve.map_or(0, |v| valve_len(fb, v));
    Ok(Header {
        float_bytes: fb as u8,
        kind,
        n,
        measurements: np,
        mode,
        regions: m,
        rows,
        nested,
        symmetric,
        tree,
        valve,
        payload,
    })
}

/// The law's sections of the payload, in the order of its kind's layout;
/// indices of `index_bytes` bytes each (2 or 4).
fn put_law(out: &mut Vec<u8>, law: LawTables<'_>, index_bytes: usize, float: Float) {
    match law {
        LawTables::Polytopes {
            starts,
            facets,
            offsets,
            gains,
            ..
        } => {
            put_u32(out, starts);
            put(out, facets, float);
            put(out, offsets, float);
            put(out, gains, float);
        }
        LawTables::PiecewiseAffine {
            starts,
            planes,
            rows,
            hot_rows,
            gains,
            affine,
            fallback,
            nodes,
            children,
            leaf_starts,
            leaf_regions,
            ..
        } => {
            let indices = |out: &mut Vec<u8>, v: &[u32]| put_ints(out, v, index_bytes);
            put_u32(out, starts);
            put(out, planes, float);
            indices(out, rows);
            put(out, hot_rows, float);
            for v in [gains, affine, fallback] {
                put(out, v, float);
            }
            indices(out, nodes);
            put_u32(out, children);
            put_u32(out, leaf_starts);
            indices(out, leaf_regions);
        }
        LawTables::Ellipsoids {
            shapes,
            levels,
            gains,
            ..
        } => {
            put(out, shapes, float);
            put(out, levels, float);
            put(out, gains, float);
        }
    }
}

/// Rust source a firmware `include!`s: the table as an 8-byte aligned
/// `static` byte array named `<NAME>` and a constructor `<name>()`.
/// `name` must be a Rust identifier (letters, digits, `_`).
pub fn rust_source(bytes: &[u8], name: &str, float: Float) -> Result<String> {
    if name.is_empty()
        || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        || name.starts_with(|c: char| c.is_ascii_digit())
    {
        return Err(DesignError::Invalid {
            name: "name",
            reason: format!("{name:?} is not a Rust identifier"),
        });
    }
    let ty = float.name();
    let upper = name.to_ascii_uppercase();
    let mut s = format!(
        "// Generated by suspctl {}: a controller table ({} bytes, {ty}). Do not edit.\n\
         /// 8-byte alignment for the table's float arrays.\n\
         #[repr(C, align(8))]\n\
         pub struct {upper}Aligned(pub [u8; {}]);\n\
         /// The table bytes (flash).\n\
         pub static {upper}: {upper}Aligned = {upper}Aligned([\n",
        env!("CARGO_PKG_VERSION"),
        bytes.len(),
        bytes.len()
    );
    for chunk in bytes.chunks(16) {
        s.push_str("    ");
        for b in chunk {
            s.push_str(&format!("0x{b:02x}, "));
        }
        s.push('\n');
    }
    s.push_str(&format!(
        "]);\n\
         /// The controller over the table (validated on every call; cheap to keep).\n\
         pub fn {name}() -> Result<suspctl_core::Controller<'static, {ty}>, suspctl_core::table::TableError> {{\n    \
         suspctl_core::Controller::from_bytes(&{upper}.0)\n}}\n"
    ));
    Ok(s)
}
