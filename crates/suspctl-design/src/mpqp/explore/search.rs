//! The search's state: the queue of candidate active sets, the sets seen,
//! the regions found with their neighbours, and the report.

use super::assess::{assess, Assessed, Kind};
use super::{Progress, Settings, TOL};
use crate::interrupt::checkpoint;
use crate::mpqp::lp::{dot, Rows};
use crate::mpqp::region::{chebyshev, factor};
use crate::mpqp::{CriticalRegion, Report, Scaled, LAW_TOL};
use crate::Result;
use rayon::prelude::*;
use std::collections::{HashSet, VecDeque};
use std::time::{Duration, Instant};

/// Candidates examined per batch: fixed, so that bounds and the partition
/// do not depend on the thread count.
const BATCH: usize = 256;

/// The search's state (see the module note).
pub(super) struct Search<'a> {
    pub(super) p: &'a Scaled,
    pub(super) settings: &'a Settings,
    pub(super) queue: VecDeque<(Vec<usize>, Vec<f64>)>,
    pub(super) seen: HashSet<Vec<usize>>,
    pub(super) regions: Vec<CriticalRegion>,
    /// Per region, its active set (scaled indices) and the sets offered
    /// from its facets (its neighbours).
    pub(super) sets: Vec<Vec<usize>>,
    pub(super) neighbours: Vec<Vec<Vec<usize>>>,
    pub(super) offered: Vec<Vec<usize>>,
    pub(super) report: Report,
    pub(super) start: Instant,
    pub(super) last_progress: Instant,
    /// The worker threads when `settings.threads > 1`.
    pub(super) pool: Option<rayon::ThreadPool>,
}

impl Search<'_> {
    /// Queues `set` (sorted) unless seen; a dependent set is replaced by its
    /// independent exchanges `set - {j}` for the rows `j` in `leave`.
    pub(super) fn offer(&mut self, set: Vec<usize>, near: &[f64], leave: &[usize]) {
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
    /// same partition; the caller's interrupt is asked at every candidate.
    pub(super) fn run_queue(&mut self, progress: &mut dyn FnMut(&Progress)) -> Result<()> {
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
                checkpoint()?;
                if let Some(why) = self.bound_hit() {
                    self.report.partial = Some(why);
                    self.queue.clear();
                    return Ok(());
                }
                self.apply(set, f);
            }
            if self.last_progress.elapsed() >= Duration::from_millis(200) {
                self.last_progress = Instant::now();
                progress(&self.progress());
            }
        }
        Ok(())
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
    pub(super) fn overlaps(&self) -> Result<(usize, usize, usize)> {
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
        let mut found: Vec<(bool, bool)> = Vec::with_capacity(pairs.len());
        // In chunks, so the caller's interrupt is asked between them.
        for chunk in pairs.chunks(BATCH) {
            checkpoint()?;
            match &self.pool {
                Some(pool) => {
                    found.extend(pool.install(|| chunk.par_iter().map(check).collect::<Vec<_>>()))
                }
                None => found.extend(chunk.iter().map(check)),
            }
        }
        let count = |k: fn(&(bool, bool)) -> bool| found.iter().filter(|f| k(f)).count();
        Ok((pairs.len(), count(|f| f.0), count(|f| f.1)))
    }
}
