//! The on-line controller step: measurement -> observer -> region lookup ->
//! saturation -> damper rule, on a table borrowed from flash or RAM.

use crate::law::{dot, EllipsoidLaw, Evaluation, PolytopeLaw, Status};
use crate::pwa::{Indices, PwaLaw, Regions, Tree};
use crate::table::{
    header, Header, LawKind, Sections, Sensor, TableError, ValveSize, HEADER, MAX_MEASUREMENTS,
    MAX_STATES,
};
use crate::{Damper, Error, Input, Real, ValveMap, OUTSIDE};

/// `a . b` for the step's own products (observer rows, deflection and
/// rate), summed in pairs at n = 4, `(a0 b0 + a1 b1) + (a2 b2 + a3 b3)`:
/// the compiler then computes the four rows of `G x` together in vector
/// lanes, which [`dot`]'s grouping (suited to one row test at a time) does
/// not allow (`benches/RESULTS.md`).
#[inline(always)]
fn paired_dot<T: Real>(a: &[T], b: &[T]) -> T {
    match (a, b) {
        ([a0, a1, a2, a3], [b0, b1, b2, b3, ..]) => {
            (*a0 * *b0 + *a1 * *b1) + (*a2 * *b2 + *a3 * *b3)
        }
        _ => dot(a, b),
    }
}

/// [`ValveMap::force`] out of line: the step's copies (one per compiled
/// order, each with the damper force twice) share it, so a table without a
/// map pays no flash for the map beyond one copy.
#[inline(never)]
fn map_force<T: Real>(map: &ValveMap<'_, T>, v: T, current: T) -> T {
    map.force(v, current)
}

/// [`ValveMap::current`] out of line, as [`map_force`].
#[inline(never)]
fn map_current<T: Real>(map: &ValveMap<'_, T>, force: T, v: T, rate_tolerance: T) -> T {
    map.current(force, v, rate_tolerance)
}

/// The switching law of a table.
#[derive(Debug, Clone, Copy)]
pub enum Law<'a, T> {
    /// OGS polytopes.
    Polytopes(PolytopeLaw<'a, T>),
    /// dVSC ellipsoids.
    Ellipsoids(EllipsoidLaw<'a, T>),
    /// Explicit MPC: piecewise affine with a search tree.
    PiecewiseAffine(PwaLaw<'a, T>),
}

impl<T: Real> Law<'_, T> {
    /// Evaluates the law at `x`.
    #[inline]
    pub fn evaluate(&self, x: &[T]) -> Result<Evaluation<T>, crate::Error> {
        match self {
            Law::Polytopes(l) => l.evaluate(x),
            Law::Ellipsoids(l) => l.evaluate(x),
            Law::PiecewiseAffine(l) => l.evaluate(x),
        }
    }
}

/// The caller-owned mutable part of a controller: the state estimate and
/// the command in force, which an accelerometer's reading depends on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State<T> {
    /// Predicted state estimate for the coming sample (first `n` entries used).
    pub x_hat: [T; MAX_STATES],
    /// Damping coefficient commanded last, N s/m (0 before the first step: no damper force known).
    pub f: T,
    /// Force applied since the last step as the observer predicted it, N (0 before the first).
    pub u: T,
    /// Valve current commanded last, A (a table with a valve map; 0 without one and before the first step).
    pub current: T,
}

impl<T: Real> Default for State<T> {
    fn default() -> Self {
        Self {
            x_hat: [T::zero(); MAX_STATES],
            f: T::zero(),
            u: T::zero(),
            current: T::zero(),
        }
    }
}

/// How a step went.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepStatus {
    /// The estimate was inside a region.
    Ok,
    /// The estimate was outside every region: the fallback gain, saturated.
    OutsideRegions,
    /// A measurement was not finite: fail-safe command (f = f_max, the
    /// valve map's fail-safe current, zero target force) and a
    /// prediction-only observer update.
    MeasurementFault,
    /// The estimate overflowed and was reset to zero; fail-safe command.
    EstimatorReset,
}

impl StepStatus {
    /// Numeric code for logs and foreign interfaces: 0 Ok, 1 OutsideRegions,
    /// 2 MeasurementFault, 3 EstimatorReset.
    pub const fn code(self) -> u8 {
        match self {
            StepStatus::Ok => 0,
            StepStatus::OutsideRegions => 1,
            StepStatus::MeasurementFault => 2,
            StepStatus::EstimatorReset => 3,
        }
    }
}

/// One sample's output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command<T> {
    /// Damping coefficient to command, N s/m, always in `[f_min, f_max]`.
    pub f: T,
    /// Target force after saturation at `u_max`, N.
    pub u_target: T,
    /// Region used (1-based; [`OUTSIDE`] (0) outside every region and in the fail-safe cases).
    pub region: usize,
    /// Outcome.
    pub status: StepStatus,
    /// Valve current to command, A, for a table that holds its damper's
    /// valve map ([`Controller::valve`]): the current at which the map
    /// gives the damper force the target asks, `F* = -(u_target + lambda_s
    /// d)` at the estimated deflection `d` and rate `v`
    /// ([`ValveMap::current`]: clipped to the map's currents, the hardest
    /// at `|v| <=` the rate tolerance); the map's fail-safe current in the
    /// fail-safe cases and when the estimate gives no finite rate. Zero
    /// without a map: the table then commands the coefficient `f`.
    pub current: T,
}

/// A controller read in place from a table (see [`crate::table`]).
#[derive(Debug, Clone, Copy)]
pub struct Controller<'a, T> {
    header: Header,
    law: Law<'a, T>,
    damper: Damper<T>,
    u_max: T,
    deflection: &'a [T],
    g: &'a [T],
    h: &'a [T],
    c: &'a [T],
    d: &'a [T],
    l: &'a [T],
    sensors: &'a [u8],
    /// Some measurement has a force feedthrough (an accelerometer).
    feedthrough: bool,
    /// The damper's valve map, if the table holds one.
    valve: Option<ValveMap<'a, T>>,
}

/// A kind-1 law's polytopes, read from `s` (the sections after the observer).
fn read_polytopes<'a, T: Real>(
    s: &mut Sections<'a>,
    hd: &Header,
    u_max: T,
) -> Result<PolytopeLaw<'a, T>, TableError> {
    let (n, m, rows) = (hd.n, hd.regions, hd.rows);
    let starts: &[u32] = s.take(m + 1)?;
    if starts.last().map(|&r| r as usize) != Some(rows) {
        return Err(TableError::BadDimensions);
    }
    let facets = s.floats(rows * n, "facets")?;
    let offsets = s.floats(rows, "offsets")?;
    let gains = s.floats(m * n, "gains")?;
    Ok(PolytopeLaw::new(n, u_max, facets, offsets, starts, gains)
        .map_err(|_| TableError::BadDimensions)?
        .symmetric(hd.symmetric))
}

/// A kind-3 law's regions and search tree, read from `s` (the sections
/// after the observer) and validated by [`PwaLaw::new`].
fn read_piecewise_affine<'a, T: Real>(
    s: &mut Sections<'a>,
    hd: &Header,
    u_max: T,
) -> Result<PwaLaw<'a, T>, TableError> {
    let (n, m, rows) = (hd.n, hd.regions, hd.rows);
    let t = hd.tree;
    let indices = |s: &mut Sections<'a>, count: usize| -> Result<Indices<'a>, TableError> {
        Ok(if t.narrow {
            Indices::U16(s.take(count)?)
        } else {
            Indices::U32(s.take(count)?)
        })
    };
    let starts = s.take(m + 1)?;
    let planes = s.floats(t.hyperplanes * (n + 1), "hyperplanes")?;
    let rows_refs = indices(s, rows)?;
    let hot_rows = s.floats((n + 1) * t.hot_rows, "hot rows")?;
    let (gains, affine, fallback) = (
        s.floats(m * n, "gains")?,
        s.floats(m, "affine offsets")?,
        s.floats(n + 1, "fallback law")?,
    );
    let regions = Regions {
        n,
        u_max,
        planes,
        starts,
        rows: rows_refs,
        hot_rows,
        gains,
        affine,
        fallback,
        mirror: t.mirror,
    };
    let nodes = indices(s, t.nodes)?;
    let tree = Tree {
        nodes,
        children: s.take(2 * t.nodes)?,
        starts: s.take(t.leaves + 1)?,
        regions: indices(s, t.entries)?,
        laws: t.laws,
        hot: t.hot,
    };
    PwaLaw::new(regions, tree).map_err(|e| match e {
        Error::Inconsistent(Input::RegionStarts | Input::Rows) => TableError::BadValue("regions: a row names no hyperplane, or the region starts are out of order"),
        Error::Inconsistent(Input::HotRows) => TableError::BadValue("hot rows: not the hot regions' rows of the pool"),
        _ => TableError::BadValue("search tree: an index is out of range, a child precedes its parent, or leaves are out of order"),
    })
}

/// The valve map section (`size` its grid, from the header), read from
/// `s` (the sections after the law) and validated by [`ValveMap::new`].
fn read_valve<'a, T: Real>(
    s: &mut Sections<'a>,
    size: ValveSize,
) -> Result<ValveMap<'a, T>, TableError> {
    // The sizes were read and checked with the header.
    let _: &[u32] = s.take(2)?;
    let (nv, nc) = (size.velocities(), size.currents());
    let velocities = s.take(nv)?;
    let currents = s.take(nc)?;
    let forces = s.take(nv * nc)?;
    let fail_safe: &[T] = s.take(1)?;
    ValveMap::new(velocities, currents, forces, fail_safe[0]).map_err(TableError::ValveMap)
}

/// A kind-2 law's ellipsoids, read from `s` (the sections after the observer).
fn read_ellipsoids<'a, T: Real>(
    s: &mut Sections<'a>,
    hd: &Header,
    u_max: T,
) -> Result<EllipsoidLaw<'a, T>, TableError> {
    let (n, m) = (hd.n, hd.regions);
    let shapes = s.floats(m * n * n, "shapes")?;
    let levels = s.floats(m, "levels")?;
    let gains = s.floats(m * n, "gains")?;
    let law = EllipsoidLaw::new(n, u_max, shapes, levels, gains)
        .map_err(|_| TableError::BadDimensions)?;
    Ok(law.assume_nested(hd.nested))
}

impl<'a, T: Real> Controller<'a, T> {
    /// Validates `bytes` completely (header, length, checksum, alignment,
    /// every value finite, bounds) and borrows its arrays; nothing is copied.
    pub fn from_bytes(bytes: &'a [u8]) -> Result<Self, TableError> {
        if cfg!(target_endian = "big") {
            return Err(TableError::BadValue(
                "tables are little-endian; this target is big-endian",
            ));
        }
        let hd = header(bytes)?;
        if hd.float_bytes != T::BYTES {
            return Err(TableError::FloatType {
                expected: T::BYTES,
                found: hd.float_bytes,
            });
        }
        if !(bytes.as_ptr() as usize).is_multiple_of(8) {
            return Err(TableError::Misaligned);
        }
        let n = hd.n;
        let mut s = Sections::new(&bytes[HEADER..]);
        let params = s.floats::<T>(5, "params")?;
        let (u_max, f_min, f_max, k_s, tol) =
            (params[0], params[1], params[2], params[3], params[4]);
        if u_max <= T::zero() {
            return Err(TableError::BadValue("u_max must be > 0"));
        }
        let damper = Damper::with_rate_tolerance(k_s, f_min, f_max, tol)
            .map_err(|_| TableError::BadValue("damper parameters"))?;
        let deflection = s.floats(2 * n, "deflection rows")?;
        let g = s.floats(n * n, "observer G")?;
        let h = s.floats(n, "observer H")?;
        let p = hd.measurements;
        let c = s.floats(p * n, "observer C")?;
        let d = s.floats::<T>(p, "observer D")?;
        let l = s.floats(n * p, "observer L")?;
        let sensors: &[u8] = s.take(p)?;
        if sensors
            .iter()
            .any(|&code| Sensor::from_code(code).is_none())
        {
            return Err(TableError::BadValue("sensors: an unknown sensor code"));
        }
        let feedthrough = d.iter().any(|v| *v != T::zero());
        let law = match hd.kind {
            LawKind::Polytopes => Law::Polytopes(read_polytopes(&mut s, &hd, u_max)?),
            LawKind::PiecewiseAffine => {
                Law::PiecewiseAffine(read_piecewise_affine(&mut s, &hd, u_max)?)
            }
            LawKind::Ellipsoids => Law::Ellipsoids(read_ellipsoids(&mut s, &hd, u_max)?),
        };
        let valve = hd.valve.map(|size| read_valve(&mut s, size)).transpose()?;
        Ok(Self {
            header: hd,
            law,
            damper,
            u_max,
            deflection,
            g,
            h,
            c,
            d,
            l,
            sensors,
            feedthrough,
            valve,
        })
    }

    /// The table's header.
    pub fn header(&self) -> &Header {
        &self.header
    }

    /// The observer's model as stored: `G` (n x n, row-major), `H` (n),
    /// `C` (p x n, row-major) and `D` (p).
    pub fn observer_model(&self) -> (&'a [T], &'a [T], &'a [T], &'a [T]) {
        (self.g, self.h, self.c, self.d)
    }

    /// What measurement `i` of `y` is, for `i < p` (codes were validated on load).
    pub fn sensor(&self, i: usize) -> Option<Sensor> {
        self.sensors.get(i).copied().and_then(Sensor::from_code)
    }

    /// The switching law.
    pub fn law(&self) -> &Law<'a, T> {
        &self.law
    }

    /// The damper configuration.
    pub fn damper(&self) -> &Damper<T> {
        &self.damper
    }

    /// The damper's valve map, if the table holds one (then each command's
    /// `current` is what to set the valve to).
    pub fn valve(&self) -> Option<&ValveMap<'a, T>> {
        self.valve.as_ref()
    }

    fn n(&self) -> usize {
        self.header.n
    }

    /// `(deflection m, rate m/s)` of state `x` by the table's rows `c_d`, `c_v`.
    #[inline]
    pub fn deflection(&self, x: &[T]) -> (T, T) {
        self.deflection_n(x, self.n())
    }

    /// [`Controller::deflection`] over the first `n` entries (a constant
    /// `n` unrolls both products).
    #[inline(always)]
    fn deflection_n(&self, x: &[T], n: usize) -> (T, T) {
        let (cd, cv) = self.deflection[..2 * n].split_at(n);
        (paired_dot(cd, &x[..n]), paired_dot(cv, &x[..n]))
    }

    /// One sample: `y` = the table's `p` measurements ([`Controller::sensor`]
    /// says what each is; the paper's tables read `[x1 - x2` m, `x4` m/s`]`
    /// (4th order) or `[x1` m, `x2` m/s`]` (2nd order); an accelerometer reads
    /// with the force still applied from the last step).
    ///
    /// Corrects the predicted estimate with `y` (`x_c = x_hat + L (y - C
    /// x_hat - D u_hat)`, `u_hat` the force in force at `x_hat`), evaluates
    /// the law at `x_c`, saturates at `u_max`, applies the damper rule at the
    /// estimated deflection and rate (semiactive tables: the coefficient, and
    /// with a valve map the current, [`Command::current`]), and predicts
    /// `x_hat = G x_c + H u` with the force actually applied (with a valve
    /// map, the map's force at the commanded current). A `y` whose length is
    /// not `p`, or with a non-finite entry, is a [`StepStatus::MeasurementFault`].
    /// No heap; the cost is bounded by the table size.
    pub fn step(&self, state: &mut State<T>, y: &[T]) -> Command<T> {
        // The paper's orders get their own copy with the loop bounds known at
        // compile time (unrolled, as fast as a fixed-size controller); others
        // share the general one.
        match (self.n(), self.header.measurements) {
            (2, 2) => self.step_n::<2, 2>(state, y),
            (4, 2) => self.step_n::<4, 2>(state, y),
            _ => self.step_n::<MAX_STATES, MAX_MEASUREMENTS>(state, y),
        }
    }

    /// [`Controller::step`] with the estimate held in `[T; N]`, `N >= n`, and `P >= p` measurements.
    #[inline(always)]
    fn step_n<const N: usize, const P: usize>(&self, state: &mut State<T>, y: &[T]) -> Command<T> {
        let n = if N == MAX_STATES { self.n() } else { N };
        let p = if P == MAX_MEASUREMENTS {
            self.header.measurements
        } else {
            P
        };
        let mut x = [T::zero(); N];
        x[..n].copy_from_slice(&state.x_hat[..n]);
        if y.len() != p || !y.iter().all(|v| v.is_finite()) {
            let cmd = self.fail_safe(StepStatus::MeasurementFault);
            let u = self.applied(&cmd, self.rates(&x, n));
            state.x_hat[..n].copy_from_slice(&self.predict(&x, n, u)[..n]);
            (state.f, state.u, state.current) = (cmd.f, u, cmd.current);
            return cmd;
        }
        // Correction. Each array is cut to its length once, so the loops index without checks.
        let (c, l) = (&self.c[..p * n], &self.l[..n * p]);
        let mut innov = [T::zero(); P];
        for (i, e) in innov.iter_mut().enumerate().take(p) {
            *e = y[i] - paired_dot(&c[i * n..(i + 1) * n], &x[..n]);
        }
        if self.feedthrough {
            let u_hat = self.force_in_force(state, &x, n);
            for (e, d) in innov.iter_mut().zip(&self.d[..p]) {
                *e = *e - *d * u_hat;
            }
        }
        let mut xc = [T::zero(); N];
        for i in 0..n {
            // Summed one measurement at a time, in y's order: every table's bits depend on it.
            xc[i] = l[i * p..(i + 1) * p]
                .iter()
                .zip(&innov[..p])
                .fold(x[i], |acc, (li, e)| acc + *li * *e);
        }
        // The damper rule and the applied force both need these.
        let dv = self.rates(&xc, n);
        let cmd = match self.law.evaluate(&xc[..n]) {
            Ok(e) => self.command(e, dv),
            // Only a non-finite estimate fails here (dimensions were validated).
            Err(_) => self.fail_safe(StepStatus::EstimatorReset),
        };
        let u = self.applied(&cmd, dv);
        let next = self.predict(&xc, n, u);
        if cmd.status == StepStatus::EstimatorReset || next[..n].iter().any(|v| !v.is_finite()) {
            *state = State::default();
            return self.fail_safe(StepStatus::EstimatorReset);
        }
        state.x_hat[..n].copy_from_slice(&next[..n]);
        (state.f, state.u, state.current) = (cmd.f, u, cmd.current);
        cmd
    }

    /// The force acting at the predicted estimate `x` when `y` is read: the
    /// last command's spring and damper force there (a semiactive table
    /// holding the coefficient, or the current with a valve map), else the
    /// force applied since the last step.
    #[inline(always)]
    fn force_in_force<const N: usize>(&self, state: &State<T>, x: &[T; N], n: usize) -> T {
        match self.rates(x, n) {
            Some((d, v)) if self.header.mode == crate::Mode::Semiactive && state.f > T::zero() => {
                self.suspension_force(state.f, state.current, d, v)
            }
            _ => state.u,
        }
    }

    /// The force (N) the spring and the damper apply on the body at
    /// deflection `d` (m) and rate `v` (m/s), the damper set to coefficient
    /// `f` (N s/m) or, with a valve map, to `current` (A): `-(lambda_s d +
    /// f v)`, or `-(lambda_s d + F(v, current))` with the map's force.
    #[inline(always)]
    fn suspension_force(&self, f: T, current: T, d: T, v: T) -> T {
        match &self.valve {
            Some(map) => -(self.damper.spring_stiffness() * d + map_force(map, v, current)),
            None => self.damper.force_of_finite(f, d, v),
        }
    }

    /// The deflection (m) and rate (m/s) at `x` for a semiactive table when
    /// both are finite; `None` for an active table (unused) or a non-finite
    /// one (the damper is then set to `f_max` and no force is predicted).
    #[inline(always)]
    fn rates<const N: usize>(&self, x: &[T; N], n: usize) -> Option<(T, T)> {
        if !self.header.mode.is_semiactive() {
            return None;
        }
        let (d, v) = self.deflection_n(&x[..n], n);
        (d.is_finite() && v.is_finite()).then_some((d, v))
    }

    /// The command for law output `e`, with `dv` the deflection and rate at the estimate ([`Controller::rates`]).
    // A hint: with the valve map's current it grew past what the compiler inlined unasked on x86-64.
    #[inline]
    fn command(&self, e: Evaluation<T>, dv: Option<(T, T)>) -> Command<T> {
        if !e.u.is_finite() {
            return self.fail_safe(StepStatus::EstimatorReset);
        }
        let u = e.u.clamped(-self.u_max, self.u_max);
        let (f, current) = match dv {
            Some((d, v)) => (
                self.damper.coefficient_of_finite(u, d, v),
                self.valve_current(u, d, v),
            ),
            None => (self.damper.f_max(), self.fail_safe_current()),
        };
        let status = match e.status {
            Status::Inside => StepStatus::Ok,
            Status::Outside => StepStatus::OutsideRegions,
        };
        let region = e.region;
        Command {
            f,
            u_target: u,
            region,
            status,
            current,
        }
    }

    /// The valve current (A) for target force `u` (N) at deflection `d` (m)
    /// and rate `v` (m/s): the map's current for the damper force `F* =
    /// -(u + lambda_s d)`; zero without a map.
    #[inline(always)]
    fn valve_current(&self, u: T, d: T, v: T) -> T {
        match &self.valve {
            Some(map) => {
                let need = -(u + self.damper.spring_stiffness() * d);
                map_current(map, need, v, self.damper.rate_tolerance())
            }
            None => T::zero(),
        }
    }

    /// The map's fail-safe current (A); zero without a map.
    #[inline]
    fn fail_safe_current(&self) -> T {
        self.valve.as_ref().map_or(T::zero(), ValveMap::fail_safe)
    }

    fn fail_safe(&self, status: StepStatus) -> Command<T> {
        Command {
            f: self.damper.f_max(),
            u_target: T::zero(),
            region: OUTSIDE,
            status,
            current: self.fail_safe_current(),
        }
    }

    /// The force the plant receives: the saturated target (active) or the
    /// spring-plus-damper force at the estimate (semiactive; with a valve
    /// map, the map's force at the commanded current).
    fn applied(&self, cmd: &Command<T>, dv: Option<(T, T)>) -> T {
        match dv {
            // `cmd.f` is always within `[f_min, f_max]`, `cmd.current` within the map's currents.
            Some((d, v)) => self.suspension_force(cmd.f, cmd.current, d, v),
            None if self.header.mode.is_semiactive() => T::zero(),
            None => cmd.u_target,
        }
    }

    /// `G x + H u` over the first `n` entries.
    #[inline(always)]
    fn predict<const N: usize>(&self, x: &[T; N], n: usize, u: T) -> [T; N] {
        let (g, h) = (&self.g[..n * n], &self.h[..n]);
        let mut next = [T::zero(); N];
        for (i, v) in next.iter_mut().enumerate().take(n) {
            *v = h[i] * u + paired_dot(&g[i * n..(i + 1) * n], &x[..n]);
        }
        next
    }
}
