//! On-line switching laws: find the region of `x`, return `u = -k' x`.
//!
//! Both laws borrow their tables (no heap, no copy) and cost at most one pass
//! over the table per call: the worst case is fixed by the table's size.

use crate::{Error, Input, Real};

/// Whether the state lay in one of the law's regions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// `x` is in the reported region.
    Inside,
    /// `x` is outside every region: the fallback gain is used (the
    /// outermost region's for OGS and dVSC, the stored LQR law for explicit
    /// MPC), its force saturated at `u_max`, and the region reported is
    /// [`OUTSIDE`].
    Outside,
}

/// The region number that means "no region chose the force": the state is
/// outside every region, the law has no regions, or a fail-safe acted.
/// Regions inside are numbered from 1. The same rule holds in
/// [`Evaluation`], [`crate::Command`], the design crate's simulation records
/// and Python.
pub const OUTSIDE: usize = 0;

/// A switching law's output at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluation<T> {
    /// Force `u = -k_i' x`, N (saturated at `u_max` when `Outside`).
    pub u: T,
    /// Region index, 1-based; [`OUTSIDE`] (0) when `Outside`.
    pub region: usize,
    /// Inside a region, or the flagged fallback.
    pub status: Status,
}

/// `a . b` over `min(len)` entries, unrolled for the paper's n = 2 and 4
/// (one bounds check, no loop) since it is the whole cost of a lookup.
/// For n = 4 the sum is grouped `(a0 b0 + a2 b2) + (a1 b1 + a3 b3)`: two
/// 2-lane products, one vector add and one horizontal add (the grouping
/// `(a0 b0 + a1 b1) + ...` needs two more shuffles). Every on-line test of
/// a row calls this one function, so all of them round alike.
#[inline(always)]
pub(crate) fn dot<T: Real>(a: &[T], b: &[T]) -> T {
    match (a, b) {
        ([a0, a1, a2, a3], [b0, b1, b2, b3, ..]) => {
            (*a0 * *b0 + *a2 * *b2) + (*a1 * *b1 + *a3 * *b3)
        }
        ([a0, a1], [b0, b1, ..]) => *a0 * *b0 + *a1 * *b1,
        _ => a.iter().zip(b).fold(T::zero(), |s, (x, y)| s + *x * *y),
    }
}

pub(crate) fn check_state<T: Real>(x: &[T], n: usize) -> Result<(), Error> {
    check_table(x, n, Input::State)
}

/// Errors unless `v` has `len` entries, all finite (`what` names it).
pub(crate) fn check_table<T: Real>(v: &[T], len: usize, what: Input) -> Result<(), Error> {
    if v.len() != len {
        return Err(Error::Length(what));
    }
    if v.iter().any(|x| !x.is_finite()) {
        return Err(Error::NonFinite(what));
    }
    Ok(())
}

pub(crate) fn check_u_max<T: Real>(u_max: T) -> Result<(), Error> {
    if !u_max.is_finite() {
        return Err(Error::NonFinite(Input::UMax));
    }
    if u_max <= T::zero() {
        return Err(Error::Negative(Input::UMax));
    }
    Ok(())
}

/// OGS law (paper §2): regions `Gamma_i = {x : H_i x <= h_i}`, `i = 1..m`,
/// each with gain `k_i`. On-line: the *highest-index* region containing `x`
/// (regions are tested, never assumed nested).
#[derive(Debug, Clone, Copy)]
pub struct PolytopeLaw<'a, T> {
    n: usize,
    u_max: T,
    facets: &'a [T],
    offsets: &'a [T],
    starts: &'a [u32],
    gains: &'a [T],
    symmetric: bool,
}

impl<'a, T: Real> PolytopeLaw<'a, T> {
    /// A law over state dimension `n` with force bound `u_max` (N).
    ///
    /// `starts` has `m + 1` increasing entries, `starts[0] = 0`: region `i`
    /// (0-based here) owns facets `starts[i]..starts[i+1]`. `facets` holds
    /// those rows of `H` row-major (`n` entries each), `offsets` the matching
    /// `h`, and `gains` the `m` gains `k_i` (`n` entries each, N per state unit).
    pub fn new(
        n: usize,
        u_max: T,
        facets: &'a [T],
        offsets: &'a [T],
        starts: &'a [u32],
        gains: &'a [T],
    ) -> Result<Self, Error> {
        check_u_max(u_max)?;
        let m = starts
            .len()
            .checked_sub(1)
            .filter(|&m| m > 0)
            .ok_or(Error::NoRegions)?;
        if starts[0] != 0 || starts.windows(2).any(|w| w[1] < w[0]) {
            return Err(Error::Inconsistent(Input::RegionStarts));
        }
        let rows = starts[m] as usize;
        check_table(offsets, rows, Input::Offsets)?;
        check_table(
            facets,
            rows.checked_mul(n).ok_or(Error::Length(Input::Facets))?,
            Input::Facets,
        )?;
        check_table(
            gains,
            m.checked_mul(n).ok_or(Error::Length(Input::Gains))?,
            Input::Gains,
        )?;
        Ok(Self {
            n,
            u_max,
            facets,
            offsets,
            starts,
            gains,
            symmetric: false,
        })
    }

    /// Declares every stored facet to stand for the pair `|H_j x| <= h_j`
    /// (regions symmetric about the origin, as OGS regions without state
    /// constraints are): half the rows, half the work, the same sets.
    pub fn symmetric(mut self, symmetric: bool) -> Self {
        self.symmetric = symmetric;
        self
    }

    /// Number of regions `m`.
    pub fn regions(&self) -> usize {
        self.starts.len() - 1
    }

    /// State dimension `n`.
    pub fn order(&self) -> usize {
        self.n
    }

    /// Force bound `u_max`, N.
    pub fn u_max(&self) -> T {
        self.u_max
    }

    /// Gain `k_i` of region `i` (0-based), `n` entries.
    #[inline]
    pub fn gain(&self, i: usize) -> &'a [T] {
        &self.gains[i * self.n..(i + 1) * self.n]
    }

    /// Whether `x` is in region `i` (0-based): every facet `H_j x <= h_j`
    /// (`|H_j x| <= h_j` if [`PolytopeLaw::symmetric`]).
    #[inline]
    pub fn contains(&self, i: usize, x: &[T]) -> bool {
        self.contains_n::<0>(i, x)
    }

    /// The highest region holding `x`, rows of length `N` (0: `n`, at run time).
    #[inline(always)]
    fn find<const N: usize>(&self, x: &[T]) -> Option<usize> {
        (0..self.regions())
            .rev()
            .find(|&i| self.contains_n::<N>(i, x))
    }

    #[inline(always)]
    fn contains_n<const N: usize>(&self, i: usize, x: &[T]) -> bool {
        let n = if N == 0 { self.n } else { N };
        let x = &x[..n];
        let (lo, hi) = (self.starts[i] as usize, self.starts[i + 1] as usize);
        let mut rows = self.facets[lo * n..hi * n]
            .chunks_exact(n)
            .zip(&self.offsets[lo..hi]);
        if self.symmetric {
            rows.all(|(a, b)| dot(a, x).abs() <= *b)
        } else {
            rows.all(|(a, b)| dot(a, x) <= *b)
        }
    }

    /// The force and region for state `x` (length `n`, finite).
    #[inline]
    pub fn evaluate(&self, x: &[T]) -> Result<Evaluation<T>, Error> {
        check_state(x, self.n)?;
        // The paper's orders get the search with the row length known at
        // compile time (unrolled); others share the general one.
        let found = match self.n {
            2 => self.find::<2>(x),
            4 => self.find::<4>(x),
            _ => self.find::<0>(x),
        };
        Ok(finish(found, x, self.gains, self.n, self.u_max))
    }
}

/// dVSC law (paper §3): nested ellipsoids `G_p = {x : x' R_p x <= c_p}`,
/// `p = 1..m`, each with gain `k_p`. On-line: the smallest `G_p` containing
/// `x`, i.e. the highest index whose ellipsoid contains it.
#[derive(Debug, Clone, Copy)]
pub struct EllipsoidLaw<'a, T> {
    n: usize,
    u_max: T,
    shapes: &'a [T],
    levels: &'a [T],
    gains: &'a [T],
    nested: bool,
}

impl<'a, T: Real> EllipsoidLaw<'a, T> {
    /// A law over state dimension `n` with force bound `u_max` (N):
    /// `shapes` holds the `m` matrices `R_p` (`n * n` each, row-major),
    /// `levels` the `c_p`, `gains` the `k_p` (`n` each, N per state unit).
    pub fn new(
        n: usize,
        u_max: T,
        shapes: &'a [T],
        levels: &'a [T],
        gains: &'a [T],
    ) -> Result<Self, Error> {
        check_u_max(u_max)?;
        let m = levels.len();
        if m == 0 {
            return Err(Error::NoRegions);
        }
        check_table(levels, m, Input::Levels)?;
        check_table(
            shapes,
            m.checked_mul(n * n).ok_or(Error::Length(Input::Shapes))?,
            Input::Shapes,
        )?;
        check_table(
            gains,
            m.checked_mul(n).ok_or(Error::Length(Input::Gains))?,
            Input::Gains,
        )?;
        Ok(Self {
            n,
            u_max,
            shapes,
            levels,
            gains,
            nested: false,
        })
    }

    /// Declares the ellipsoids nested (`G_(p+1)` inside `G_p`, as the design's
    /// test (22) verifies): the lookup then bisects, `log2 m` tests instead
    /// of `m`, with the same answer. Without it every ellipsoid is tested.
    pub fn assume_nested(mut self, nested: bool) -> Self {
        self.nested = nested;
        self
    }

    /// Number of ellipsoids `m`.
    pub fn regions(&self) -> usize {
        self.levels.len()
    }

    /// State dimension `n`.
    pub fn order(&self) -> usize {
        self.n
    }

    /// Whether `x' R_p x <= c_p` for ellipsoid `p` (0-based).
    #[inline]
    pub fn contains(&self, p: usize, x: &[T]) -> bool {
        let n = self.n;
        let r = &self.shapes[p * n * n..(p + 1) * n * n];
        let q = r
            .chunks_exact(n)
            .zip(x)
            .fold(T::zero(), |s, (row, xi)| s + *xi * dot(row, x));
        q <= self.levels[p]
    }

    /// The force and region for state `x` (length `n`, finite).
    #[inline]
    pub fn evaluate(&self, x: &[T]) -> Result<Evaluation<T>, Error> {
        check_state(x, self.n)?;
        let found = if self.nested {
            // Invariant: ellipsoids below `lo` contain x, from `hi` on they do not.
            let (mut lo, mut hi) = (0, self.regions());
            while lo < hi {
                let mid = lo + (hi - lo) / 2;
                if self.contains(mid, x) {
                    lo = mid + 1;
                } else {
                    hi = mid;
                }
            }
            lo.checked_sub(1)
        } else {
            (0..self.regions()).rev().find(|&p| self.contains(p, x))
        };
        Ok(finish(found, x, self.gains, self.n, self.u_max))
    }
}

/// `u = -k' x` for the found region, or the flagged fallback: the
/// outermost gain (region 1's), saturated, reported as [`OUTSIDE`].
#[inline]
fn finish<T: Real>(
    found: Option<usize>,
    x: &[T],
    gains: &[T],
    n: usize,
    u_max: T,
) -> Evaluation<T> {
    let i = found.unwrap_or(0);
    let u = -dot(&gains[i * n..(i + 1) * n], x);
    match found {
        Some(_) => Evaluation {
            u,
            region: i + 1,
            status: Status::Inside,
        },
        None => finish_outside(u, u_max),
    }
}

/// The fallback's evaluation: `u` saturated at `u_max`, [`OUTSIDE`].
#[inline]
pub(crate) fn finish_outside<T: Real>(u: T, u_max: T) -> Evaluation<T> {
    Evaluation {
        u: u.clamped(-u_max, u_max),
        region: OUTSIDE,
        status: Status::Outside,
    }
}
