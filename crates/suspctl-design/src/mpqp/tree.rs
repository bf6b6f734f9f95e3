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
//! scored by the regions' bounding boxes (`max(left + both, right + both)`,
//! the size of the larger child), and the best one splits the node exactly:
//! a region goes to a side when its intersection with the cell and that
//! half space holds a ball of radius above 1e-9 (one small LP), or without
//! an LP when its box lies on one side. A node whose best split leaves both
//! sides as large as itself, or at [`TreeSettings::max_depth`], is a leaf.
//!
//! The first `hot` regions may be tried in order before the walk
//! ([`Tree::build_after`]); the tree then covers only the others. When most
//! states fall in a few regions (explicit MPC: one region holds 73 % of the
//! feasible states of B4-N5-T1), checking those few first is shorter than
//! any walk to them (a node costs about ten facet rows).

use super::lp::{dot, Rows};
use super::pwa::Pwa;
use super::region::{bounding_box, chebyshev};
use crate::{DesignError, Result};
use std::collections::VecDeque;

/// Radius (units of x) of the ball a region must hold inside a cell to be
/// listed there; the same as the mpQP's default region radius.
const RADIUS_TOL: f64 = 1e-9;

/// Settings of [`Tree::build`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TreeSettings {
    /// Deepest node (a node there becomes a leaf). Default 64.
    pub max_depth: usize,
    /// Regions whose facets are tried as hyperplanes at each node. Default 24.
    pub sampled: usize,
}

impl Default for TreeSettings {
    fn default() -> Self {
        Self { max_depth: 64, sampled: 24 }
    }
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
    /// Candidate regions per leaf (indices into the law's pieces), increasing.
    pub leaves: Vec<Vec<usize>>,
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
    /// regions and of the largest leaf's candidates (with `depth` nodes, a
    /// bound on the lookup's work at any state).
    pub worst_rows: usize,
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
}

/// A node to build: the cell (path rows), its regions, depth, and the slot
/// of its parent that will point at it.
struct Work {
    cell: Vec<(Vec<f64>, f64)>,
    set: Vec<usize>,
    depth: usize,
    slot: Option<(usize, bool)>,
}

impl Tree {
    /// Builds the tree of `law` (see the module note).
    pub fn build(law: &Pwa, settings: &TreeSettings) -> Result<(Tree, TreeReport)> {
        Self::build_after(law, 0, settings)
    }

    /// Builds the tree of `law` over its regions from `hot` on; regions
    /// `0..hot` are tried in order before the walk.
    pub fn build_after(law: &Pwa, hot: usize, settings: &TreeSettings) -> Result<(Tree, TreeReport)> {
        let start = std::time::Instant::now();
        if law.pieces.is_empty() {
            return Err(DesignError::Invalid { name: "law", reason: "has no regions".into() });
        }
        if hot > law.pieces.len() {
            return Err(DesignError::Invalid { name: "hot", reason: format!("{hot} regions tried first, the law has {}", law.pieces.len()) });
        }
        if settings.sampled == 0 {
            return Err(DesignError::Invalid { name: "sampled", reason: "must be at least 1".into() });
        }
        let regions: Vec<Region> = law.pieces.iter().enumerate().map(|(i, p)| region(i, p)).collect::<Result<_>>()?;
        let mut tree = Tree { nodes: Vec::new(), leaves: Vec::new(), hot };
        let mut depth = 0;
        let mut queue = VecDeque::from([Work { cell: Vec::new(), set: (hot..regions.len()).collect(), depth: 0, slot: None }]);
        while let Some(w) = queue.pop_front() {
            depth = depth.max(w.depth);
            let split = if w.set.len() > 1 && w.depth < settings.max_depth { best_split(&regions, &w, settings) } else { None };
            let child = match split {
                None => {
                    tree.leaves.push(w.set);
                    Child::Leaf(tree.leaves.len() - 1)
                }
                Some((a, b, left, right)) => {
                    let id = tree.nodes.len();
                    tree.nodes.push(Node { a: a.clone(), b, left: Child::Leaf(usize::MAX), right: Child::Leaf(usize::MAX) });
                    let neg: Vec<f64> = a.iter().map(|v| -v).collect();
                    for (set, row, is_left) in [(left, (a, b), true), (right, (neg, -b), false)] {
                        let mut cell = w.cell.clone();
                        cell.push(row);
                        queue.push_back(Work { cell, set, depth: w.depth + 1, slot: Some((id, is_left)) });
                    }
                    Child::Node(id)
                }
            };
            if let Some((parent, is_left)) = w.slot {
                let node = &mut tree.nodes[parent];
                *(if is_left { &mut node.left } else { &mut node.right }) = child;
            }
        }
        let entries = tree.leaves.iter().map(Vec::len).sum();
        let max_leaf = tree.leaves.iter().map(Vec::len).max().unwrap_or(0);
        let rows = |i: usize| law.pieces[i].polytope.rows();
        let worst_rows = (0..hot).map(rows).sum::<usize>() + tree.leaves.iter().map(|l| l.iter().map(|&i| rows(i)).sum::<usize>()).max().unwrap_or(0);
        let report = TreeReport { nodes: tree.nodes.len(), leaves: tree.leaves.len(), depth, max_leaf, entries, hot, worst_rows, seconds: start.elapsed().as_secs_f64() };
        Ok((tree, report))
    }

    /// The leaf of `x`.
    pub fn leaf(&self, x: &[f64]) -> usize {
        let mut at = if self.nodes.is_empty() { Child::Leaf(0) } else { Child::Node(0) };
        loop {
            match at {
                Child::Leaf(l) => return l,
                Child::Node(i) => {
                    let node = &self.nodes[i];
                    at = if dot(&node.a, x) <= node.b { node.left } else { node.right };
                }
            }
        }
    }

    /// The first of the hot regions, else of `x`'s leaf's candidates, whose
    /// region holds `x` (every row `a' x <= b`, no tolerance, as the core
    /// checks it), or `None`.
    pub fn locate(&self, law: &Pwa, x: &[f64]) -> Option<usize> {
        let holds = |i: &usize| {
            let p = &law.pieces[*i].polytope;
            (0..p.rows()).all(|r| p.a().row(r).iter().zip(x).map(|(a, v)| a * v).sum::<f64>() <= p.b()[r])
        };
        (0..self.hot).find(holds).or_else(|| self.leaves[self.leaf(x)].iter().copied().find(holds))
    }
}

fn region(i: usize, p: &super::pwa::Piece) -> Result<Region> {
    let n = p.polytope.dim();
    let (mut rows, mut rhs) = (Rows::new(n), Vec::new());
    rows.append(&p.polytope, &mut rhs);
    let centre: Vec<f64> = p.centre.iter().copied().collect();
    let all: Vec<usize> = (0..rhs.len()).collect();
    let (lo, hi) = bounding_box(&rows, &rhs, &all, &centre).ok_or_else(|| DesignError::Invalid { name: "law", reason: format!("region {i} is unbounded") })?;
    Ok(Region { rows, rhs, centre, lo, hi })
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
    let mut rows = Rows { cols: r.rows.cols, data: Vec::with_capacity(r.rows.data.len() + (cell.len() + 1) * a.len()) };
    rows.data.extend_from_slice(&r.rows.data);
    let mut g = Vec::with_capacity(r.rhs.len() + cell.len() + 1);
    g.extend_from_slice(&r.rhs);
    for (row, rhs) in cell {
        rows.push(row);
        g.push(*rhs);
    }
    rows.push(a);
    g.push(b);
    let last = g.len() - 1;
    let left = chebyshev(&rows, &g, &r.centre, 1.0).is_some_and(|(_, rad)| rad > RADIUS_TOL);
    rows.data[last * a.len()..].iter_mut().for_each(|v| *v = -*v);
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

/// Hyperplanes scored by bounding boxes whose exact split is then tried.
const EXACT: usize = 6;

/// The best hyperplane of the node and its two sides, or `None` for a leaf.
#[allow(clippy::type_complexity)]
fn best_split(regions: &[Region], w: &Work, settings: &TreeSettings) -> Option<(Vec<f64>, f64, Vec<usize>, Vec<usize>)> {
    let s = &w.set;
    let k = settings.sampled.min(s.len());
    // Box scores of the sampled regions' facets: the larger child, then the straddlers.
    let mut scored: Vec<((usize, usize), usize, usize)> = Vec::new();
    for t in 0..k {
        let ri = s[t * s.len() / k];
        let r = &regions[ri];
        for f in 0..r.rhs.len() {
            let (a, b) = (r.rows.row(f), r.rhs[f]);
            // The cell's own walls split nothing inside it.
            if w.cell.iter().any(|(c, g)| (g.abs() - b.abs()).abs() <= 1e-9 && c.iter().zip(a).all(|(p, q)| (p.abs() - q.abs()).abs() <= 1e-9)) {
                continue;
            }
            let (mut left, mut right, mut both) = (0, 0, 0);
            for &i in s {
                let (lo, hi) = box_range(&regions[i], a);
                if hi <= b {
                    left += 1;
                } else if lo > b {
                    right += 1;
                } else {
                    both += 1;
                }
            }
            scored.push((((left + both).max(right + both), both), ri, f));
        }
    }
    scored.sort();
    scored.dedup_by(|x, y| {
        let (a, b) = (regions[x.1].rows.row(x.2), regions[y.1].rows.row(y.2));
        (regions[x.1].rhs[x.2] - regions[y.1].rhs[y.2]).abs() <= 1e-12 && a.iter().zip(b).all(|(p, q)| (p - q).abs() <= 1e-12)
    });
    // The exact split of the best few: the smaller larger side, then fewer copies.
    let mut best: Option<((usize, usize), Vec<f64>, f64, Vec<usize>, Vec<usize>)> = None;
    for &(_, ri, f) in scored.iter().take(EXACT) {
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
        let score = (left.len() + right.len(), left.len().max(right.len()));
        if !left.is_empty() && !right.is_empty() && best.as_ref().is_none_or(|x| score < x.0) {
            best = Some((score, a, b, left, right));
        }
    }
    let (_, a, b, left, right) = best?;
    // A split must shrink the larger side, else the node stays a leaf.
    (left.len().min(right.len()) < s.len()).then_some((a, b, left, right))
}

