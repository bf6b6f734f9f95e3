//! The on-line form of an explicit MPC: the merged first-move law, its
//! search tree and the LQR fallback, in the core's arrays (table kind 3).
//! Its `evaluate` runs the core's `PwaLaw` on them, so the design, Python
//! and a firmware compute the same command from the same numbers.

use super::Empc;
use crate::export::LawTables;
use crate::mpqp::{self, Child, Domain, Leaves, MergeReport, Pwa, Tree, TreeReport, TreeSettings};
use crate::Result;
use nalgebra::DVector;
use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use suspctl_core::{Evaluation, Indices, PwaLaw, Real, Regions};

/// The arrays of [`suspctl_core::PwaLaw`] and how they were made.
#[derive(Debug, Clone)]
pub struct EmpcTables {
    n: usize,
    u_max: f64,
    starts: Vec<u32>,
    planes: Vec<f64>,
    rows: Vec<u32>,
    hot_rows: Vec<f64>,
    gains: Vec<f64>,
    affine: Vec<f64>,
    fallback: Vec<f64>,
    nodes: Vec<u32>,
    children: Vec<u32>,
    leaf_starts: Vec<u32>,
    leaf_regions: Vec<u32>,
    /// Per stored region, the design's regions whose union it is (0-based).
    sources: Vec<Vec<usize>>,
    /// Whether each leaf holds one law ([`mpqp::Leaves::Law`]).
    pub laws: bool,
    /// The odd law's mirror axis `j`: only regions meeting `x_j >= 0` are
    /// stored ([`mpqp::Mpqp::is_odd`], [`Pwa::half`]); `None` stores them all.
    pub mirror: Option<usize>,
    /// Regions before and after merging (the whole law; the table stores
    /// [`EmpcTables::regions`]).
    pub merge: MergeReport,
    /// The search tree's size and depth.
    pub tree: TreeReport,
    /// The settings it was built with.
    pub settings: OnlineSettings,
}

/// A pool of hyperplanes, each stored once up to sign: rows equal to 1e-10
/// (unit-norm rows, offsets in units of x) share an entry, far below the
/// 1e-9 a region or tree cell must hold.
#[derive(Default)]
struct Pool {
    /// `[a, b]` per hyperplane, as the core's `Regions::planes`.
    planes: Vec<f64>,
    index: HashMap<Vec<i64>, usize>,
}

impl Pool {
    /// The reference of row `a' x <= b`: `2 p` if plane `p` is `(a, b)`, `2 p + 1` if it is `(-a, -b)`.
    fn reference(&mut self, a: &[f64], b: f64) -> u32 {
        let key = |s: f64| -> Vec<i64> {
            a.iter()
                .chain([&b])
                .map(|v| (s * v * 1e10).round() as i64)
                .collect()
        };
        let (k, flipped) = (key(1.0), key(-1.0));
        let (k, sign) = if k <= flipped {
            (k, 1.0)
        } else {
            (flipped, -1.0)
        };
        let w = a.len() + 1;
        // The key proposes an entry; the values decide (a rounding cast saturates far out).
        let same = |p: usize| {
            self.planes[p * w..(p + 1) * w]
                .iter()
                .zip(a.iter().chain([&b]))
                .all(|(x, y)| (x - sign * y).abs() <= 1e-10)
        };
        let p = match self.index.get(&k) {
            Some(&p) if same(p) => p,
            _ => {
                let p = self.planes.len() / w;
                self.planes.extend(a.iter().chain([&b]).map(|v| sign * v));
                self.index.entry(k).or_insert(p);
                p
            }
        };
        (2 * p + usize::from(sign < 0.0)) as u32
    }
}

impl EmpcTables {
    /// The arrays of `law` (regions in order), located by `tree`, with
    /// the fallback `u = -k_f' x` (`fallback` = `k_f`); `mirror` as
    /// [`EmpcTables::mirror`].
    /// Region `i`'s rows are stored in the order `row_order[i]`.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn new(
        law: &Pwa,
        row_order: &[Vec<usize>],
        tree: &Tree,
        fallback: &[f64],
        u_max: f64,
        mirror: Option<usize>,
        merge: MergeReport,
        report: TreeReport,
    ) -> Self {
        let n = fallback.len();
        let mut pool = Pool::default();
        let (mut starts, mut rows, mut gains, mut affine) =
            (vec![0u32], Vec::new(), Vec::new(), Vec::new());
        for (p, order) in law.pieces.iter().zip(row_order) {
            let poly = &p.polytope;
            for &r in order {
                let a: Vec<f64> = poly.a().row(r).iter().copied().collect();
                rows.push(pool.reference(&a, poly.b()[r]));
            }
            starts.push(rows.len() as u32);
            gains.extend(p.gain.iter());
            affine.push(p.offset);
        }
        let count = tree.nodes.len();
        let code = |c: Child| match c {
            Child::Node(i) => i as u32,
            Child::Leaf(l) => (count + l) as u32,
        };
        let (mut nodes, mut children) = (Vec::new(), Vec::new());
        for node in &tree.nodes {
            nodes.push(pool.reference(&node.a, node.b));
            children.extend([code(node.left), code(node.right)]);
        }
        let mut leaf_starts = vec![0u32];
        let mut leaf_regions = Vec::new();
        for (leaf, checks) in tree.leaves.iter().zip(&tree.checks) {
            leaf_regions.extend(leaf.iter().map(|&i| i as u32));
            // A law leaf's facet checks follow its region (none: outside).
            if tree.kind == Leaves::Law && !leaf.is_empty() {
                leaf_regions.extend(checks.iter().map(|(a, b)| pool.reference(a, *b)));
            }
            leaf_starts.push(leaf_regions.len() as u32);
        }
        let fallback = [fallback, &[0.0]].concat();
        let planes = pool.planes;
        let hot_rows = written_out(&planes, n, &rows[..starts[report.hot] as usize]);
        let laws = tree.kind == Leaves::Law;
        Self {
            n,
            u_max,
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
            sources: law.pieces.iter().map(|p| p.sources.clone()).collect(),
            laws,
            mirror,
            merge,
            tree: report,
            settings: OnlineSettings::default(),
        }
    }

    /// Regions stored (those of the half when mirrored).
    pub fn regions(&self) -> usize {
        self.affine.len()
    }

    /// The design's regions (1-based, [`Empc::evaluate`]'s numbering) whose
    /// union is table region `region` (1-based, the tables' numbering, as
    /// [`EmpcTables::evaluate`] reports it); empty for [`super::OUTSIDE`] or
    /// past the last. A mirrored table reports a state with `x_j < 0` by
    /// the region of `-x`: these regions then hold `-x`, and their mirrors
    /// ([`Empc::mirror`]) hold `x`.
    pub fn design_regions(&self, region: usize) -> Vec<usize> {
        region
            .checked_sub(1)
            .and_then(|i| self.sources.get(i))
            .map_or_else(Vec::new, |s| s.iter().map(|r| r + 1).collect())
    }

    /// Hyperplanes in the pool.
    pub fn hyperplanes(&self) -> usize {
        self.planes.len() / (self.n + 1)
    }

    /// A state inside each path this form's lookup can take to a region
    /// (every hot region, and every candidate of every leaf within its
    /// leaf's cell; see [`mpqp::PathState`]): the paths that bound its work,
    /// which a sample of states can miss.
    pub fn path_states(&self) -> Result<Vec<mpqp::PathState>> {
        Ok(mpqp::path_states(&self.law()?))
    }

    /// The core's law over these arrays (no copy).
    pub fn law(&self) -> Result<PwaLaw<'_, f64>> {
        let regions = Regions {
            n: self.n,
            u_max: self.u_max,
            planes: &self.planes,
            starts: &self.starts,
            rows: Indices::U32(&self.rows),
            hot_rows: &self.hot_rows,
            gains: &self.gains,
            affine: &self.affine,
            fallback: &self.fallback,
            mirror: self.mirror,
        };
        let tree = suspctl_core::Tree {
            nodes: Indices::U32(&self.nodes),
            children: &self.children,
            starts: &self.leaf_starts,
            regions: Indices::U32(&self.leaf_regions),
            laws: self.laws,
            hot: self.tree.hot,
        };
        Ok(PwaLaw::new(regions, tree)?)
    }

    /// `u` (N) and region at state `x`, as the on-line core computes them.
    pub fn evaluate(&self, x: &[f64]) -> Result<Evaluation<f64>> {
        Ok(self.law()?.evaluate(x)?)
    }

    /// The arrays in the core's layout, for export (table kind 3).
    pub fn tables(&self) -> LawTables<'_> {
        LawTables::PiecewiseAffine {
            starts: &self.starts,
            planes: &self.planes,
            rows: &self.rows,
            hot_rows: &self.hot_rows,
            gains: &self.gains,
            affine: &self.affine,
            fallback: &self.fallback,
            nodes: &self.nodes,
            children: &self.children,
            leaf_starts: &self.leaf_starts,
            leaf_regions: &self.leaf_regions,
            hot: self.tree.hot,
            mirror: self.mirror,
            laws: self.laws,
        }
    }
}

/// Row references `rows` written out from the pool `planes` (`n + 1`
/// numbers each), oriented `a' x <= b`, column-major: the core's
/// `Regions::hot_rows` layout.
fn written_out(planes: &[f64], n: usize, rows: &[u32]) -> Vec<f64> {
    (0..=n)
        .flat_map(|j| {
            rows.iter()
                .map(move |&r| planes[(r as usize >> 1) * (n + 1) + j].negated_if(r & 1 == 1))
        })
        .collect()
}

/// How [`Empc::online`] builds the on-line form: the search tree, and the
/// seeded feasible states that pick the regions tried before the walk and
/// order what a lookup tries. Every field has its default in
/// [`OnlineSettings::default`]; [`OnlineSettings::check`] names a bad one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OnlineSettings {
    /// The search tree ([`TreeSettings`]).
    pub tree: TreeSettings,
    /// Seeded feasible states that pick the regions tried first. Default 20,000.
    pub hot_samples: usize,
    /// Seed of those states (not the benchmarks' seeds, so they time other states). Default 0x7ee.
    pub hot_seed: u64,
    /// Share of those states a region must hold to be tried before the
    /// tree walk, in (0, 1]. Default a fiftieth, so at most fifty regions
    /// are. On SIMD targets their rows are checked in lanes, so a region
    /// this likely saves more walks than its rows cost the states that miss
    /// it (the measurement is in `benches/RESULTS.md`).
    pub hot_share: f64,
    /// Seeded feasible states that order each leaf's candidates and each region's rows. Default 100,000.
    pub order_samples: usize,
    /// Seed of those states. Default 0x0de7.
    pub order_seed: u64,
}

impl Default for OnlineSettings {
    fn default() -> Self {
        Self {
            tree: TreeSettings::default(),
            hot_samples: 20_000,
            hot_seed: 0x7ee,
            hot_share: 0.02,
            order_samples: 100_000,
            order_seed: 0x0de7,
        }
    }
}

/// The table knobs a caller gives where a table is made (Python's
/// `online`, `to_bytes`, `export_rust`); `None` keeps the default of
/// [`OnlineSettings::default`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct TableOptions {
    /// [`TreeSettings::copies`]: leaf entries per region (>= 1).
    pub tree_copies: Option<usize>,
    /// [`TreeSettings::leaves`]: candidate lists or one law per leaf.
    pub leaves: Option<Leaves>,
}

impl TableOptions {
    /// The default on-line settings with these knobs applied, or an error
    /// naming `tree_copies` if it is 0.
    pub fn settings(&self) -> Result<OnlineSettings> {
        if self.tree_copies == Some(0) {
            return Err(crate::DesignError::Invalid {
                name: "tree_copies",
                reason: "must be at least 1, got 0".into(),
            });
        }
        let d = OnlineSettings::default();
        Ok(OnlineSettings {
            tree: TreeSettings {
                copies: self.tree_copies.unwrap_or(d.tree.copies),
                leaves: self.leaves.unwrap_or(d.tree.leaves),
                ..d.tree
            },
            ..d
        })
    }
}

impl OnlineSettings {
    /// These settings, or an error naming the first bad field (the tree's
    /// are [`Tree::build`]'s to check).
    pub fn check(&self) -> Result<&Self> {
        let bad = |name: &'static str, reason: &str| {
            Err(crate::DesignError::Invalid {
                name,
                reason: reason.into(),
            })
        };
        if self.hot_samples == 0 {
            return bad("hot_samples", "must be at least 1");
        }
        if self.order_samples == 0 {
            return bad("order_samples", "must be at least 1");
        }
        if !(self.hot_share > 0.0 && self.hot_share <= 1.0) {
            return bad("hot_share", "must be in (0, 1]");
        }
        Ok(self)
    }
}

/// The on-line forms an [`Empc`] has made, by settings: the last
/// [`Forms::KEPT`], so a sweep over settings holds a bounded amount.
#[derive(Debug, Default)]
pub(super) struct Forms(Mutex<Vec<(OnlineSettings, Arc<EmpcTables>)>>);

impl Clone for Forms {
    fn clone(&self) -> Self {
        Self(Mutex::new(self.lock().clone()))
    }
}

impl Forms {
    /// How many forms are kept.
    const KEPT: usize = 4;

    /// The list; a panic in another holder cannot leave it half-written (a push or a remove).
    fn lock(&self) -> std::sync::MutexGuard<'_, Vec<(OnlineSettings, Arc<EmpcTables>)>> {
        self.0
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }
}

impl Empc {
    /// The on-line form: the first-move law merged ([`Empc::merged`]), its
    /// search tree built with `settings`, and the LQR fallback. Made on the
    /// first call with these settings, then kept (the last few).
    pub fn online(&self, settings: &OnlineSettings) -> Result<Arc<EmpcTables>> {
        // Held while building, so two callers with one setting build once.
        let mut forms = self.forms.lock();
        if let Some((_, t)) = forms.iter().find(|(s, _)| s == settings) {
            return Ok(Arc::clone(t));
        }
        let (law, merge) = self.merged()?;
        let t = Arc::new(self.online_of(law, *merge, settings)?);
        if forms.len() == Forms::KEPT {
            forms.remove(0);
        }
        forms.push((*settings, Arc::clone(&t)));
        Ok(t)
    }

    /// The on-line form from this controller's merged law (what
    /// [`Empc::merged`] returned), so a caller that keeps it merges once.
    ///
    /// An odd law (the benchmarks' are) keeps only the regions that meet
    /// one half ([`mpqp::Mpqp::is_odd`], [`Pwa::half`]; B4-N5-T1: 1,475 of 2,703). The stored
    /// regions that hold at least `hot_share` of `hot_samples` seeded
    /// feasible states ([`OnlineSettings`]; the sampler [`mpqp::sample_feasible`],
    /// mirrored into the half) come first, by decreasing
    /// share, and are tried before the walk; the tree covers the rest. Then
    /// `order_samples` states located through the tree order each leaf's
    /// candidates by decreasing share of its states, so a leaf tries its
    /// likeliest candidate first; those states and one per lookup path
    /// ([`EmpcTables::path_states`]) order each region's rows so that a state
    /// the region is tried for in vain fails at an early row (greedily:
    /// each next row rejects most of the states no earlier row rejects).
    /// This shortens the worst step. With the terminal set one region holds
    /// most feasible states, and checking it first is shorter than any walk
    /// to it; without it the shares are flatter, and the mirror adds a
    /// region's share to its mirror's (figures in `benches/RESULTS.md`).
    pub fn online_of(
        &self,
        law: &Pwa,
        merge: MergeReport,
        settings: &OnlineSettings,
    ) -> Result<EmpcTables> {
        settings.check()?;
        // Oddness is the problem's (its data), so it holds for the merged law
        // too; the merged regions meeting the half then give the whole law.
        let (mirror, whole) = (self.condensed.problem.is_odd(), law);
        let (mirror, law) = if mirror {
            let (axis, half) = law.half()?;
            (Some(axis), half)
        } else {
            (None, law.clone())
        };
        let xs = mpqp::sample_feasible(
            &self.condensed.problem,
            settings.hot_samples,
            settings.hot_seed,
        )?;
        let mut hits = vec![0usize; law.pieces.len()];
        for x in &xs {
            let y = if mirror.is_some_and(|j| x[j] < 0.0) {
                -x
            } else {
                x.clone()
            };
            if let Some((i, _)) = law.evaluate(y.as_slice()) {
                hits[i] += 1;
            }
        }
        // By decreasing share (ties: merged order): the hot ones first.
        let mut order: Vec<usize> = (0..law.pieces.len()).collect();
        order.sort_by_key(|&i| std::cmp::Reverse(hits[i]));
        let hot = order
            .iter()
            .take_while(|&&i| hits[i] > 0 && hits[i] as f64 >= settings.hot_share * xs.len() as f64)
            .count();
        let law = Pwa {
            pieces: order.iter().map(|&i| law.pieces[i].clone()).collect(),
        };
        let (tree, report) = match settings.tree.leaves {
            Leaves::Candidates => Tree::build_after(&law, hot, &settings.tree)?,
            // The feasible set from the whole law: the half's regions need not tile a convex set.
            Leaves::Law => Tree::build_laws(
                &law,
                hot,
                &law.laws(super::MERGE_TOL * self.u_max, &self.settings.state_box),
                &Domain {
                    facets: whole.domain(),
                    half: mirror,
                    clip: Some(self.u_max),
                },
                &settings.tree,
            )?,
        };
        let ys: Vec<DVector<f64>> = mpqp::sample_feasible(
            &self.condensed.problem,
            settings.order_samples,
            settings.order_seed,
        )?
        .into_iter()
        .map(|x| {
            if mirror.is_some_and(|j| x[j] < 0.0) {
                -x
            } else {
                x
            }
        })
        .collect();
        let tree = likeliest_first(&law, tree, &ys);
        // One state per lookup path joins them, so the rows of a rare
        // leaf's candidates are ordered too (the paths do not depend on the order).
        let given: Vec<Vec<usize>> = law
            .pieces
            .iter()
            .map(|p| (0..p.polytope.rows()).collect())
            .collect();
        let paths = EmpcTables::new(
            &law,
            &given,
            &tree,
            self.fallback.as_slice(),
            self.u_max,
            mirror,
            merge,
            report,
        )
        .path_states()?;
        let ys: Vec<DVector<f64>> = ys
            .into_iter()
            .chain(paths.into_iter().map(|p| DVector::from_vec(p.x)))
            .collect();
        let row_order = rejecting_first(&law, &tree, &ys);
        Ok(EmpcTables {
            settings: *settings,
            ..EmpcTables::new(
                &law,
                &row_order,
                &tree,
                self.fallback.as_slice(),
                self.u_max,
                mirror,
                merge,
                report,
            )
        })
    }
}

/// `tree` with each leaf's candidates ordered by decreasing share of the
/// states `ys` (in the stored half) it locates there (no share: the wider
/// first), so a leaf tries its likeliest candidate first. Ties keep the
/// order given.
fn likeliest_first(law: &Pwa, mut tree: Tree, ys: &[DVector<f64>]) -> Tree {
    let mut hits: Vec<Vec<usize>> = tree.leaves.iter().map(|l| vec![0; l.len()]).collect();
    for y in ys.iter().map(|y| y.as_slice()) {
        // A state past the hot regions counts for the leaf candidate holding it.
        if let Some(i) = tree.locate(law, y).filter(|&i| i >= tree.hot) {
            let leaf = tree.leaf(y);
            if let Some(k) = tree.leaves[leaf].iter().position(|&j| j == i) {
                hits[leaf][k] += 1;
            }
        }
    }
    for (leaf, count) in tree.leaves.iter_mut().zip(&hits) {
        // Candidates no state hit: the wider first (their Chebyshev radius).
        let mut by: Vec<(usize, usize)> = count.iter().copied().zip(leaf.iter().copied()).collect();
        by.sort_by(|&(c, i), &(d, j)| {
            d.cmp(&c)
                .then(law.pieces[j].radius.total_cmp(&law.pieces[i].radius))
        });
        *leaf = by.into_iter().map(|(_, i)| i).collect();
    }
    tree
}

/// Each region's row order for the lookup of `ys` through `tree`: over the
/// states the lookup tries the region for in vain (hot regions included),
/// [`first_rejecting`], so a wrong candidate fails at its first rows.
fn rejecting_first(law: &Pwa, tree: &Tree, ys: &[DVector<f64>]) -> Vec<Vec<usize>> {
    // Per region, the rows each state tried there in vain violates.
    let mut vain: Vec<Vec<Vec<usize>>> = vec![Vec::new(); law.pieces.len()];
    for y in ys.iter().map(|y| y.as_slice()) {
        // What the lookup tries: the hot regions, then the leaf's candidates
        // (a law leaf checks no region).
        let leaf: &[usize] = if tree.kind == Leaves::Candidates {
            &tree.leaves[tree.leaf(y)]
        } else {
            &[]
        };
        for i in (0..tree.hot).chain(leaf.iter().copied()) {
            let rows: Vec<usize> = law.pieces[i].polytope.violated(y).collect();
            if rows.is_empty() {
                break;
            }
            vain[i].push(rows);
        }
    }
    vain.iter()
        .zip(&law.pieces)
        .map(|(states, p)| first_rejecting(states, p.polytope.rows()))
        .collect()
}

/// An order of `rows` rows in which each of `states` (the rows it
/// violates) is rejected early: greedily, the row rejecting most of the
/// states no earlier row rejects (ties: the lower row), then the rest in
/// order. Counting every violation alike instead puts two rows first that
/// reject the same states and leaves the others to late rows.
fn first_rejecting(states: &[Vec<usize>], rows: usize) -> Vec<usize> {
    let mut left: Vec<&Vec<usize>> = states.iter().collect();
    let (mut order, mut used) = (Vec::with_capacity(rows), vec![false; rows]);
    let mut count = vec![0usize; rows];
    while !left.is_empty() {
        count.iter_mut().for_each(|c| *c = 0);
        left.iter()
            .for_each(|s| s.iter().for_each(|&r| count[r] += 1));
        let Some(best) = (0..rows)
            .filter(|&r| !used[r])
            .max_by_key(|&r| (count[r], std::cmp::Reverse(r)))
        else {
            break;
        };
        if count[best] == 0 {
            break;
        }
        used[best] = true;
        order.push(best);
        left.retain(|s| !s.contains(&best));
    }
    order.extend((0..rows).filter(|&r| !used[r]));
    order
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Polytope;
    use crate::mpqp::Piece;
    use nalgebra::dvector;

    fn cell(lo: [f64; 2], hi: [f64; 2]) -> Piece {
        let polytope = Polytope::from_box(&lo, &hi).unwrap();
        let centre = DVector::from_iterator(2, lo.iter().zip(&hi).map(|(l, h)| (l + h) / 2.0));
        Piece {
            polytope,
            gain: dvector![0.0, 0.0],
            offset: 0.0,
            centre,
            radius: 0.5,
            sources: Vec::new(),
        }
    }

    #[test]
    fn the_likeliest_candidate_comes_first_and_its_rejecting_row_first() {
        // Hot C = [3, 4] x [0, 1]; one leaf lists A = [0, 1] x [0, 1], then
        // B = [1, 3] x [0, 1]. B holds 10 states, A 3, C 1.
        let law = Pwa {
            pieces: vec![
                cell([3.0, 0.0], [4.0, 1.0]),
                cell([0.0, 0.0], [1.0, 1.0]),
                cell([1.0, 0.0], [3.0, 1.0]),
            ],
        };
        let tree = Tree {
            nodes: Vec::new(),
            leaves: vec![vec![1, 2]],
            checks: vec![Vec::new()],
            kind: Leaves::Candidates,
            hot: 1,
        };
        let at = |x: f64, k: usize| std::iter::repeat_n(dvector![x, 0.5], k);
        let ys: Vec<DVector<f64>> = at(3.5, 1).chain(at(0.5, 3)).chain(at(2.0, 10)).collect();
        let tree = likeliest_first(&law, tree, &ys);
        let rows = rejecting_first(&law, &tree, &ys);
        // The leaf lists B first.
        assert_eq!(tree.leaves, vec![vec![2, 1]]);
        // A's and B's states are tried at C first and fail at its row
        // -x <= -3 (box row 1); A's then at B, failing at -x <= -1. Those
        // rows now come first; no state fails at A.
        assert_eq!(
            rows,
            vec![vec![1, 0, 2, 3], vec![0, 1, 2, 3], vec![1, 0, 2, 3]]
        );
    }

    #[test]
    fn each_next_row_rejects_most_of_the_states_not_yet_rejected() {
        // Rows 0 and 1 each reject the same two states, row 2 two others,
        // row 3 a fifth: 0 first (ties: the lower row), then 2 and 3, which
        // reject what 0 leaves; 1 adds nothing and comes last. Counting
        // every violation alike would give 0, 1, 2, 3.
        let states = vec![vec![0, 1], vec![0, 1], vec![2], vec![2], vec![3]];
        assert_eq!(first_rejecting(&states, 4), vec![0, 2, 3, 1]);
        // No state: the given order.
        assert_eq!(first_rejecting(&[], 3), vec![0, 1, 2]);
    }
}
