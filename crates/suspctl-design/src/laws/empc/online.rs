//! The on-line form of an explicit MPC: the merged first-move law, its
//! search tree and the LQR fallback, in the core's arrays (table kind 3).
//! Its `evaluate` runs the core's `PwaLaw` on them, so the design, Python
//! and a firmware compute the same command from the same numbers.

use super::Empc;
use crate::export::LawTables;
use crate::mpqp::{self, Child, MergeReport, Pwa, Tree, TreeReport, TreeSettings};
use crate::Result;
use suspctl_core::{Evaluation, PolytopeLaw, PwaLaw};

/// The arrays of [`suspctl_core::PwaLaw`] and how they were made.
#[derive(Debug, Clone)]
pub struct EmpcTables {
    n: usize,
    u_max: f64,
    starts: Vec<u32>,
    facets: Vec<f64>,
    offsets: Vec<f64>,
    gains: Vec<f64>,
    affine: Vec<f64>,
    fallback: Vec<f64>,
    planes: Vec<f64>,
    plane_offsets: Vec<f64>,
    children: Vec<u32>,
    leaf_starts: Vec<u32>,
    leaf_regions: Vec<u32>,
    /// Regions before and after merging.
    pub merge: MergeReport,
    /// The search tree's size and depth.
    pub tree: TreeReport,
}

impl EmpcTables {
    /// The arrays of `law` (regions in order), located by `tree`, with
    /// the fallback `u = -k_f' x` (`fallback` = `k_f`).
    pub(super) fn new(law: &Pwa, tree: &Tree, fallback: &[f64], u_max: f64, merge: MergeReport, report: TreeReport) -> Self {
        let n = fallback.len();
        let (mut starts, mut facets, mut offsets, mut gains, mut affine) = (vec![0u32], Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for p in &law.pieces {
            let poly = &p.polytope;
            for r in 0..poly.rows() {
                facets.extend(poly.a().row(r).iter());
                offsets.push(poly.b()[r]);
            }
            starts.push(offsets.len() as u32);
            gains.extend(p.gain.iter());
            affine.push(p.offset);
        }
        let nodes = tree.nodes.len();
        let code = |c: Child| match c {
            Child::Node(i) => i as u32,
            Child::Leaf(l) => (nodes + l) as u32,
        };
        let (mut planes, mut plane_offsets, mut children) = (Vec::new(), Vec::new(), Vec::new());
        for node in &tree.nodes {
            planes.extend(node.a.iter());
            plane_offsets.push(node.b);
            children.extend([code(node.left), code(node.right)]);
        }
        let mut leaf_starts = vec![0u32];
        let mut leaf_regions = Vec::new();
        for leaf in &tree.leaves {
            leaf_regions.extend(leaf.iter().map(|&i| i as u32));
            leaf_starts.push(leaf_regions.len() as u32);
        }
        let fallback = [fallback, &[0.0]].concat();
        Self { n, u_max, starts, facets, offsets, gains, affine, fallback, planes, plane_offsets, children, leaf_starts, leaf_regions, merge, tree: report }
    }

    /// The core's law over these arrays (no copy).
    pub fn law(&self) -> Result<PwaLaw<'_, f64>> {
        let regions = PolytopeLaw::new(self.n, self.u_max, &self.facets, &self.offsets, &self.starts, &self.gains)?;
        let tree = suspctl_core::Tree { planes: &self.planes, offsets: &self.plane_offsets, children: &self.children, starts: &self.leaf_starts, regions: &self.leaf_regions, hot: self.tree.hot };
        Ok(PwaLaw::new(regions, &self.affine, &self.fallback, tree)?)
    }

    /// `u` (N) and region at state `x`, as the on-line core computes them.
    pub fn evaluate(&self, x: &[f64]) -> Result<Evaluation<f64>> {
        Ok(self.law()?.evaluate(x)?)
    }

    /// The arrays in the core's layout, for export (table kind 3).
    pub fn tables(&self) -> LawTables<'_> {
        LawTables::PiecewiseAffine {
            starts: &self.starts,
            facets: &self.facets,
            offsets: &self.offsets,
            gains: &self.gains,
            affine: &self.affine,
            fallback: &self.fallback,
            planes: &self.planes,
            plane_offsets: &self.plane_offsets,
            children: &self.children,
            leaf_starts: &self.leaf_starts,
            leaf_regions: &self.leaf_regions,
            hot: self.tree.hot,
        }
    }
}

/// Seeded feasible states that pick the regions tried first ([`Empc::online_of`]).
pub const HOT_SAMPLES: usize = 20_000;

/// Seed of those states (not the benchmarks' seeds, so they time other states).
pub const HOT_SEED: u64 = 0x7ee;

/// Share of the seeded states a region must hold to be tried before the
/// tree walk: a tenth, so at most ten regions are, and the walk a lookup
/// saves in most states outweighs the rows the others pay.
pub const HOT_SHARE: f64 = 0.1;

impl Empc {
    /// The on-line form: the first-move law merged ([`Empc::merged`]), its
    /// search tree built with `settings`, and the LQR fallback.
    pub fn online(&self, settings: &TreeSettings) -> Result<EmpcTables> {
        let (law, merge) = self.merged()?;
        self.online_of(&law, merge, settings)
    }

    /// The on-line form from this controller's merged law (what
    /// [`Empc::merged`] returned), so a caller that keeps it merges once.
    ///
    /// The regions that hold at least [`HOT_SHARE`] of [`HOT_SAMPLES`]
    /// seeded feasible states (the sampler [`mpqp::sample_feasible`],
    /// [`HOT_SEED`]) come first, by decreasing share, and are tried
    /// before the walk; the tree covers the rest, in merged order. With the
    /// terminal set one region holds most feasible states (B2-N5-T1 64 %,
    /// B4-N5-T1 73 %), and checking it first is shorter than any walk to
    /// it; without it the shares are flatter (B4-N3-T0: two regions of
    /// 11 %; B4-N5-T0: none above 9 %, so none is tried first).
    pub fn online_of(&self, law: &Pwa, merge: MergeReport, settings: &TreeSettings) -> Result<EmpcTables> {
        let xs = mpqp::sample_feasible(&self.condensed.problem, HOT_SAMPLES, HOT_SEED)?;
        let mut hits = vec![0usize; law.pieces.len()];
        for x in &xs {
            if let Some((i, _)) = law.evaluate(x.as_slice()) {
                hits[i] += 1;
            }
        }
        let mut hot: Vec<usize> = (0..law.pieces.len()).filter(|&i| hits[i] > 0 && hits[i] as f64 >= HOT_SHARE * xs.len() as f64).collect();
        hot.sort_by_key(|&i| std::cmp::Reverse(hits[i]));
        let order = hot.iter().copied().chain((0..law.pieces.len()).filter(|i| !hot.contains(i)));
        let law = Pwa { pieces: order.map(|i| law.pieces[i].clone()).collect() };
        let (tree, report) = Tree::build_after(&law, hot.len(), settings)?;
        Ok(EmpcTables::new(&law, &tree, self.fallback.as_slice(), self.u_max, merge, report))
    }
}
