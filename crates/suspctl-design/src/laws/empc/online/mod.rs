//! The on-line form of an explicit MPC: the merged first-move law, its
//! search tree and the LQR fallback, in the core's arrays (table kind 3).
//! Its `evaluate` runs the core's `PwaLaw` on them, so the design, Python
//! and a firmware compute the same command from the same numbers.
//!
//! The pieces: `settings` holds how the form is built and the forms an
//! [`Empc`](super::Empc) keeps, `build` makes the form from a design, and `order` sorts
//! what a lookup tries so that it stops early.

mod build;
mod order;
mod settings;

pub(super) use settings::Forms;
pub use settings::{OnlineSettings, TableOptions};

use crate::export::LawTables;
use crate::mpqp::{self, Child, Leaves, MergeReport, Pwa, Tree, TreeReport};
use crate::Result;
use std::collections::HashMap;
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

    /// The design's regions (1-based, [`Empc::evaluate`](super::Empc::evaluate)'s numbering) whose
    /// union is table region `region` (1-based, the tables' numbering, as
    /// [`EmpcTables::evaluate`] reports it); empty for [`super::OUTSIDE`] or
    /// past the last. A mirrored table reports a state with `x_j < 0` by
    /// the region of `-x`: these regions then hold `-x`, and their mirrors
    /// ([`Empc::mirror`](super::Empc::mirror)) hold `x`.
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
