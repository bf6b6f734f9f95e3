//! One candidate active set assessed: its region if full-dimensional, and
//! the neighbouring sets its facets name (with the LICQ exchanges).

use super::{Settings, ALPHA_TOL, TIE_TOL, TOL};
use crate::geometry::Polytope;
use crate::mpqp::region::{chebyshev, dependence, facets, factor, Candidate, Origin};
use crate::mpqp::{CriticalRegion, Scaled};
use nalgebra::{DMatrix, DVector};

/// The stored region in the original variables.
fn region(
    p: &Scaled,
    set: &[usize],
    cand: &Candidate,
    fac: &[usize],
    c: Vec<f64>,
    r: f64,
) -> CriticalRegion {
    let (n, nz) = (p.n, p.nz);
    // y = -H^-1 (F th + f + A_act' lambda(th)), lambda = l_th th + l_0.
    let mut rhs_th = DMatrix::from_row_slice(nz, n, &p.f_th);
    let mut rhs_0 = DVector::from_column_slice(&p.f);
    for (r_i, &j) in set.iter().enumerate() {
        let aj = p.a.row(j);
        for a in 0..nz {
            for b in 0..n {
                rhs_th[(a, b)] += aj[a] * cand.l_th[r_i * n + b];
            }
            rhs_0[a] += aj[a] * cand.l_0[r_i];
        }
    }
    let h_inv = DMatrix::from_row_slice(nz, nz, &p.h_inv);
    let dm = DMatrix::from_diagonal(&DVector::from_column_slice(&p.d));
    let k_th = -(&dm * &h_inv * rhs_th);
    let k_0 = -(&dm * &h_inv * rhs_0);
    let mut a = DMatrix::zeros(fac.len(), n);
    let mut b = DVector::zeros(fac.len());
    for (row, &i) in fac.iter().enumerate() {
        a.row_mut(row).copy_from_slice(cand.g_mat.row(i));
        b[row] = cand.g[i];
    }
    CriticalRegion {
        active: set.iter().map(|&i| p.index[i]).collect(),
        polytope: Polytope::from_unit_rows(a, b),
        k_th,
        k_0,
        value_q: DMatrix::zeros(n, n),
        value_l: DVector::zeros(n),
        value_c: 0.0,
        centre: DVector::from_vec(c),
        radius: r,
    }
}

/// What one candidate active set turned out to be.
pub(super) struct Assessed {
    pub(super) lps: usize,
    pub(super) kind: Kind,
}

pub(super) enum Kind {
    LicqFailure,
    Empty,
    /// A sliver (radius below the tolerance): not stored, but the sets its
    /// facets name are offered, from its centre.
    LowerDimensional {
        offers: Vec<Offer>,
        centre: Vec<f64>,
    },
    /// A full-dimensional region and the sets its facets name, each with
    /// the rows that may leave it if it is dependent (the LICQ exchanges).
    Region(Box<CriticalRegion>, Vec<Offer>),
}

/// A neighbouring active set and the rows that may leave it if it is dependent.
pub(super) type Offer = (Vec<usize>, Vec<usize>);

/// The region of `set` (a pure function of the set and the point near it,
/// so candidates can be assessed in any order or in parallel).
pub(super) fn assess(p: &Scaled, settings: &Settings, set: &[usize], near: &[f64]) -> Assessed {
    let done = |lps, kind| Assessed { lps, kind };
    let Some(l) = factor(p, set) else {
        return done(0, Kind::LicqFailure);
    };
    let Some(cand) = Candidate::new(p, set, &l) else {
        return done(0, Kind::Empty);
    };
    let Some((c, r)) = chebyshev(&cand.g_mat, &cand.g, near, 1.0) else {
        return done(1, Kind::Empty);
    };
    if r <= -TOL {
        return done(1, Kind::Empty);
    }
    let fac = facets(&cand.g_mat, &cand.g, &c, TOL);
    let offers = offers_of(p, set, &l, &cand, &fac);
    if r <= settings.radius_tol {
        return done(1, Kind::LowerDimensional { offers, centre: c });
    }
    let region = region(p, set, &cand, &fac, c, r);
    done(1 + cand.g.len(), Kind::Region(Box::new(region), offers))
}

/// The sets named by the facets `fac` of the region of `set` (`l` its
/// factor): a primal facet adds its row, a dual facet drops its row.
fn offers_of(p: &Scaled, set: &[usize], l: &[f64], cand: &Candidate, fac: &[usize]) -> Vec<Offer> {
    let mut offers = Vec::with_capacity(fac.len());
    for &f in fac {
        match cand.origin[f] {
            Origin::Primal(i) => {
                let mut next = set.to_vec();
                next.push(i);
                next.sort_unstable();
                offers.push((next, leaving(p, set, l, cand, fac, f, i)));
            }
            Origin::Dual(j) => offers.push((
                set.iter().copied().filter(|&x| x != j).collect(),
                Vec::new(),
            )),
            Origin::Theta(_) => {}
        }
    }
    offers
}

/// The rows of `set` (`l` its factor) that may leave when row `i` (primal
/// facet row `f` of `cand`) joins and `set + {i}` is dependent. Beyond the
/// facet the multipliers move along the dependence `a_i = sum alpha_j a_j`:
/// `lambda - t alpha`, `lambda_i = t >= 0`, so row `j` leaves first only if
/// `alpha_j > 0`, or if `lambda_j` vanishes on the whole facet (its dual
/// row is the facet row: a degenerate vertex), where `t = 0`.
fn leaving(
    p: &Scaled,
    set: &[usize],
    l: &[f64],
    cand: &Candidate,
    fac: &[usize],
    f: usize,
    i: usize,
) -> Vec<usize> {
    let alpha = dependence(p, set, l, i);
    let top = alpha.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
    let tied = |j: usize| {
        fac.iter().any(|&q| {
            cand.origin[q] == Origin::Dual(j)
                && (cand.g[q] - cand.g[f]).abs() <= TIE_TOL
                && cand
                    .g_mat
                    .row(q)
                    .iter()
                    .zip(cand.g_mat.row(f))
                    .all(|(a, b)| (a - b).abs() <= TIE_TOL)
        })
    };
    set.iter()
        .zip(&alpha)
        .filter(|&(&j, &a)| a > ALPHA_TOL * top || tied(j))
        .map(|(&j, _)| j)
        .collect()
}
