//! The search over active sets by combinatorial adjacency, its bounds and
//! progress, the coverage repair, and feasible-parameter sampling.

use super::lp::{dot, Rows};
use super::region::{chebyshev, dependence, facets, facets_by, factor, Candidate, Origin};
use super::{qp, CriticalRegion, Mpqp, Report, Scaled, Solution, LAW_TOL};
use crate::geometry::Polytope;
use crate::{DesignError, Result, Rng};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use std::collections::{HashSet, VecDeque};
use std::time::{Duration, Instant};

/// Settings of [`super::solve_mpqp`].
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Stop after this many regions (the result is then partial). Default none.
    pub max_regions: Option<usize>,
    /// Stop after this wall time (the result is then partial). Default none.
    pub max_time: Option<Duration>,
    /// Regions whose largest inscribed ball is smaller (units of `th`) are
    /// taken as lower-dimensional. Default 1e-9.
    pub radius_tol: f64,
    /// Feasible parameters drawn after the search to check coverage and
    /// seed it again where a hole is found (0: no check). Default 512.
    pub repair_samples: usize,
    /// Seed of that sampling. Default 1.
    pub seed: u64,
    /// Drop constraints redundant in `(z, th)` (a repeated row's copies
    /// included) before the search; with `max_regions` below the number of
    /// constraints, only the copies (the LPs, one a constraint, would cost
    /// more than such a short search). Default true.
    pub prune: bool,
    /// Threads that examine candidates and check neighbours (1: serial).
    /// Every count gives the same partition in the same order. Default 1.
    pub threads: usize,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            max_regions: None,
            max_time: None,
            radius_tol: 1e-9,
            repair_samples: 512,
            seed: 1,
            prune: true,
            threads: 1,
        }
    }
}

impl Settings {
    /// The defaults with a caller's bounds: `max_time` in seconds (finite,
    /// > 0) and `threads` (default 1); each checked here, with an error naming it.
    pub fn bounded(
        max_regions: Option<usize>,
        max_time: Option<f64>,
        threads: Option<usize>,
    ) -> Result<Self> {
        if let Some(t) = max_time {
            if !(t.is_finite() && t > 0.0) {
                return Err(DesignError::Invalid {
                    name: "max_time",
                    reason: format!("must be a finite number of seconds > 0, got {t}"),
                });
            }
        }
        let s = Self {
            max_regions,
            max_time: max_time.map(Duration::from_secs_f64),
            threads: threads.unwrap_or(1),
            ..Self::default()
        };
        check_threads(s.threads)?;
        Ok(s)
    }
}

/// `threads` within 1 and this machine's cores: more only wait on each
/// other (the partition is the same for every count).
fn check_threads(threads: usize) -> Result<()> {
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    if (1..=cores).contains(&threads) {
        return Ok(());
    }
    Err(DesignError::Invalid {
        name: "threads",
        reason: format!("must be 1 to {cores} (the cores of this machine), got {threads}"),
    })
}

/// A progress report of a running search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Regions found so far.
    pub regions: usize,
    /// Active sets waiting to be examined.
    pub pending: usize,
    /// Active sets examined.
    pub candidates: usize,
    /// Seconds since the start.
    pub seconds: f64,
}

/// Containment and facet slack, units of `th` on unit-norm rows.
const TOL: f64 = 1e-9;

/// A dependence coefficient at most this fraction of the largest is taken
/// as zero or negative (its row cannot leave in an exchange).
const ALPHA_TOL: f64 = 1e-9;

/// A dual row equal to a primal facet row within this (unit-norm rows,
/// units of `th`) is the same hyperplane: its multiplier vanishes there.
const TIE_TOL: f64 = 1e-6;

struct Search<'a> {
    p: &'a Scaled,
    settings: &'a Settings,
    queue: VecDeque<(Vec<usize>, Vec<f64>)>,
    seen: HashSet<Vec<usize>>,
    regions: Vec<CriticalRegion>,
    /// Per region, its active set (scaled indices) and the sets offered
    /// from its facets (its neighbours).
    sets: Vec<Vec<usize>>,
    neighbours: Vec<Vec<Vec<usize>>>,
    offered: Vec<Vec<usize>>,
    report: Report,
    start: Instant,
    last_progress: Instant,
    /// The worker threads when `settings.threads > 1`.
    pool: Option<rayon::ThreadPool>,
}

impl Search<'_> {
    /// Queues `set` (sorted) unless seen; a dependent set is replaced by its
    /// independent exchanges `set - {j}` for the rows `j` in `leave`.
    fn offer(&mut self, set: Vec<usize>, near: &[f64], leave: &[usize]) {
        self.offered.push(set.clone());
        if !self.seen.insert(set.clone()) {
            return;
        }
        if factor(self.p, &set).is_some() {
            self.queue.push_back((set, near.to_vec()));
            return;
        }
        self.report.licq_failures += 1;
        for &j in leave {
            let swap: Vec<usize> = set.iter().copied().filter(|&x| x != j).collect();
            self.offered.push(swap.clone());
            if self.seen.insert(swap.clone()) && factor(self.p, &swap).is_some() {
                self.queue.push_back((swap, near.to_vec()));
            }
        }
    }

    fn bound_hit(&self) -> Option<String> {
        if let Some(max) = self.settings.max_regions {
            if self.regions.len() >= max {
                return Some(format!("stopped at max_regions = {max}"));
            }
        }
        if let Some(t) = self.settings.max_time {
            if self.start.elapsed() >= t {
                return Some(format!("stopped at max_time = {:.1} s", t.as_secs_f64()));
            }
        }
        None
    }

    /// Examines the queue in batches (in parallel with `threads > 1`) and
    /// applies the results in queue order, so every thread count gives the
    /// same partition.
    fn run_queue(&mut self, progress: &mut dyn FnMut(&Progress)) {
        while !self.queue.is_empty() {
            let batch: Vec<(Vec<usize>, Vec<f64>)> =
                self.queue.drain(..self.queue.len().min(BATCH)).collect();
            let (p, settings) = (self.p, self.settings);
            let assess_all = || -> Vec<Assessed> {
                batch
                    .par_iter()
                    .map(|(set, near)| assess(p, settings, set, near))
                    .collect()
            };
            let found = match &self.pool {
                Some(pool) => pool.install(assess_all),
                None => batch
                    .iter()
                    .map(|(set, near)| assess(p, settings, set, near))
                    .collect(),
            };
            for ((set, _), f) in batch.into_iter().zip(found) {
                if let Some(why) = self.bound_hit() {
                    self.report.partial = Some(why);
                    self.queue.clear();
                    return;
                }
                self.apply(set, f);
            }
            if self.last_progress.elapsed() >= Duration::from_millis(200) {
                self.last_progress = Instant::now();
                progress(&self.progress());
            }
        }
    }

    fn progress(&self) -> Progress {
        Progress {
            regions: self.regions.len(),
            pending: self.queue.len(),
            candidates: self.report.candidates,
            seconds: self.start.elapsed().as_secs_f64(),
        }
    }

    /// Applies the assessment of one candidate: counts it, and stores and
    /// expands its region if full-dimensional.
    fn apply(&mut self, set: Vec<usize>, found: Assessed) {
        self.report.candidates += 1;
        self.report.lps += found.lps;
        let (region, offers) = match found.kind {
            Kind::LicqFailure => return self.report.licq_failures += 1,
            Kind::Empty => return self.report.empty += 1,
            Kind::LowerDimensional { offers, centre } => {
                self.report.lower_dimensional += 1;
                for (next, leave) in offers {
                    self.offer(next, &centre, &leave);
                }
                return;
            }
            Kind::Region(region, offers) => (region, offers),
        };
        self.offered.clear();
        for (next, leave) in offers {
            self.offer(next, region.centre.as_slice(), &leave);
        }
        self.regions.push(*region);
        self.neighbours.push(std::mem::take(&mut self.offered));
        self.sets.push(set);
    }

    /// Checks every pair of neighbouring regions by LP: a shared interior
    /// (Chebyshev radius above the tolerance) is an overlap, a conflict if
    /// the optimisers differ there by more than [`LAW_TOL`]. Returns
    /// (pairs, overlaps, conflicts).
    fn overlaps(&self) -> (usize, usize, usize) {
        let index: std::collections::HashMap<&Vec<usize>, usize> =
            self.sets.iter().enumerate().map(|(i, s)| (s, i)).collect();
        // Each unordered pair of neighbours once, in a deterministic order.
        let mut neighbour_pairs = std::collections::BTreeSet::new();
        for (i, sets) in self.neighbours.iter().enumerate() {
            for j in sets
                .iter()
                .filter_map(|s| index.get(s).copied())
                .filter(|&j| j != i)
            {
                neighbour_pairs.insert((i.min(j), i.max(j)));
            }
        }
        let n = self.p.n;
        // Per pair: (shared interior, optimisers differ there).
        let check = |&(i, j): &(usize, usize)| -> (bool, bool) {
            let (ri, rj) = (&self.regions[i], &self.regions[j]);
            // A facet of one that is a facet of the other, facing away, puts
            // them on two sides of one hyperplane: no shared interior, no LP.
            let (pi, pj) = (&ri.polytope, &rj.polytope);
            let opposite = |a: usize, b: usize| {
                (pi.b()[a] + pj.b()[b]).abs() <= TOL
                    && (0..n).all(|c| (pi.a()[(a, c)] + pj.a()[(b, c)]).abs() <= TOL)
            };
            if (0..pi.rows()).any(|a| (0..pj.rows()).any(|b| opposite(a, b))) {
                return (false, false);
            }
            let mut rows = Rows::new(n);
            let mut rhs = Vec::new();
            rows.append(pi, &mut rhs);
            rows.append(pj, &mut rhs);
            let Some((c, rad)) = chebyshev(&rows, &rhs, ri.centre.as_slice(), 1.0) else {
                return (false, false);
            };
            // The ball must really be inside both (the dense LP can end at an
            // infeasible point on degenerate vertices; see the note).
            let inside = (0..rhs.len()).all(|q| dot(rows.row(q), &c) <= rhs[q] - 0.5 * rad);
            if !(rad > self.settings.radius_tol && inside) {
                return (false, false);
            }
            let (zi, zj) = (ri.optimiser(&c), rj.optimiser(&c));
            (true, (&zi - &zj).amax() > LAW_TOL * (1.0 + zi.amax()))
        };
        let pairs: Vec<(usize, usize)> = neighbour_pairs.into_iter().collect();
        let found: Vec<(bool, bool)> = match &self.pool {
            Some(pool) => pool.install(|| pairs.par_iter().map(check).collect()),
            None => pairs.iter().map(check).collect(),
        };
        let count = |k: fn(&(bool, bool)) -> bool| found.iter().filter(|f| k(f)).count();
        (pairs.len(), count(|f| f.0), count(|f| f.1))
    }
}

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

/// Candidates examined per batch: fixed, so that bounds and the partition
/// do not depend on the thread count.
const BATCH: usize = 256;

/// What one candidate active set turned out to be.
struct Assessed {
    lps: usize,
    kind: Kind,
}

enum Kind {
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
type Offer = (Vec<usize>, Vec<usize>);

/// The region of `set` (a pure function of the set and the point near it,
/// so candidates can be assessed in any order or in parallel).
fn assess(p: &Scaled, settings: &Settings, set: &[usize], near: &[f64]) -> Assessed {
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

/// Drops constraints implied by the others and the parameter set in the
/// joint space `(th, y)`, and every copy but the first of a row stated
/// more than once; returns the problem and how many were dropped.
/// Drops the rows redundant in `(z, th)` (see [`Settings::prune`]), or with
/// `facets` false only the repeated copies (no LP); past `deadline` it stops
/// and keeps every row (pruning only saves work later).
fn prune(s: Scaled, p: &Mpqp, deadline: Option<Instant>, facets: bool) -> Result<(Scaled, usize)> {
    let (joint, rhs) = joint_rows(&s);
    let start = vec![0.0; s.n + s.nz];
    let Some((c, r)) = chebyshev(&joint, &rhs, &start, 1.0) else {
        return Err(DesignError::Invalid {
            name: "A",
            reason: "the constraints admit no (z, th) with th in theta".into(),
        });
    };
    if r <= TOL {
        return Err(DesignError::Invalid {
            name: "A",
            reason: "the feasible set of (z, th) has no interior".into(),
        });
    }
    // `facets` reports a row stated twice with its twin; one copy is kept
    // (the terminal set repeats state-box rows of x_N: with both, every
    // region where that row is active is found once per copy).
    let found = if facets {
        let Some(found) = facets_by(&joint, &rhs, &c, TOL, deadline) else {
            return Ok((s, 0));
        };
        found
    } else {
        (0..s.m).collect()
    };
    let mut keep: Vec<usize> = Vec::new();
    for i in found.into_iter().filter(|&i| i < s.m) {
        if !keep.iter().any(|&k| joint.same(&rhs, k, i, TOL)) {
            keep.push(i);
        }
    }
    if keep.len() == s.m {
        return Ok((s, 0));
    }
    let dropped = s.m - keep.len();
    let idx: Vec<usize> = keep.iter().map(|&i| s.index[i]).collect();
    let sub = Mpqp {
        a: p.a.select_rows(&idx),
        b: DVector::from_iterator(idx.len(), idx.iter().map(|&i| p.b[i])),
        b_th: p.b_th.select_rows(&idx),
        ..p.clone()
    };
    let mut t = Scaled::new(&sub)?;
    t.index = idx;
    Ok((t, dropped))
}

/// The joint polytope `[-B A] (th, y) <= b`, then the `th` rows (unit norm).
fn joint_rows(s: &Scaled) -> (Rows, Vec<f64>) {
    let (n, nz) = (s.n, s.nz);
    let mut rows = Rows::new(n + nz);
    let mut rhs = Vec::new();
    let mut row = vec![0.0; n + nz];
    for i in 0..s.m {
        for c in 0..n {
            row[c] = -s.b_th[i * n + c];
        }
        row[n..].copy_from_slice(s.a.row(i));
        rows.push(&row);
        rhs.push(s.b[i]);
    }
    for t in 0..s.theta_b.len() {
        row.iter_mut().for_each(|v| *v = 0.0);
        row[..n].copy_from_slice(s.theta_a.row(t));
        rows.push(&row);
        rhs.push(s.theta_b[t]);
    }
    (rows, rhs)
}

/// Hit-and-run in the joint polytope from its Chebyshev centre: `count`
/// parameters, `n + nz` steps apart, seeded.
pub(crate) fn sample(s: &Scaled, count: usize, seed: u64) -> Vec<Vec<f64>> {
    let (rows, rhs) = joint_rows(s);
    let dim = s.n + s.nz;
    let Some((mut x, r)) = chebyshev(&rows, &rhs, &vec![0.0; dim], 1.0) else {
        return Vec::new();
    };
    if r <= TOL {
        return Vec::new();
    }
    let mut rng = Rng::new(seed);
    let mut out = Vec::with_capacity(count);
    let thin = dim.max(4);
    while out.len() < count {
        for _ in 0..thin {
            let d: Vec<f64> = (0..dim).map(|_| rng.normal()).collect();
            let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
            for i in 0..rhs.len() {
                let ad = dot(rows.row(i), &d);
                let slack = rhs[i] - dot(rows.row(i), &x);
                if ad > 1e-14 {
                    hi = hi.min(slack / ad);
                } else if ad < -1e-14 {
                    lo = lo.max(slack / ad);
                }
            }
            if lo.is_finite() && hi.is_finite() && hi > lo {
                let t = rng.range(lo, hi);
                x.iter_mut().zip(&d).for_each(|(xi, di)| *xi += t * di);
            }
        }
        out.push(x[..s.n].to_vec());
    }
    out
}

pub(super) fn run(
    problem: &Mpqp,
    settings: &Settings,
    progress: &mut dyn FnMut(&Progress),
) -> Result<Solution> {
    if !(settings.radius_tol.is_finite() && settings.radius_tol > 0.0) {
        return Err(DesignError::Invalid {
            name: "radius_tol",
            reason: format!("must be finite and > 0, got {}", settings.radius_tol),
        });
    }
    check_threads(settings.threads)?;
    let pool = match settings.threads {
        1 => None,
        t => Some(
            rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .map_err(|e| DesignError::Invalid {
                    name: "threads",
                    reason: format!("no thread pool of {t}: {e}"),
                })?,
        ),
    };
    let start = Instant::now();
    let mut s = Scaled::new(problem)?;
    let mut dropped = 0;
    if settings.prune {
        // Pruning (one LP a constraint: long for long horizons) gets at most half of max_time, the search the rest.
        // A run capped below as many regions as rows does not pay for those LPs: it drops only the copies.
        let facets = settings.max_regions.is_none_or(|r| r >= s.m);
        (s, dropped) = prune(s, problem, settings.max_time.map(|t| start + t / 2), facets)?;
    }
    let mut search = Search {
        p: &s,
        settings,
        queue: VecDeque::new(),
        seen: HashSet::new(),
        regions: Vec::new(),
        sets: Vec::new(),
        neighbours: Vec::new(),
        offered: Vec::new(),
        report: Report {
            redundant_constraints: dropped,
            ..Report::default()
        },
        start,
        last_progress: start,
        pool,
    };
    // Seeds: the optimal active set at the joint Chebyshev centre, and the empty set.
    let seeds = sample(&s, 1, settings.seed);
    for th in &seeds {
        if let qp::Direct::Solved(_, mut act) = qp::solve(&s, th) {
            act.sort_unstable();
            search.offer(act, th, &[]);
        }
    }
    search.offer(
        Vec::new(),
        seeds.first().map_or(&[][..], |v| v.as_slice()),
        &[],
    );
    search.run_queue(progress);
    // Coverage check: locate sampled feasible parameters; solve the holes directly.
    if settings.repair_samples > 0 && search.report.partial.is_none() {
        for round in 0..8 {
            let mut holes = 0;
            for th in sample(
                &s,
                settings.repair_samples,
                settings.seed.wrapping_add(round + 1),
            ) {
                if search.regions.iter().any(|r| r.contains(&th, TOL)) {
                    continue;
                }
                if let qp::Direct::Solved(_, mut act) = qp::solve(&s, &th) {
                    act.sort_unstable();
                    holes += 1;
                    search.seen.remove(&act);
                    search.offer(act, &th, &[]);
                }
            }
            search.report.repairs += holes;
            if holes == 0 {
                break;
            }
            search.run_queue(progress);
        }
    }
    (
        search.report.neighbour_pairs,
        search.report.overlaps,
        search.report.overlap_conflicts,
    ) = search.overlaps();
    let Search {
        regions,
        mut report,
        ..
    } = search;
    let regions: Vec<CriticalRegion> = regions
        .into_iter()
        .map(|r| with_value(problem, r))
        .collect();
    report.regions = regions.len();
    report.seconds = start.elapsed().as_secs_f64();
    progress(&Progress {
        regions: regions.len(),
        pending: 0,
        candidates: report.candidates,
        seconds: report.seconds,
    });
    Ok(Solution { regions, report })
}

/// Fills in the value function `1/2 z'Hz + (F th + f)'z` at `z = K th + k`.
fn with_value(p: &Mpqp, mut r: CriticalRegion) -> CriticalRegion {
    let (k, k0) = (&r.k_th, &r.k_0);
    let q = k.transpose() * &p.h * k + p.f_th.transpose() * k + k.transpose() * &p.f_th;
    r.value_q = (&q + q.transpose()) * 0.5;
    r.value_l = k.transpose() * &p.h * k0 + p.f_th.transpose() * k0 + k.transpose() * &p.f;
    r.value_c = 0.5 * (k0.transpose() * &p.h * k0)[0] + p.f.dot(k0);
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sampling_stays_inside_the_joint_polytope() {
        // z in [-1, 1], th in [-2, 2], z <= th: feasible th in [-1, 2].
        let p = Mpqp::new(
            DMatrix::identity(1, 1),
            DVector::zeros(1),
            DMatrix::zeros(1, 1),
            DMatrix::from_column_slice(3, 1, &[1.0, -1.0, 1.0]),
            DVector::from_column_slice(&[1.0, 1.0, 0.0]),
            DMatrix::from_column_slice(3, 1, &[0.0, 0.0, 1.0]),
            Polytope::from_box(&[-2.0], &[2.0]).unwrap(),
        )
        .unwrap();
        let xs = super::super::sample_feasible(&p, 2000, 3).unwrap();
        assert!(xs
            .iter()
            .all(|x| (-1.0 - 1e-9..=2.0 + 1e-9).contains(&x[0])));
        let low = xs.iter().filter(|x| x[0] < 0.0).count() as f64 / 2000.0;
        // Uniform in the joint set: area 4, of which 1/2 has th < 0.
        assert!(low > 0.05 && low < 0.25, "{low}");
    }
}
