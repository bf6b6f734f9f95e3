//! A binary search tree over the regions of a [`Pwa`] law, for point
//! location in bounded time (Tøndel, Johansen & Bemporad, "Evaluation of
//! piecewise affine control via binary search tree", Automatica 2003).
//!
//! Each node holds a hyperplane `a' x <= b` (left) / `> b` (right), chosen
//! among the facets of the regions that meet the node's cell; each leaf
//! lists the regions whose intersection with its cell has an interior, in
//! increasing index, and the lookup checks them in turn. Nodes are numbered
//! breadth first, so every child has a higher index than its parent (the
//! table loader checks this: no cycles, at most `nodes` steps).
//!
//! Building: at a node, candidate hyperplanes are the facets of up to
//! [`TreeSettings::sampled`] regions of the node spread over it; each is
//! scored by the range of `a' x` over each region's vertices (its bounding
//! box when it has too many row subsets to enumerate): the size of the
//! larger child, counting straddlers on both sides. In that order each is
//! split exactly until twelve shrink the larger side, and of those the one
//! with the smaller larger side (then fewer copies) is taken: a region goes to a side when its
//! intersection with the cell and that half space holds a ball of radius
//! above 1e-9 (one small LP), or without an LP when its box lies on one
//! side. The open node whose candidates have the most facet rows is split
//! first (the worst case first), until the leaves would list more than
//! [`TreeSettings::copies`] entries per region; a node is also a leaf when
//! no hyperplane shrinks its larger side, or at [`TreeSettings::max_depth`].
//! Nodes and leaves are then numbered breadth first.
//!
//! The first `hot` regions may be tried in order before the walk
//! ([`Tree::build_after`]); the tree then covers only the others. When most
//! states fall in a few regions (explicit MPC: one region holds 73 % of the
//! feasible states of B4-N5-T1), checking those few first is shorter than
//! any walk to them (a node costs about ten facet rows).

use super::lp::{dot, maximize, Lp, Rows};
use super::pwa::Pwa;
use super::region::{bounding_box, chebyshev, facets as facets_of};
use crate::{DesignError, Result};
use std::cmp::Reverse;
use std::collections::{BinaryHeap, VecDeque};

/// Radius (units of x) of the ball a region must hold inside a cell to be
/// listed there; the same as the mpQP's default region radius.
const RADIUS_TOL: f64 = 1e-9;

/// Settings of [`Tree::build`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TreeSettings {
    /// Deepest node: a candidate node there becomes a leaf, a law-leaf
    /// build that still meets several laws there fails. Default 128: a tiny
    /// region of another law that its neighbours straddle on every side is
    /// cut out one facet a level, which takes law leaves deep.
    pub max_depth: usize,
    /// Regions whose facets are tried as hyperplanes at each node. Default 24.
    pub sampled: usize,
    /// Leaf entries allowed per region (a region that node hyperplanes cut
    /// is listed in every leaf it meets): the leaf with the most facet rows
    /// is split first, until the next split would pass this; at least 1.
    /// Default 12. More copies buy a shorter worst-case lookup with flash
    /// (the README's benchmark section has figures).
    pub copies: usize,
    /// What a leaf holds. Default [`Leaves::Candidates`] (see
    /// [`Leaves::Law`] for why).
    pub leaves: Leaves,
}

impl Default for TreeSettings {
    fn default() -> Self {
        Self {
            max_depth: 128,
            sampled: 24,
            copies: 12,
            leaves: Leaves::Candidates,
        }
    }
}

/// What a leaf of a [`Tree`] holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Leaves {
    /// The regions meeting its cell, checked in turn (Tøndel et al.);
    /// bounded by [`TreeSettings::copies`].
    Candidates,
    /// One law: the node is split until its cell meets regions of one law
    /// only (or, with [`Domain::clip`], one law and saturated regions it
    /// clamps to), so the lookup checks no region, only the facets of the
    /// feasible set that cut the cell ([`Domain`]; after ParametricDAQP,
    /// Arnström & Axehill). [`TreeSettings::copies`] does not apply. Exact,
    /// but not the default: merged regions of one law are seldom
    /// neighbours, so a leaf of one law is nearly a leaf of one region and
    /// the cuts copy regions many times over (the README has the figures).
    Law,
}

impl Leaves {
    /// The name a caller gives: `"candidates"` or `"law"`.
    pub const fn name(self) -> &'static str {
        match self {
            Leaves::Candidates => "candidates",
            Leaves::Law => "law",
        }
    }

    /// The leaves of that name, or an error naming `leaves` and the choices.
    pub fn from_name(name: &str) -> crate::Result<Self> {
        crate::check::named(
            "leaves",
            &[Leaves::Candidates, Leaves::Law],
            Leaves::name,
            name,
        )
    }
}

/// The set a law's regions tile, for [`Leaves::Law`]: the facets
/// `a' x <= b` (unit `a`) of the feasible set (convex for an mpQP:
/// [`Pwa::domain`]), and `Some(j)` when the tree covers only the half
/// `x_j >= 0` (a mirrored law, [`Pwa::half`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Domain {
    /// The facets, units of x.
    pub facets: Vec<(Vec<f64>, f64)>,
    /// The half `x_j >= 0` the tree covers, if any.
    pub half: Option<usize>,
    /// Clipping (Kvasnica & Fikar 2012) at this force bound `u_max`, units
    /// of u: a leaf may hold the one unsaturated law of its cell when on
    /// every saturated region there (`u = +-u_max`, no gain) that law's
    /// clamp at `+-u_max` equals it, proved by LP; the lookup clamps.
    /// `None`: every leaf holds regions of one law.
    pub clip: Option<f64>,
}

/// Where a branch of a node leads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Child {
    /// An internal node (index into [`Tree::nodes`]).
    Node(usize),
    /// A leaf (index into [`Tree::leaves`]).
    Leaf(usize),
}

/// An internal node: `a' x <= b` goes left, else right.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// Hyperplane normal (unit norm).
    pub a: Vec<f64>,
    /// Hyperplane offset, units of x.
    pub b: f64,
    /// Branch for `a' x <= b`.
    pub left: Child,
    /// Branch for `a' x > b`.
    pub right: Child,
}

/// The tree: node 0 is the root (with no nodes, leaf 0 is).
#[derive(Debug, Clone, PartialEq)]
pub struct Tree {
    /// Internal nodes, breadth first.
    pub nodes: Vec<Node>,
    /// Candidate regions per leaf (indices into the law's pieces); with
    /// [`Leaves::Law`], at most one: a region of the leaf's law (none: the
    /// cell is outside the feasible set).
    pub leaves: Vec<Vec<usize>>,
    /// With [`Leaves::Law`], per leaf the facets of the feasible set that
    /// cut its cell, `a' x <= b`: where they hold, the leaf's law is the
    /// state's. Empty lists for [`Leaves::Candidates`].
    pub checks: Vec<Vec<(Vec<f64>, f64)>>,
    /// What the leaves hold.
    pub kind: Leaves,
    /// Regions `0..hot` are tried in order before the walk; the leaves list
    /// only later ones.
    pub hot: usize,
}

/// What [`Tree::build`] made.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TreeReport {
    /// Internal nodes.
    pub nodes: usize,
    /// Leaves.
    pub leaves: usize,
    /// Longest path from the root to a leaf, in nodes.
    pub depth: usize,
    /// Most candidates in one leaf.
    pub max_leaf: usize,
    /// Candidates in all leaves.
    pub entries: usize,
    /// Regions tried before the walk.
    pub hot: usize,
    /// Most facet rows one lookup can evaluate: every row of the hot
    /// regions and of the largest leaf's candidates, or with
    /// [`Leaves::Law`] its feasible-set checks (with `depth` nodes, a
    /// bound on the lookup's work at any state).
    pub worst_rows: usize,
    /// Law leaves whose cell meets regions of several laws that no facet
    /// separates: overlapping regions (a degenerate solution's duplicates,
    /// laws equal to rounding; B4-N5-T1 has one pair, 2e-7 u_max apart),
    /// which take the first region's law. 0 for candidate leaves.
    pub overlaps: usize,
    /// Wall time, s.
    pub seconds: f64,
}

/// A region in dense form with its bounding box.
struct Region {
    rows: Rows,
    rhs: Vec<f64>,
    centre: Vec<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// Vertices, flattened (none when there are too many row subsets).
    vertices: Option<Vec<f64>>,
}

/// A node to build: the cell (path rows), its regions, depth and (law
/// leaves) the feasible set's facets that cut the cell.
struct Work {
    cell: Vec<(Vec<f64>, f64)>,
    set: Vec<usize>,
    depth: usize,
    cuts: Vec<usize>,
}

/// What a work item became: a split (hyperplane, left and right items) or
/// a leaf (candidates, feasible-set facets to check).
enum Made {
    Split(Vec<f64>, f64, usize, usize),
    Leaf(Vec<usize>, Vec<usize>),
}

/// A law-leaf tree's laws and feasible set.
struct Exact<'a> {
    /// The law of each region (equal numbers: one law).
    laws: &'a [usize],
    domain: &'a Domain,
}

impl Exact<'_> {
    /// Distinct laws among the regions `set`.
    fn count(&self, set: &[usize], seen: &mut Vec<usize>) -> usize {
        seen.clear();
        seen.extend(set.iter().map(|&i| self.laws[i]));
        seen.sort_unstable();
        seen.dedup();
        seen.len()
    }
}

/// The tree of `made` (item 0 the root), nodes and leaves numbered breadth
/// first, and its depth.
fn number(mut made: Vec<Option<Made>>, hot: usize, exact: Option<&Exact>) -> (Tree, usize) {
    let kind = if exact.is_some() {
        Leaves::Law
    } else {
        Leaves::Candidates
    };
    let mut tree = Tree {
        nodes: Vec::new(),
        leaves: Vec::new(),
        checks: Vec::new(),
        kind,
        hot,
    };
    let mut depth = 0;
    // (item, parent node and side, depth)
    let mut queue = VecDeque::from([(0, None, 0)]);
    while let Some((k, slot, d)) = queue.pop_front() {
        // Every item is made once (the heap is drained); an item left
        // unmade would be an empty leaf, the fallback.
        let child = match made[k].take().unwrap_or(Made::Leaf(Vec::new(), Vec::new())) {
            Made::Split(a, b, l, r) => {
                let id = tree.nodes.len();
                tree.nodes.push(Node {
                    a,
                    b,
                    left: Child::Leaf(usize::MAX),
                    right: Child::Leaf(usize::MAX),
                });
                queue.extend([(l, Some((id, true)), d + 1), (r, Some((id, false)), d + 1)]);
                Child::Node(id)
            }
            Made::Leaf(set, cuts) => {
                depth = depth.max(d);
                let facets = exact.map_or(&[][..], |e| &e.domain.facets[..]);
                tree.checks
                    .push(cuts.iter().map(|&f| facets[f].clone()).collect());
                tree.leaves.push(set);
                Child::Leaf(tree.leaves.len() - 1)
            }
        };
        if let Some((parent, is_left)) = slot {
            let node: &mut Node = &mut tree.nodes[parent];
            *(if is_left {
                &mut node.left
            } else {
                &mut node.right
            }) = child;
        }
    }
    (tree, depth)
}

impl Tree {
    /// Builds the candidate tree of `law` (see the module note).
    pub fn build(law: &Pwa, settings: &TreeSettings) -> Result<(Tree, TreeReport)> {
        Self::build_after(law, 0, settings)
    }

    /// Builds the candidate tree ([`Leaves::Candidates`]) of `law` over its
    /// regions from `hot` on; regions `0..hot` are tried in order before
    /// the walk. A law-leaf tree needs the laws and the feasible set:
    /// [`Tree::build_laws`].
    pub fn build_after(
        law: &Pwa,
        hot: usize,
        settings: &TreeSettings,
    ) -> Result<(Tree, TreeReport)> {
        if settings.leaves == Leaves::Law {
            return Err(DesignError::Invalid {
                name: "leaves",
                reason: "law leaves need the laws and the feasible set (Tree::build_laws)".into(),
            });
        }
        Self::grow(law, hot, None, settings)
    }

    /// Builds the law-leaf tree ([`Leaves::Law`]) of `law` over its
    /// regions from `hot` on: `laws[i]` numbers region `i`'s law (equal
    /// numbers, one law: [`Pwa::laws`]), and `domain` is the feasible set
    /// the regions tile ([`Pwa::domain`]). A node is split, by the
    /// hyperplane whose larger side meets the fewest laws (then the fewest
    /// in all), until its cell meets one law; each leaf keeps the facets
    /// of `domain` that cut its cell. Exact: at a state of a leaf's cell
    /// where those facets hold, the state lies in a region (not a hot one)
    /// of the leaf's law, up to slivers thinner than 1e-9.
    pub fn build_laws(
        law: &Pwa,
        hot: usize,
        laws: &[usize],
        domain: &Domain,
        settings: &TreeSettings,
    ) -> Result<(Tree, TreeReport)> {
        if laws.len() != law.pieces.len() {
            return Err(DesignError::Invalid {
                name: "laws",
                reason: format!(
                    "{} law numbers for {} regions",
                    laws.len(),
                    law.pieces.len()
                ),
            });
        }
        let n = law.pieces.first().map_or(0, |p| p.gain.len());
        if domain
            .facets
            .iter()
            .any(|(a, b)| a.len() != n || !b.is_finite())
            || domain.half.is_some_and(|j| j >= n)
        {
            return Err(DesignError::Invalid {
                name: "domain",
                reason: format!("needs finite facets of {n} states and a half axis below {n}"),
            });
        }
        Self::grow(
            law,
            hot,
            Some(&Exact { laws, domain }),
            &TreeSettings {
                leaves: Leaves::Law,
                ..*settings
            },
        )
    }

    /// The tree of either kind: candidate leaves without `exact`.
    fn grow(
        law: &Pwa,
        hot: usize,
        exact: Option<&Exact>,
        settings: &TreeSettings,
    ) -> Result<(Tree, TreeReport)> {
        let start = std::time::Instant::now();
        if law.pieces.is_empty() {
            return Err(DesignError::Invalid {
                name: "law",
                reason: "has no regions".into(),
            });
        }
        if hot > law.pieces.len() {
            return Err(DesignError::Invalid {
                name: "hot",
                reason: format!(
                    "{hot} regions tried first, the law has {}",
                    law.pieces.len()
                ),
            });
        }
        if settings.sampled == 0 {
            return Err(DesignError::Invalid {
                name: "sampled",
                reason: "must be at least 1".into(),
            });
        }
        if settings.copies == 0 && exact.is_none() {
            return Err(DesignError::Invalid {
                name: "copies",
                reason: "must be at least 1 (every region is listed once)".into(),
            });
        }
        let regions: Vec<Region> = law
            .pieces
            .iter()
            .enumerate()
            .map(|(i, p)| region(i, p))
            .collect::<Result<_>>()?;
        let rows_of = |set: &[usize]| set.iter().map(|&i| regions[i].rhs.len()).sum::<usize>();
        // Built in order of most rows first (ties: first made); `made[k]` is
        // work item k's outcome, a split naming its children's items.
        let budget = if exact.is_some() {
            usize::MAX
        } else {
            settings.copies.saturating_mul(regions.len() - hot)
        };
        let root: Vec<usize> = (hot..regions.len()).collect();
        let mut entries = root.len();
        // A mirrored law's tree covers x_j >= 0 only: its root cell.
        let n = regions[0].rows.cols;
        let half = exact.and_then(|e| e.domain.half).map(|j| {
            (
                (0..n)
                    .map(|i| if i == j { -1.0 } else { 0.0 })
                    .collect::<Vec<f64>>(),
                0.0,
            )
        });
        let cuts = exact.map_or(Vec::new(), |e| (0..e.domain.facets.len()).collect());
        let mut heap = BinaryHeap::from([(rows_of(&root), Reverse(0))]);
        let mut open = vec![Some(Work {
            cell: half.into_iter().collect(),
            set: root,
            depth: 0,
            cuts,
        })];
        let mut made: Vec<Option<Made>> = vec![None];
        let mut full = false;
        let (mut seen, mut overlaps) = (Vec::new(), 0);
        while let Some((_, Reverse(k))) = heap.pop() {
            let Some(w) = open[k].take() else { continue };
            let more = match exact {
                Some(e) => e.count(&w.set, &mut seen) > 1,
                None => w.set.len() > 1,
            };
            // Clipping: a cell of one unsaturated law and saturated ones it clamps to is a leaf.
            let clip = exact
                .filter(|_| more)
                .and_then(|e| Some((e, e.domain.clip?)))
                .and_then(|(e, u_max)| clipped(law, &regions, &w, e, u_max));
            let more = more && clip.is_none();
            let split = if !full && more && w.depth < settings.max_depth {
                best_split(&regions, &w, settings, exact)
            } else {
                None
            };
            // A law leaf with a long feasible-set check is cut where that shortens it.
            let split = split.or_else(|| {
                exact
                    .filter(|_| !more && w.cuts.len() > CHECKS && w.depth < settings.max_depth)
                    .and_then(|e| check_split(&e.domain.facets, &w, n))
            });
            // Regions no facet separates overlap: a degenerate solution's
            // duplicates, whose laws differ by rounding; the leaf takes the
            // first's, as the sequential rule does where they overlap.
            if more && exact.is_some() && split.is_none() {
                if w.depth >= settings.max_depth {
                    return Err(DesignError::Invalid {
                        name: "max_depth",
                        reason: format!(
                            "a cell at depth {} still meets several laws (max_depth {})",
                            w.depth, settings.max_depth
                        ),
                    });
                }
                overlaps += 1;
            }
            made[k] = Some(match split {
                Some((a, b, left, right))
                    if entries + left.len() + right.len() - w.set.len() <= budget =>
                {
                    entries += left.len() + right.len() - w.set.len();
                    let neg: Vec<f64> = a.iter().map(|v| -v).collect();
                    let (l, r) = (made.len(), made.len() + 1);
                    for (set, row, id) in [(left, (a.clone(), b), l), (right, (neg, -b), r)] {
                        let mut cell = w.cell.clone();
                        cell.push(row);
                        let cuts = exact
                            .map_or(Vec::new(), |e| cutting(&e.domain.facets, &w.cuts, &cell, n));
                        heap.push((rows_of(&set), Reverse(id)));
                        open.push(Some(Work {
                            cell,
                            set,
                            depth: w.depth + 1,
                            cuts,
                        }));
                        made.push(None);
                    }
                    Made::Split(a, b, l, r)
                }
                Some(_) => {
                    // The budget is spent: every node still open becomes a leaf.
                    full = true;
                    Made::Leaf(w.set, w.cuts)
                }
                // A law leaf keeps its first region (of its one law, or the clipped law).
                None if exact.is_some() => Made::Leaf(
                    clip.or_else(|| w.set.iter().copied().min())
                        .into_iter()
                        .collect(),
                    w.cuts,
                ),
                None => Made::Leaf(w.set, w.cuts),
            });
        }
        let (tree, depth) = number(made, hot, exact);
        let entries = tree.leaves.iter().map(Vec::len).sum();
        let max_leaf = tree.leaves.iter().map(Vec::len).max().unwrap_or(0);
        let leaf_rows = |l: usize| {
            if exact.is_some() {
                tree.checks[l].len()
            } else {
                rows_of(&tree.leaves[l])
            }
        };
        let worst_rows = rows_of(&(0..hot).collect::<Vec<_>>())
            + (0..tree.leaves.len()).map(leaf_rows).max().unwrap_or(0);
        let report = TreeReport {
            nodes: tree.nodes.len(),
            leaves: tree.leaves.len(),
            depth,
            max_leaf,
            entries,
            hot,
            worst_rows,
            overlaps,
            seconds: start.elapsed().as_secs_f64(),
        };
        Ok((tree, report))
    }

    /// The leaf of `x`.
    pub fn leaf(&self, x: &[f64]) -> usize {
        let mut at = if self.nodes.is_empty() {
            Child::Leaf(0)
        } else {
            Child::Node(0)
        };
        loop {
            match at {
                Child::Leaf(l) => return l,
                Child::Node(i) => {
                    let node = &self.nodes[i];
                    at = if dot(&node.a, x) <= node.b {
                        node.left
                    } else {
                        node.right
                    };
                }
            }
        }
    }

    /// The first of the hot regions whose region holds `x` (every row
    /// `a' x <= b`, no tolerance, as the core checks it), else of `x`'s
    /// leaf's candidates; for [`Leaves::Law`], else the leaf's region if its
    /// checks hold at `x`; or `None`.
    pub fn locate(&self, law: &Pwa, x: &[f64]) -> Option<usize> {
        let holds = |i: &usize| law.pieces[*i].polytope.violated(x).next().is_none();
        if let Some(i) = (0..self.hot).find(holds) {
            return Some(i);
        }
        let leaf = self.leaf(x);
        match self.kind {
            Leaves::Candidates => self.leaves[leaf].iter().copied().find(holds),
            Leaves::Law => self.leaves[leaf]
                .first()
                .copied()
                .filter(|_| self.checks[leaf].iter().all(|(a, b)| dot(a, x) <= *b)),
        }
    }
}

/// A state that takes one path of the on-line lookup
/// ([`crate::laws::empc::EmpcTables::path_states`]).
#[derive(Debug, Clone, PartialEq)]
pub struct PathState {
    /// The state, units of the law's state.
    pub x: Vec<f64>,
    /// The leaf the walk reaches (`None`: a hot region, found before the walk).
    pub leaf: Option<usize>,
    /// The region (0-based) the lookup returns: the one holding `x`, or a
    /// law leaf's region (of the law holding at `x`).
    pub region: usize,
    /// Radius of the ball about `x` inside the region (a law leaf: the
    /// feasible set) and the leaf's cell, units of x.
    pub radius: f64,
}

/// A state inside each path the on-line lookup of `law` can take to a
/// region: the Chebyshev centre of every hot
/// region, and of every leaf candidate within its leaf's cell (the cell
/// of the core's tree: the walk's node rows down to the leaf), where the
/// two share a ball of radius above 1e-9 (and, for a mirrored law, in
/// the half `x_j >= 0` it stores); of a law leaf, of its cell within its
/// facet checks. Over these states the lookup takes
/// every walk and, in every leaf, stops at every candidate in turn, the
/// earlier ones failing first: the paths that bound its work, which a
/// sample of states can miss (B4-N5-T1: leaves of up to 45 candidates).
/// In leaf order, hot regions first.
pub(crate) fn path_states(law: &suspctl_core::PwaLaw<'_, f64>) -> Vec<PathState> {
    let (r, t) = (law.parts(), law.tree());
    let n = r.n;
    // Row reference `k` as `a' x <= b` (see `suspctl_core::Regions`).
    let oriented = |k: usize| -> (Vec<f64>, f64) {
        let s = if k & 1 == 1 { -1.0 } else { 1.0 };
        let p = &r.planes[(k >> 1) * (n + 1)..((k >> 1) + 1) * (n + 1)];
        (p[..n].iter().map(|v| s * v).collect(), s * p[n])
    };
    // A mirrored law is looked up at -x where x_j < 0: stay in x_j >= 0.
    let half: Option<(Vec<f64>, f64)> = r.mirror.map(|j| {
        (
            (0..n).map(|i| if i == j { -1.0 } else { 0.0 }).collect(),
            0.0,
        )
    });
    let centre = |region: usize, cell: &[(Vec<f64>, f64)]| -> Option<(Vec<f64>, f64)> {
        let (mut rows, mut g) = (Rows::new(n), Vec::new());
        let refs = r.starts[region] as usize..r.starts[region + 1] as usize;
        for (a, b) in refs
            .map(|k| oriented(r.rows.get(k)))
            .chain(cell.iter().cloned())
            .chain(half.clone())
        {
            rows.push(&a);
            g.push(b);
        }
        chebyshev(&rows, &g, &vec![0.0; n], 1.0).filter(|(_, rad)| *rad > RADIUS_TOL)
    };
    let mut out: Vec<PathState> = (0..t.hot)
        .filter_map(|region| {
            centre(region, &[]).map(|(x, radius)| PathState {
                x,
                leaf: None,
                region,
                radius,
            })
        })
        .collect();
    let count = t.nodes.len();
    // Every node's cell, depth first; a child code `c >= count` is leaf `c - count`.
    let (mut stack, mut leaves) = if count == 0 {
        (Vec::new(), vec![(0, Vec::new())])
    } else {
        (vec![(0usize, Vec::new())], Vec::new())
    };
    while let Some((i, cell)) = stack.pop() {
        let (a, b) = oriented(t.nodes.get(i));
        let right = (a.iter().map(|v| -v).collect::<Vec<f64>>(), -b);
        for (c, row) in [(t.children[2 * i], (a, b)), (t.children[2 * i + 1], right)] {
            let mut cell = cell.clone();
            cell.push(row);
            let c = c as usize;
            if c < count {
                stack.push((c, cell));
            } else {
                leaves.push((c - count, cell));
            }
        }
    }
    leaves.sort_by_key(|(l, _)| *l);
    for (l, mut cell) in leaves {
        let entries = t.starts[l] as usize..t.starts[l + 1] as usize;
        if t.laws {
            // One path: the walk, then every facet check passing.
            let Some(region) = entries.clone().next().map(|e| t.regions.get(e)) else {
                continue;
            };
            cell.extend(entries.skip(1).map(|e| oriented(t.regions.get(e))));
            let (mut rows, mut g) = (Rows::new(n), Vec::new());
            for (a, b) in cell.iter().chain(half.iter()) {
                rows.push(a);
                g.push(*b);
            }
            let ball =
                chebyshev(&rows, &g, &vec![0.0; n], 1.0).filter(|(_, rad)| *rad > RADIUS_TOL);
            out.extend(ball.map(|(x, radius)| PathState {
                x,
                leaf: Some(l),
                region,
                radius,
            }));
            continue;
        }
        for e in entries {
            let region = t.regions.get(e);
            out.extend(centre(region, &cell).map(|(x, radius)| PathState {
                x,
                leaf: Some(l),
                region,
                radius,
            }));
        }
    }
    out
}

/// The facets of `facets` among `of` (a parent cell's, within which they
/// give the feasible set) that `cell`'s part of the feasible set needs:
/// its facets that are not the cell's walls (Clarkson, from a point deep
/// inside). Where they hold in `cell`, so do all the others. With no
/// interior point, all of `of` (checking more is safe).
fn cutting(
    facets: &[(Vec<f64>, f64)],
    of: &[usize],
    cell: &[(Vec<f64>, f64)],
    n: usize,
) -> Vec<usize> {
    let (mut rows, mut g) = (Rows::new(n), Vec::new());
    for (a, b) in cell.iter().chain(of.iter().map(|&f| &facets[f])) {
        rows.push(a);
        g.push(*b);
    }
    let Some((centre, _)) =
        chebyshev(&rows, &g, &vec![0.0; n], 1.0).filter(|(_, r)| *r > RADIUS_TOL)
    else {
        return of.to_vec();
    };
    let mut kept: Vec<usize> = facets_of(&rows, &g, &centre, RADIUS_TOL)
        .into_iter()
        .filter(|&i| i >= cell.len())
        .map(|i| of[i - cell.len()])
        .collect();
    kept.sort_unstable();
    kept.dedup();
    kept
}

fn region(i: usize, p: &super::pwa::Piece) -> Result<Region> {
    let n = p.polytope.dim();
    let (mut rows, mut rhs) = (Rows::new(n), Vec::new());
    rows.append(&p.polytope, &mut rhs);
    let centre: Vec<f64> = p.centre.iter().copied().collect();
    let all: Vec<usize> = (0..rhs.len()).collect();
    let (lo, hi) =
        bounding_box(&rows, &rhs, &all, &centre).ok_or_else(|| DesignError::Invalid {
            name: "law",
            reason: format!("region {i} is unbounded"),
        })?;
    let vertices = vertices_of(&rows, &rhs);
    Ok(Region {
        rows,
        rhs,
        centre,
        lo,
        hi,
        vertices,
    })
}

/// Feasible-set facets a law leaf checks before [`check_split`] tries to
/// cut it: a level of the walk costs about as much as two rows.
const CHECKS: usize = 6;

/// A hyperplane through a law leaf's part of the feasible set that leaves
/// each side fewer of its facets to check, and the leaf's regions for both
/// sides (one law: the cut is for the check alone); `None` unless it
/// shortens the longer side's check by two rows. Tried: the two principal
/// directions of the facets' normals (along a curved stretch of boundary
/// they turn, so the plane parts them) and the axes, through the part's
/// Chebyshev centre.
#[allow(clippy::type_complexity)]
fn check_split(
    facets: &[(Vec<f64>, f64)],
    w: &Work,
    n: usize,
) -> Option<(Vec<f64>, f64, Vec<usize>, Vec<usize>)> {
    let (mut rows, mut g) = (Rows::new(n), Vec::new());
    for (a, b) in w.cell.iter().chain(w.cuts.iter().map(|&f| &facets[f])) {
        rows.push(a);
        g.push(*b);
    }
    let (centre, _) = chebyshev(&rows, &g, &vec![0.0; n], 1.0).filter(|(_, r)| *r > RADIUS_TOL)?;
    let normals = nalgebra::DMatrix::from_fn(w.cuts.len(), n, |i, j| facets[w.cuts[i]].0[j]);
    let mean = normals.row_mean();
    let spread = normals.map_with_location(|_, j, v| v - mean[j]);
    let eig = (spread.transpose() * &spread).symmetric_eigen();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&p, &q| eig.eigenvalues[q].total_cmp(&eig.eigenvalues[p]));
    let directions = order
        .iter()
        .take(2)
        .map(|&k| {
            eig.eigenvectors
                .column(k)
                .iter()
                .copied()
                .collect::<Vec<f64>>()
        })
        .chain((0..n).map(|j| (0..n).map(|i| f64::from(u8::from(i == j))).collect()))
        .chain(w.cuts.iter().enumerate().flat_map(|(p, &f)| {
            w.cuts[p + 1..].iter().filter_map(move |&h| {
                let d: Vec<f64> = facets[f]
                    .0
                    .iter()
                    .zip(&facets[h].0)
                    .map(|(x, y)| x - y)
                    .collect();
                let norm = dot(&d, &d).sqrt();
                (norm > 1e-6).then(|| d.iter().map(|v| v / norm).collect())
            })
        }));
    let mut best: Option<((usize, usize), Vec<f64>, f64)> = None;
    for a in directions {
        let b = dot(&a, &centre);
        let neg: Vec<f64> = a.iter().map(|v| -v).collect();
        let side = |row: (Vec<f64>, f64)| {
            let mut cell = w.cell.clone();
            cell.push(row);
            cutting(facets, &w.cuts, &cell, n).len()
        };
        let (l, r) = (side((a.clone(), b)), side((neg, -b)));
        let score = (l.max(r), l + r);
        if best.as_ref().is_none_or(|x| score < x.0) {
            best = Some((score, a, b));
        }
    }
    let ((longer, _), a, b) = best?;
    (longer + 2 <= w.cuts.len()).then(|| (a, b, w.set.clone(), w.set.clone()))
}

/// Row subsets tried for vertices at most (beyond: boxes score splits).
const SUBSETS: usize = 5_000;

/// The vertices of `rows x <= rhs` (bounded), flattened, by solving every
/// subset of n rows; `None` past [`SUBSETS`] subsets.
fn vertices_of(rows: &Rows, rhs: &[f64]) -> Option<Vec<f64>> {
    let (n, m) = (rows.cols, rhs.len());
    let mut subsets = 1usize;
    for k in 0..n.min(m) {
        subsets = subsets.saturating_mul(m - k) / (k + 1);
    }
    if subsets > SUBSETS || m < n {
        return None;
    }
    let mut out = Vec::new();
    let mut pick: Vec<usize> = (0..n).collect();
    let mut a = vec![0.0; n * (n + 1)];
    loop {
        for (r, &i) in pick.iter().enumerate() {
            a[r * (n + 1)..r * (n + 1) + n].copy_from_slice(rows.row(i));
            a[r * (n + 1) + n] = rhs[i];
        }
        if let Some(x) = solve_square(&mut a, n) {
            if (0..m).all(|i| dot(rows.row(i), &x) <= rhs[i] + 1e-9 * (1.0 + rhs[i].abs())) {
                out.extend_from_slice(&x);
            }
        }
        // The next subset in lexicographic order.
        let Some(t) = (0..n).rev().find(|&t| pick[t] < m - n + t) else {
            break;
        };
        pick[t] += 1;
        for u in t + 1..n {
            pick[u] = pick[u - 1] + 1;
        }
    }
    Some(out)
}

/// Solves the n x (n + 1) augmented system `a` by partial pivoting; `None`
/// when nearly singular.
fn solve_square(a: &mut [f64], n: usize) -> Option<Vec<f64>> {
    let w = n + 1;
    for c in 0..n {
        let p = (c..n).max_by(|&i, &j| a[i * w + c].abs().total_cmp(&a[j * w + c].abs()))?;
        if a[p * w + c].abs() < 1e-10 {
            return None;
        }
        for k in 0..w {
            a.swap(c * w + k, p * w + k);
        }
        for r in c + 1..n {
            let f = a[r * w + c] / a[c * w + c];
            for k in c..w {
                a[r * w + k] -= f * a[c * w + k];
            }
        }
    }
    let mut x = vec![0.0; n];
    for c in (0..n).rev() {
        let s: f64 = (c + 1..n).map(|k| a[c * w + k] * x[k]).sum();
        x[c] = (a[c * w + n] - s) / a[c * w + c];
    }
    Some(x)
}

/// The range of `a' x` over `r`: over its vertices, else its box.
fn span(r: &Region, a: &[f64]) -> (f64, f64) {
    match &r.vertices {
        Some(v) if !v.is_empty() => {
            v.chunks_exact(a.len())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                    let d = dot(a, x);
                    (lo.min(d), hi.max(d))
                })
        }
        _ => box_range(r, a),
    }
}

/// The rows of region `r` then of `cell`, with room for `more` rows.
fn in_cell(r: &Region, cell: &[(Vec<f64>, f64)], more: usize) -> (Rows, Vec<f64>) {
    let n = r.rows.cols;
    let mut rows = Rows {
        cols: n,
        data: Vec::with_capacity(r.rows.data.len() + (cell.len() + more) * n),
    };
    rows.data.extend_from_slice(&r.rows.data);
    let mut g = Vec::with_capacity(r.rhs.len() + cell.len() + more);
    g.extend_from_slice(&r.rhs);
    for (row, rhs) in cell {
        rows.push(row);
        g.push(*rhs);
    }
    (rows, g)
}

/// Which side(s) of `a' x <= b` region `r` meets within `cell`: (left, right).
fn sides(r: &Region, cell: &[(Vec<f64>, f64)], a: &[f64], b: f64) -> (bool, bool) {
    let (lo, hi) = box_range(r, a);
    if hi <= b {
        return (true, false);
    }
    if lo > b {
        return (false, true);
    }
    // Region, cell and the plane in one set of rows; the plane's sign flips for the right side.
    let (mut rows, mut g) = in_cell(r, cell, 1);
    rows.push(a);
    g.push(b);
    let last = g.len() - 1;
    let left = chebyshev(&rows, &g, &r.centre, 1.0).is_some_and(|(_, rad)| rad > RADIUS_TOL);
    rows.data[last * a.len()..]
        .iter_mut()
        .for_each(|v| *v = -*v);
    g[last] = -b;
    let right = chebyshev(&rows, &g, &r.centre, 1.0).is_some_and(|(_, rad)| rad > RADIUS_TOL);
    (left, right)
}

/// The range of `a' x` over the box of `r`.
fn box_range(r: &Region, a: &[f64]) -> (f64, f64) {
    let (mut lo, mut hi) = (0.0, 0.0);
    for ((ai, l), h) in a.iter().zip(&r.lo).zip(&r.hi) {
        lo += (ai * l).min(ai * h);
        hi += (ai * l).max(ai * h);
    }
    (lo, hi)
}

/// Hyperplanes, best vertex score first, whose exact split is compared
/// (those leaving a side empty do not count: a score ignores the cell, so
/// it misleads near the cell's walls). Vertex scores make the extra LPs
/// pay for themselves in smaller trees.
const EXACT: usize = 12;

/// Margin (units of x) within which a vertex counts as on a hyperplane when
/// scoring: a facet's own region lies on its left.
const SPAN_TOL: f64 = 1e-9;

/// Whether `c' x <= g` and `a' x <= b` (unit normals) lie on one plane,
/// either orientation.
fn same_plane(c: &[f64], g: f64, a: &[f64], b: f64) -> bool {
    let near = |s: f64| {
        (g - s * b).abs() <= 1e-9 && c.iter().zip(a).all(|(p, q)| (p - s * q).abs() <= 1e-9)
    };
    near(1.0) || near(-1.0)
}

/// With clipping at `u_max`: the first region of the one unsaturated law
/// among the node's regions, if on every saturated region (`u = +-u_max`,
/// gain and offset within 1e-9 u_max) met in the cell that law's clamp
/// equals it: the LP maximum of `s k' x` over region ∩ cell is at most
/// `s c - u_max` (1e-9 u_max slack) for `u = s u_max`. Else `None`.
fn clipped(law: &Pwa, regions: &[Region], w: &Work, e: &Exact, u_max: f64) -> Option<usize> {
    let tol = 1e-9 * u_max;
    let sign = |i: usize| {
        let p = &law.pieces[i];
        (p.gain.amax() <= tol && (p.offset.abs() - u_max).abs() <= tol).then(|| p.offset.signum())
    };
    let mut free = w.set.iter().copied().filter(|&i| sign(i).is_none());
    let one = e.laws[free.next()?];
    if free.any(|i| e.laws[i] != one) {
        return None;
    }
    let first = w.set.iter().copied().filter(|&i| e.laws[i] == one).min()?;
    let p = &law.pieces[first];
    for i in w.set.iter().copied().filter(|&i| e.laws[i] != one) {
        let s = sign(i)?;
        let (rows, g) = in_cell(&regions[i], &w.cell, 0);
        // A region that only touches the cell adds nothing there.
        let Some((x0, _)) =
            chebyshev(&rows, &g, &regions[i].centre, 1.0).filter(|(_, rad)| *rad > RADIUS_TOL)
        else {
            continue;
        };
        let objective: Vec<f64> = p.gain.iter().map(|k| s * k).collect();
        match maximize(&objective, &rows, &g, None, &x0) {
            Lp::Optimal(_, v) if v <= s * p.offset - u_max + tol => {}
            _ => return None,
        }
    }
    Some(first)
}

/// The best hyperplane of the node and its two sides, or `None` for a leaf.
/// Candidate leaves count regions a side; law leaves (`exact`) count
/// distinct laws, then regions.
#[allow(clippy::type_complexity)]
fn best_split(
    regions: &[Region],
    w: &Work,
    settings: &TreeSettings,
    exact: Option<&Exact>,
) -> Option<(Vec<f64>, f64, Vec<usize>, Vec<usize>)> {
    let s = &w.set;
    let k = settings.sampled.min(s.len());
    let mut seen = Vec::new();
    // A side's size: its regions, or its distinct laws.
    let mut size = |set: &[usize]| exact.map_or(set.len(), |e| e.count(set, &mut seen));
    // Vertex scores of the sampled regions' facets: the larger child, then the straddlers.
    let mut scored: Vec<((usize, usize), usize, usize)> = Vec::new();
    let (mut left, mut right) = (Vec::new(), Vec::new());
    for t in 0..k {
        let ri = s[t * s.len() / k];
        let r = &regions[ri];
        for f in 0..r.rhs.len() {
            let (a, b) = (r.rows.row(f), r.rhs[f]);
            // The cell's own walls split nothing inside it.
            if w.cell.iter().any(|(c, g)| same_plane(c, *g, a, b)) {
                continue;
            }
            let mut both = 0;
            left.clear();
            right.clear();
            for &i in s {
                // Vertices touching the plane (the facet's own region) are on it, not across.
                let (lo, hi) = span(&regions[i], a);
                let (lo, hi) = (lo + SPAN_TOL, hi - SPAN_TOL);
                if hi > b {
                    right.push(i);
                }
                if lo <= b {
                    left.push(i);
                }
                both += usize::from(hi > b && lo <= b);
            }
            scored.push(((size(&left).max(size(&right)), both), ri, f));
        }
    }
    scored.sort();
    scored.dedup_by(|x, y| {
        let (a, b) = (regions[x.1].rows.row(x.2), regions[y.1].rows.row(y.2));
        (regions[x.1].rhs[x.2] - regions[y.1].rhs[y.2]).abs() <= 1e-12
            && a.iter().zip(b).all(|(p, q)| (p - q).abs() <= 1e-12)
    });
    // The exact split of the best few that shrink the larger side: the
    // smaller larger side (depth), then fewer copies (size).
    let mut best: Option<((usize, usize, usize), Vec<f64>, f64, Vec<usize>, Vec<usize>)> = None;
    let mut fallback = None;
    let mut valid = 0;
    for &(_, ri, f) in &scored {
        if valid == EXACT {
            break;
        }
        let (a, b) = (regions[ri].rows.row(f).to_vec(), regions[ri].rhs[f]);
        let (mut left, mut right) = (Vec::new(), Vec::new());
        for &i in s {
            let (l, r) = sides(&regions[i], &w.cell, &a, b);
            if l {
                left.push(i);
            }
            if r {
                right.push(i);
            }
        }
        // A split must shrink the larger side, else it is no help; a law
        // leaf takes one that only shrinks the cell when no other does
        // (regions apart but no facet of either between them: in 3-D and
        // up, two of them may cross every facet of the other).
        let stuck = left.len().max(right.len()) == s.len();
        if left.is_empty()
            || right.is_empty()
            || stuck && (exact.is_none() || valid > 0 || fallback.is_some())
        {
            continue;
        }
        if stuck {
            fallback = Some((a, b, left, right));
            continue;
        }
        let (sl, sr) = (size(&left), size(&right));
        let score = (sl.max(sr), sl + sr, left.len().max(right.len()));
        valid += 1;
        if best.as_ref().is_none_or(|x| score < x.0) {
            best = Some((score, a, b, left, right));
        }
    }
    if best.is_none() && exact.is_some() && overlapping(regions, w, exact) {
        return None;
    }
    best.map(|(_, a, b, left, right)| (a, b, left, right))
        .or(fallback)
}

/// Whether two regions of the node's set with different laws share a ball
/// of radius above 1e-9 in its cell: duplicates no split can part.
fn overlapping(regions: &[Region], w: &Work, exact: Option<&Exact>) -> bool {
    let Some(e) = exact else { return false };
    let s = &w.set;
    (0..s.len()).any(|p| {
        (p + 1..s.len()).any(|q| {
            let (i, j) = (s[p], s[q]);
            if e.laws[i] == e.laws[j] {
                return false;
            }
            let (mut rows, mut g) = (regions[i].rows.clone(), regions[i].rhs.clone());
            for k in 0..regions[j].rhs.len() {
                rows.push(regions[j].rows.row(k));
                g.push(regions[j].rhs[k]);
            }
            for (a, b) in &w.cell {
                rows.push(a);
                g.push(*b);
            }
            chebyshev(&rows, &g, &regions[i].centre, 1.0).is_some_and(|(_, r)| r > RADIUS_TOL)
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Polytope;
    use crate::solver::LpMax;
    use crate::Rng;
    use nalgebra::{DMatrix, DVector};

    #[test]
    fn vertex_ranges_equal_clarabel_lp_maxima_on_random_polytopes() {
        // Random unit rows around the origin (some redundant) and a box: the
        // range of a' x over the enumerated vertices is the LP's optimum.
        let n = 4;
        for seed in 1..=20 {
            let mut r = Rng::new(seed);
            let (mut rows, mut rhs) = (Rows::new(n), Vec::new());
            for _ in 0..8 {
                let a: Vec<f64> = (0..n).map(|_| r.normal()).collect();
                let nrm = dot(&a, &a).sqrt();
                rows.push(&a.iter().map(|v| v / nrm).collect::<Vec<_>>());
                rhs.push(r.range(0.5, 2.0));
            }
            for i in 0..2 * n {
                let mut e = vec![0.0; n];
                e[i / 2] = if i % 2 == 0 { 1.0 } else { -1.0 };
                rows.push(&e);
                rhs.push(1.5);
            }
            let v = vertices_of(&rows, &rhs).expect("few subsets");
            let m = rhs.len();
            let p = Polytope::new(
                DMatrix::from_fn(m, n, |q, c| rows.row(q)[c]),
                DVector::from_column_slice(&rhs),
            )
            .unwrap();
            for _ in 0..10 {
                let a: Vec<f64> = (0..n).map(|_| r.normal()).collect();
                let LpMax::Optimal(hi, _) = p.maximize(&DVector::from_column_slice(&a)).unwrap()
                else {
                    panic!("bounded")
                };
                let top = v
                    .chunks_exact(n)
                    .map(|x| dot(&a, x))
                    .fold(f64::NEG_INFINITY, f64::max);
                assert!(
                    (top - hi).abs() <= 1e-6 * (1.0 + hi.abs()),
                    "seed {seed}: {top} vs {hi}"
                );
            }
        }
    }

    #[test]
    fn the_box_has_its_corners_and_too_many_rows_give_none() {
        let n = 4;
        let (mut rows, mut rhs) = (Rows::new(n), Vec::new());
        for i in 0..2 * n {
            let mut e = vec![0.0; n];
            e[i / 2] = if i % 2 == 0 { 1.0 } else { -1.0 };
            rows.push(&e);
            rhs.push(1.0);
        }
        let v = vertices_of(&rows, &rhs).unwrap();
        assert_eq!(v.len(), 16 * n);
        assert!(v.iter().all(|x| (x.abs() - 1.0).abs() <= 1e-12));
        // C(40, 4) = 91,390 subsets: past SUBSETS, the box scores.
        for k in 0..32 {
            rows.push(&[1.0, 0.0, 0.0, 0.0]);
            rhs.push(2.0 + f64::from(k));
        }
        assert!(vertices_of(&rows, &rhs).is_none());
    }
}
