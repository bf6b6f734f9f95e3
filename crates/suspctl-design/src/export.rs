//! Export of designed controllers to the on-line table format of
//! `suspctl_core::table`, as bytes or as Rust source, with the observer.

use crate::model::QuarterCar;
use crate::{check, linalg, DesignError, Dvsc, Ogs, Result};
use nalgebra::DMatrix;
use suspctl_core::table::{crc32, padded, payload_len, HEADER, MAGIC, MEASUREMENTS, VERSION};
use suspctl_core::{DamperMode, Damper, LawKind};

/// Float type of an exported table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Float {
    /// 4-byte IEEE floats.
    F32,
    /// 8-byte IEEE floats.
    F64,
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
}

impl Ogs {
    /// The law arrays for export.
    pub fn tables(&self) -> LawTables<'_> {
        LawTables::Polytopes {
            starts: &self.starts,
            facets: &self.facets,
            offsets: &self.offsets,
            gains: &self.gains_flat,
            nested: self.nested.iter().all(|&b| b),
            symmetric: self.symmetric,
        }
    }
}

impl Dvsc {
    /// The law arrays for export.
    pub fn tables(&self) -> LawTables<'_> {
        LawTables::Ellipsoids { shapes: &self.shapes_flat, levels: &self.levels, gains: &self.gains_flat, nested: self.nested() }
    }
}

/// Default measurement noise std: deflection 0.1 mm, body velocity 1 mm/s.
pub const DEFAULT_MEASUREMENT_STD: [f64; 2] = [1e-4, 1e-3];
/// Default process noise: a force disturbance of 100 N std through `H`.
pub const DEFAULT_FORCE_STD: f64 = 100.0;

/// Steady-state Kalman gain in filter form, `L = P C' (C P C' + V)^-1`,
/// with `P` the stabilising solution of the filter DARE for `(G', C', W, V)`.
/// `w` (n x n, PSD) and `v` (2 x 2, PD) are the process and measurement
/// noise covariances; `None` takes the documented defaults.
pub fn kalman_gain(model: &dyn QuarterCar, w: Option<&DMatrix<f64>>, v: Option<&DMatrix<f64>>) -> Result<DMatrix<f64>> {
    let n = model.order();
    let (g, h) = model.discretize()?;
    let c = model.measurement();
    let w = match w {
        Some(w) => {
            check::shape("W", w, n, n, "like the state")?;
            w.clone()
        }
        None => &h * h.transpose() * DEFAULT_FORCE_STD.powi(2) + DMatrix::identity(n, n) * 1e-14,
    };
    let v = match v {
        Some(v) => {
            check::shape("V", v, MEASUREMENTS, MEASUREMENTS, "one per measurement")?;
            v.clone()
        }
        None => DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(2, DEFAULT_MEASUREMENT_STD.iter().map(|s| s * s))),
    };
    let p = linalg::dare(&g.transpose(), &c.transpose(), &w, &v).map_err(|e| e.renamed("Q", "W").renamed("R", "V"))?;
    let s = &c * &p * c.transpose() + &v;
    let sinv = s.try_inverse().ok_or_else(|| DesignError::Singular("C P C' + V is singular".into()))?;
    Ok(&p * c.transpose() * sinv)
}

fn put(out: &mut Vec<u8>, v: &[f64], float: Float) {
    let start = out.len();
    for &x in v {
        match float {
            Float::F32 => out.extend_from_slice(&(x as f32).to_le_bytes()),
            Float::F64 => out.extend_from_slice(&x.to_le_bytes()),
        }
    }
    out.resize(start + padded(v.len(), float_bytes(float)), 0);
}

fn float_bytes(f: Float) -> usize {
    match f {
        Float::F32 => 4,
        Float::F64 => 8,
    }
}

fn row_major(m: &DMatrix<f64>) -> Vec<f64> {
    m.transpose().iter().copied().collect()
}

/// Writes a table for `law` on `model` with observer gain `l` (n x 2).
pub fn write_table(model: &dyn QuarterCar, law: LawTables<'_>, l: &DMatrix<f64>, mode: DamperMode, float: Float) -> Result<Vec<u8>> {
    let n = model.order();
    check::shape("L", l, n, MEASUREMENTS, "observer gain, n x 2")?;
    let p = model.params();
    let (g, h) = model.discretize()?;
    let c = model.measurement();
    let (kind, m, rows, flags) = match law {
        LawTables::Polytopes { starts, nested, symmetric, .. } => {
            (LawKind::Polytopes, starts.len() - 1, *starts.last().unwrap_or(&0) as usize, u32::from(nested) | u32::from(symmetric) << 1)
        }
        LawTables::Ellipsoids { levels, nested, .. } => (LawKind::Ellipsoids, levels.len(), 0, u32::from(nested)),
    };
    let fb = float_bytes(float);
    let payload = payload_len(fb, kind, n, m, rows);
    let mut out = Vec::with_capacity(HEADER + payload);
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&[fb as u8, kind as u8, model.suspension().code(), n as u8, MEASUREMENTS as u8, mode as u8]);
    for v in [m as u32, rows as u32, 0, flags, payload as u32, 0] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out.resize(HEADER, 0);
    let tol = Damper::<f64>::DEFAULT_RATE_TOLERANCE;
    put(&mut out, &[p.u_max, p.f_min, p.f_max, p.spring_stiffness, tol], float);
    put(&mut out, &row_major(&g), float);
    put(&mut out, h.as_slice(), float);
    put(&mut out, &row_major(&c), float);
    put(&mut out, &row_major(l), float);
    match law {
        LawTables::Polytopes { starts, facets, offsets, gains, .. } => {
            let s = out.len();
            for v in starts {
                out.extend_from_slice(&v.to_le_bytes());
            }
            out.resize(s + padded(starts.len(), 4), 0);
            put(&mut out, facets, float);
            put(&mut out, offsets, float);
            put(&mut out, gains, float);
        }
        LawTables::Ellipsoids { shapes, levels, gains, .. } => {
            put(&mut out, shapes, float);
            put(&mut out, levels, float);
            put(&mut out, gains, float);
        }
    }
    debug_assert_eq!(out.len(), HEADER + payload);
    let crc = crc32(&[&out[0..36], &out[HEADER..]]);
    out[36..40].copy_from_slice(&crc.to_le_bytes());
    Ok(out)
}

/// Rust source a firmware `include!`s: the table as an 8-byte aligned
/// `static` byte array named `<NAME>` and a constructor `<name>()`.
/// `name` must be a Rust identifier (letters, digits, `_`).
pub fn rust_source(bytes: &[u8], name: &str, float: Float) -> Result<String> {
    if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') || name.starts_with(|c: char| c.is_ascii_digit()) {
        return Err(DesignError::Invalid { name: "name", reason: format!("{name:?} is not a Rust identifier") });
    }
    let ty = match float {
        Float::F32 => "f32",
        Float::F64 => "f64",
    };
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
         pub fn {name}() -> Result<suspctl_core::Controller<'static, {ty}>, suspctl_core::TableError> {{\n    \
         suspctl_core::Controller::from_bytes(&{upper}.0)\n}}\n"
    ));
    Ok(s)
}
