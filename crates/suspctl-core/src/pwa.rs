//! Explicit MPC on-line: a piecewise-affine law `u = c_i - k_i' x` on
//! polytopes, located by a binary search tree (Tøndel, Johansen & Bemporad
//! 2003) built offline by `suspctl-design`.

use crate::law::{check_state, dot, finish_outside, Evaluation, PolytopeLaw, Status};
use crate::{Error, Input, Real};

/// The search tree of a [`PwaLaw`]: `nodes` internal nodes, each a
/// hyperplane `a' x <= b` (left) and two children; `leaves` candidate lists;
/// and `hot` regions tried before the walk.
///
/// Child `c` of a node is node `c` when `c < nodes` (and then above the
/// node's own index, so the walk ends within `nodes` steps), else leaf
/// `c - nodes`. With no nodes, the root is leaf 0.
#[derive(Debug, Clone, Copy)]
pub struct Tree<'a, T> {
    /// Hyperplane normals, `nodes x n`, row-major.
    pub planes: &'a [T],
    /// Hyperplane offsets, `nodes`.
    pub offsets: &'a [T],
    /// Children `(left, right)` per node, `2 nodes`.
    pub children: &'a [u32],
    /// Leaf `j` lists `regions[starts[j]..starts[j+1]]`, `leaves + 1` entries.
    pub starts: &'a [u32],
    /// Candidate regions (0-based) of all leaves.
    pub regions: &'a [u32],
    /// Regions `0..hot` are tried in order before the walk (the design puts
    /// the ones most states fall in first, so most lookups end there).
    pub hot: usize,
}

/// Explicit MPC law: regions `H_i x <= h_i` (as [`PolytopeLaw`], whose
/// gains are the `k_i`), offsets `c_i`, a search tree, and a fallback
/// `(k_f, c_f)` for states outside every region (the design's LQR law).
///
/// On-line: the first of regions `0..hot` holding `x`, else the leaf of
/// `x` and the first of its candidates holding `x`; `u = c_i - k_i' x`.
/// Outside: `u = c_f - k_f' x` saturated at `u_max`, region
/// [`crate::OUTSIDE`], [`Status::Outside`]. The cost is at most
/// `hot` regions, the tree's depth and one leaf's candidates, fixed by the table.
#[derive(Debug, Clone, Copy)]
pub struct PwaLaw<'a, T> {
    regions: PolytopeLaw<'a, T>,
    affine: &'a [T],
    fallback: &'a [T],
    tree: Tree<'a, T>,
}

impl<'a, T: Real> PwaLaw<'a, T> {
    /// The law over `regions` with offsets `affine` (N, one per region),
    /// `fallback` = `[k_f (n entries), c_f]` and `tree`; every index of the
    /// tree is checked (in range, children after parents, leaves in order).
    pub fn new(regions: PolytopeLaw<'a, T>, affine: &'a [T], fallback: &'a [T], tree: Tree<'a, T>) -> Result<Self, Error> {
        let (n, m) = (regions.order(), regions.regions());
        if affine.len() != m || affine.iter().any(|v| !v.is_finite()) {
            return Err(Error::Length(Input::AffineOffsets));
        }
        if fallback.len() != n + 1 || fallback.iter().any(|v| !v.is_finite()) {
            return Err(Error::Length(Input::Fallback));
        }
        let nodes = tree.offsets.len();
        let leaves = tree.starts.len().checked_sub(1).ok_or(Error::Inconsistent(Input::Tree))?;
        if leaves == 0 || tree.planes.len() != nodes * n || tree.children.len() != 2 * nodes {
            return Err(Error::Inconsistent(Input::Tree));
        }
        if tree.planes.iter().chain(tree.offsets).any(|v| !v.is_finite()) {
            return Err(Error::NonFinite(Input::Tree));
        }
        for (i, c) in tree.children.iter().enumerate() {
            let c = *c as usize;
            // A node child must come after its parent (no cycles); a leaf child must exist.
            if c < nodes && c <= i / 2 || c >= nodes + leaves {
                return Err(Error::Inconsistent(Input::Tree));
            }
        }
        if tree.starts[0] != 0 || tree.starts.windows(2).any(|w| w[1] < w[0]) || tree.starts[leaves] as usize != tree.regions.len() {
            return Err(Error::Inconsistent(Input::Tree));
        }
        if tree.regions.iter().any(|&r| r as usize >= m) || tree.hot > m {
            return Err(Error::Inconsistent(Input::Tree));
        }
        Ok(Self { regions, affine, fallback, tree })
    }

    /// Number of regions.
    pub fn regions(&self) -> usize {
        self.regions.regions()
    }

    /// State dimension `n`.
    pub fn order(&self) -> usize {
        self.regions.order()
    }

    /// The regions and gains (the sequential search's reference:
    /// the first region `i` with `polytopes().contains(i, x)`).
    pub fn polytopes(&self) -> &PolytopeLaw<'a, T> {
        &self.regions
    }

    /// The search tree.
    pub fn tree(&self) -> &Tree<'a, T> {
        &self.tree
    }

    /// The leaf holding `x` (the walk down the tree).
    #[inline]
    pub fn leaf(&self, x: &[T]) -> usize {
        let n = self.order();
        let nodes = self.tree.offsets.len();
        if nodes == 0 {
            return 0;
        }
        let mut i = 0;
        loop {
            let below = dot(&self.tree.planes[i * n..(i + 1) * n], x) <= self.tree.offsets[i];
            let c = self.tree.children[2 * i + usize::from(!below)] as usize;
            if c >= nodes {
                return c - nodes;
            }
            i = c;
        }
    }

    /// The force and region for state `x` (length `n`, finite).
    #[inline]
    pub fn evaluate(&self, x: &[T]) -> Result<Evaluation<T>, Error> {
        let n = self.order();
        check_state(x, n)?;
        // The hot regions, then the leaf's candidates.
        let hit = (0..self.tree.hot).find(|&r| self.regions.contains(r, x)).or_else(|| {
            let leaf = self.leaf(x);
            let (lo, hi) = (self.tree.starts[leaf] as usize, self.tree.starts[leaf + 1] as usize);
            self.tree.regions[lo..hi].iter().map(|&r| r as usize).find(|&r| self.regions.contains(r, x))
        });
        Ok(self.finish(hit, x))
    }

    /// The same as [`PwaLaw::evaluate`] by sequential search: the first
    /// region holding `x` in index order, no tree (the reference the tree
    /// must agree with; its cost grows with the regions).
    pub fn evaluate_sequential(&self, x: &[T]) -> Result<Evaluation<T>, Error> {
        check_state(x, self.order())?;
        Ok(self.finish((0..self.regions()).find(|&r| self.regions.contains(r, x)), x))
    }

    /// The force and status for region `hit` (0-based) or the fallback.
    #[inline(always)]
    fn finish(&self, hit: Option<usize>, x: &[T]) -> Evaluation<T> {
        let n = self.order();
        match hit {
            Some(r) => Evaluation { u: self.affine[r] - dot(self.regions.gain(r), x), region: r + 1, status: Status::Inside },
            None => finish_outside(self.fallback[n] - dot(&self.fallback[..n], x), self.regions.u_max()),
        }
    }
}
