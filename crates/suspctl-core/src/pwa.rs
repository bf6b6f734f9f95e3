//! Explicit MPC on-line: a piecewise-affine law `u = c_i - k_i' x` on
//! polytopes, located by a binary search tree (Tøndel, Johansen & Bemporad
//! 2003) built offline by `suspctl-design`.
//!
//! The regions and the tree share one pool of hyperplanes: a facet row or
//! a node names a hyperplane and an orientation, so a hyperplane two
//! neighbours share is stored once and both see the same numbers. An odd
//! law (`u(-x) = -u(x)`, as a symmetric MPC gives) stores only the regions
//! that meet `x_j >= 0` for one axis `j`.

use crate::law::{check_state, check_table, check_u_max, dot, finish_outside, Evaluation, Status};
use crate::table::MAX_STATES;
use crate::{Error, Input, Real};

/// Index arrays of a table, all 16 or all 32 bits wide (the writer picks
/// 16 when every index fits).
#[derive(Debug, Clone, Copy)]
pub enum Indices<'a> {
    /// 16-bit indices.
    U16(&'a [u16]),
    /// 32-bit indices.
    U32(&'a [u32]),
}

impl Indices<'_> {
    /// Number of indices.
    pub fn len(&self) -> usize {
        match self {
            Indices::U16(v) => v.len(),
            Indices::U32(v) => v.len(),
        }
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Index `i`.
    pub fn get(&self, i: usize) -> usize {
        match self {
            Indices::U16(v) => v[i].at(),
            Indices::U32(v) => v[i].at(),
        }
    }

    fn all(&self, ok: impl Fn(usize) -> bool) -> bool {
        (0..self.len()).all(|i| ok(self.get(i)))
    }
}

/// `starts[0] = 0`, non-decreasing, ending at `len`: ranges that tile `0..len`.
fn ranges(starts: &[u32], len: usize) -> bool {
    starts.first() == Some(&0)
        && starts.windows(2).all(|w| w[0] <= w[1])
        && starts.last().map(|&e| e as usize) == Some(len)
}

/// Row `i` of a row-major array of rows of length `w`. The widths of the
/// paper's orders (gains 2 and 4, planes 3 and 5) read a whole
/// `[T; w]` chunk: one bounds check per row; `w` is a constant where
/// this is inlined, so the match folds away.
#[inline(always)]
fn row<T>(flat: &[T], i: usize, w: usize) -> &[T] {
    match w {
        2 => &flat.as_chunks::<2>().0[i],
        3 => &flat.as_chunks::<3>().0[i],
        4 => &flat.as_chunks::<4>().0[i],
        5 => &flat.as_chunks::<5>().0[i],
        _ => &flat[i * w..(i + 1) * w],
    }
}

/// Rows of a hot region checked together before the check may stop: two
/// SSE registers of f32.
const HOT_BLOCK: usize = 8;

/// Whether the target is wide: SIMD lanes for [`PwaLaw::holds_hot`]'s
/// blocks, and independent instructions issued together for the walk's two
/// levels at once (x86, AArch64, wasm SIMD). A microcontroller (a
/// Cortex-M4F) has neither, and takes the plain forms.
const WIDE: bool = cfg!(any(
    target_arch = "x86_64",
    target_arch = "x86",
    target_arch = "aarch64",
    target_feature = "simd128"
));

/// One index width, so the lookup is compiled once per width.
trait Index: Copy {
    fn at(self) -> usize;
}

impl Index for u16 {
    #[inline(always)]
    fn at(self) -> usize {
        usize::from(self)
    }
}

impl Index for u32 {
    #[inline(always)]
    fn at(self) -> usize {
        self as usize
    }
}

/// The regions and laws of a [`PwaLaw`], borrowed.
///
/// The pool stores hyperplane `p` as `n + 1` numbers `[a_p, b_p]`
/// (`a_p' x = b_p`, one cache line for n = 4 in f32). A *row reference*
/// `r` names hyperplane `p = r >> 1` and holds at `x` when `a_p' x <= b_p`
/// (`r` even) or `a_p' x >= b_p` (`r` odd).
#[derive(Debug, Clone, Copy)]
pub struct Regions<'a, T> {
    /// State dimension `n`.
    pub n: usize,
    /// Force bound `u_max`, N (the fallback's saturation).
    pub u_max: T,
    /// The pool, `P x (n + 1)`: `[a_p, b_p]` per hyperplane (`a_p` unit-free
    /// per unit of x, `b_p` units of x for unit-norm `a_p`).
    pub planes: &'a [T],
    /// Region `i` (0-based) is the rows `rows[starts[i]..starts[i+1]]`, `m + 1` entries.
    pub starts: &'a [u32],
    /// Row references of all regions.
    pub rows: Indices<'a>,
    /// The rows of regions `0..hot` ([`Tree::hot`]) written out, oriented
    /// `a' x <= b`, column-major: `n + 1` columns (`a_0 .. a_{n-1}`, `b`)
    /// of `R = starts[hot]` numbers each. The same numbers as the pool
    /// (checked), laid out so the regions tried first are checked in SIMD.
    pub hot_rows: &'a [T],
    /// Gains `k_i`, `m x n` (N per state unit).
    pub gains: &'a [T],
    /// Offsets `c_i`, `m` (N).
    pub affine: &'a [T],
    /// Fallback `[k_f (n entries), c_f]` for states outside every region.
    pub fallback: &'a [T],
    /// `Some(j)`: the law is odd, `u(-x) = -u(x)`, and the regions cover
    /// only `x_j >= 0`; a state with `x_j < 0` is looked up at `-x`.
    pub mirror: Option<usize>,
}

/// The search tree of a [`PwaLaw`]: `nodes` internal nodes, each a row
/// reference (the walk goes left where it holds) and two children;
/// `leaves` entry lists; and `hot` regions tried before the walk.
///
/// A leaf's entries are candidate regions, checked in turn; or, with
/// [`Tree::laws`], a region whose law holds in the whole leaf, followed by
/// row references (the feasible set's facets that cut the leaf's cell):
/// where they all hold the state is in the feasible set and the leaf's law
/// is its law, so no region is checked (an empty leaf: outside).
///
/// Child `c` of a node is node `c` when `c < nodes` (and then above the
/// node's own index, so the walk ends within `nodes` steps), else leaf
/// `c - nodes`. With no nodes, the root is leaf 0.
#[derive(Debug, Clone, Copy)]
pub struct Tree<'a> {
    /// A row reference per node (see [`Regions`]), `nodes`.
    pub nodes: Indices<'a>,
    /// Children `(left, right)` per node, `2 nodes`.
    pub children: &'a [u32],
    /// Leaf `j` lists `regions[starts[j]..starts[j+1]]`, `leaves + 1` entries.
    pub starts: &'a [u32],
    /// The entries of all leaves: candidate regions (0-based), or with
    /// `laws` per leaf a region then row references.
    pub regions: Indices<'a>,
    /// Whether each leaf holds one law (see above).
    pub laws: bool,
    /// Regions `0..hot` are tried in order before the walk (the design puts
    /// the ones most states fall in first, so most lookups end there).
    pub hot: usize,
}

/// Explicit MPC law: regions `H_i x <= h_i` over a hyperplane pool with
/// laws `u = c_i - k_i' x`, a search tree, and a fallback `(k_f, c_f)` for
/// states outside every region (the design's LQR law).
///
/// On-line: `y = -x` if the law is mirrored on axis `j` and `x_j < 0`,
/// else `y = x`; the first of regions `0..hot` holding `y`, else the leaf
/// of `y` and the first of its candidates holding `y`; `u = s (c_i - k_i'
/// y)` with `s = -1` for a mirrored state, and the region reported is `i`
/// (1-based) either way; with law leaves, the leaf's region when its
/// facet rows hold at `y`, and `u` clamped at `u_max` (a leaf's law may be
/// clipped: its clamp is the saturated law of the regions it covers). Outside: `u = c_f - k_f' x` saturated at `u_max`,
/// region [`crate::OUTSIDE`], [`Status::Outside`]. The cost is at most
/// `hot` regions, the tree's depth and one leaf's entries, fixed by the table.
#[derive(Debug, Clone, Copy)]
pub struct PwaLaw<'a, T> {
    regions: Regions<'a, T>,
    tree: Tree<'a>,
}

impl<'a, T: Real> PwaLaw<'a, T> {
    /// The law over `regions` and `tree`; the order `n` is at most
    /// [`MAX_STATES`], and every array length and index is
    /// checked (references within the pool, children after parents, leaves
    /// in order and naming real regions, one index width throughout).
    pub fn new(regions: Regions<'a, T>, tree: Tree<'a>) -> Result<Self, Error> {
        let r = &regions;
        let n = r.n;
        check_u_max(r.u_max)?;
        // The lookup holds the state on the stack.
        if n > MAX_STATES {
            return Err(Error::Length(Input::State));
        }
        let m = r
            .starts
            .len()
            .checked_sub(1)
            .filter(|&m| m > 0)
            .ok_or(Error::NoRegions)?;
        let pool = r.planes.len() / (n + 1);
        check_table(r.planes, pool * (n + 1), Input::Hyperplanes)?;
        if !ranges(r.starts, r.rows.len()) {
            return Err(Error::Inconsistent(Input::RegionStarts));
        }
        if !r.rows.all(|v| v >> 1 < pool) {
            return Err(Error::Inconsistent(Input::Rows));
        }
        check_table(r.gains, m * n, Input::Gains)?;
        check_table(r.affine, m, Input::AffineOffsets)?;
        check_table(r.fallback, n + 1, Input::Fallback)?;
        if r.mirror.is_some_and(|j| j >= n) {
            return Err(Error::Inconsistent(Input::Mirror));
        }
        let nodes = tree.nodes.len();
        let leaves = tree
            .starts
            .len()
            .checked_sub(1)
            .ok_or(Error::Inconsistent(Input::Tree))?;
        if leaves == 0 || tree.children.len() != 2 * nodes || !tree.nodes.all(|v| v >> 1 < pool) {
            return Err(Error::Inconsistent(Input::Tree));
        }
        for (i, c) in tree.children.iter().enumerate() {
            let c = *c as usize;
            // A node child must come after its parent (no cycles); a leaf child must exist.
            if c < nodes && c <= i / 2 || c >= nodes + leaves {
                return Err(Error::Inconsistent(Input::Tree));
            }
        }
        if !ranges(tree.starts, tree.regions.len()) {
            return Err(Error::Inconsistent(Input::Tree));
        }
        let same_width = matches!(
            (r.rows, tree.nodes, tree.regions),
            (Indices::U16(_), Indices::U16(_), Indices::U16(_))
                | (Indices::U32(_), Indices::U32(_), Indices::U32(_))
        );
        // A law leaf's first entry is a region, the rest row references.
        let entry_ok = |j: usize| {
            let (lo, hi) = (tree.starts[j] as usize, tree.starts[j + 1] as usize);
            (lo..hi).all(|k| {
                if !tree.laws || k == lo {
                    tree.regions.get(k) < m
                } else {
                    tree.regions.get(k) >> 1 < pool
                }
            })
        };
        if !same_width || !(0..leaves).all(entry_ok) || tree.hot > m {
            return Err(Error::Inconsistent(Input::Tree));
        }
        // The hot rows must be the pool's rows, oriented: the fast check
        // then decides exactly as the reference one.
        let total = r.starts[tree.hot] as usize;
        let agrees = |k: usize| {
            let (p, flip) = (r.rows.get(k) >> 1, r.rows.get(k) & 1 == 1);
            (0..=n).all(|j| r.hot_rows[j * total + k] == r.planes[p * (n + 1) + j].negated_if(flip))
        };
        if r.hot_rows.len() != (n + 1) * total || !(0..total).all(agrees) {
            return Err(Error::Inconsistent(Input::HotRows));
        }
        Ok(Self { regions, tree })
    }

    /// Number of regions stored.
    pub fn regions(&self) -> usize {
        self.regions.starts.len() - 1
    }

    /// State dimension `n`.
    pub fn order(&self) -> usize {
        self.regions.n
    }

    /// The regions and laws.
    pub fn parts(&self) -> &Regions<'a, T> {
        &self.regions
    }

    /// The search tree.
    pub fn tree(&self) -> &Tree<'a> {
        &self.tree
    }

    /// Whether stored region `i` (0-based) holds `y` (every row, no
    /// tolerance; `y` is the state after mirroring).
    pub fn contains(&self, i: usize, y: &[T]) -> bool {
        match self.regions.n {
            2 => self.contains_n::<2>(i, y),
            4 => self.contains_n::<4>(i, y),
            _ => self.contains_n::<0>(i, y),
        }
    }

    /// [`PwaLaw::contains`] with rows of length `N` (0: `n`).
    #[inline(always)]
    fn contains_n<const N: usize>(&self, i: usize, y: &[T]) -> bool {
        match self.regions.rows {
            Indices::U16(rows) => self.holds::<u16, N>(rows, i, y),
            Indices::U32(rows) => self.holds::<u32, N>(rows, i, y),
        }
    }

    /// The force and region for state `x` (length `n`, finite).
    #[inline]
    pub fn evaluate(&self, x: &[T]) -> Result<Evaluation<T>, Error> {
        // The paper's orders get the row length known at compile time (unrolled).
        match self.regions.n {
            2 => self.search::<2>(x, |y| self.locate_n::<2>(y)),
            4 => self.search::<4>(x, |y| self.locate_n::<4>(y)),
            _ => self.search::<0>(x, |y| self.locate_n::<0>(y)),
        }
    }

    /// The same as [`PwaLaw::evaluate`] by sequential search: the first
    /// stored region holding `y` in index order, no tree (the reference the
    /// tree must agree with; its cost grows with the regions).
    pub fn evaluate_sequential(&self, x: &[T]) -> Result<Evaluation<T>, Error> {
        self.search::<0>(x, |y| (0..self.regions()).find(|&r| self.contains(r, y)))
    }

    /// Checks `x`, mirrors it (`y = -x` when the law is mirrored and `x_j <
    /// 0`), finds the region of `y` by `find` and gives its force; `N` is
    /// `n` known at compile time (0: not known).
    #[inline(always)]
    fn search<const N: usize>(
        &self,
        x: &[T],
        find: impl Fn(&[T]) -> Option<usize>,
    ) -> Result<Evaluation<T>, Error> {
        let n = if N == 0 { self.order() } else { N };
        check_state(x, n)?;
        // `y` on the stack (`new` bounds n), negated without a branch: with
        // a known length it stays in registers, not reloaded per row.
        let flip = self.regions.mirror.is_some_and(|j| x[j] < T::zero());
        let mut y = [T::zero(); MAX_STATES];
        for (v, &xi) in y[..n].iter_mut().zip(x) {
            *v = xi.negated_if(flip);
        }
        let y = &y[..n];
        let (i, r) = (find(y), &self.regions);
        Ok(match i {
            Some(i) => {
                let u = r.affine[i] - dot(row(r.gains, i, n), y);
                // A law leaf may hold a law clipped over saturated regions; elsewhere |u| <= u_max already.
                let u = if self.tree.laws {
                    u.clamped(-r.u_max, r.u_max)
                } else {
                    u
                };
                Evaluation {
                    u: u.negated_if(flip),
                    region: i + 1,
                    status: Status::Inside,
                }
            }
            None => finish_outside(r.fallback[n] - dot(&r.fallback[..n], x), r.u_max),
        })
    }

    /// [`PwaLaw::locate`] for this table's index width, rows of length `N` (0: `n`).
    #[inline(always)]
    fn locate_n<const N: usize>(&self, y: &[T]) -> Option<usize> {
        match (self.regions.rows, self.tree.nodes, self.tree.regions) {
            (Indices::U16(r), Indices::U16(nd), Indices::U16(l)) => {
                self.locate::<u16, N>(r, nd, l, y)
            }
            (Indices::U32(r), Indices::U32(nd), Indices::U32(l)) => {
                self.locate::<u32, N>(r, nd, l, y)
            }
            // `new` refuses mixed widths.
            _ => None,
        }
    }

    /// `a_p' y - b_p` of reference `r`'s hyperplane, negated for an odd `r`:
    /// `<= 0` where the row holds (negation is exact, so either way round
    /// the test is the stored row's).
    #[inline(always)]
    fn side<const N: usize>(pool: &[T], n: usize, r: usize, y: &[T]) -> T {
        let n = if N == 0 { n } else { N };
        let plane = row(pool, r >> 1, n + 1);
        (dot(&plane[..n], y) - plane[n]).negated_if(r & 1 == 1)
    }

    #[inline(always)]
    fn holds<I: Index, const N: usize>(&self, rows: &[I], i: usize, y: &[T]) -> bool {
        let (pool, n) = (self.regions.planes, self.regions.n);
        // `new` checked the ranges: a missing one (never) holds nothing.
        let Some(&[lo, hi]) = self.regions.starts.get(i..i + 2) else {
            return false;
        };
        for r in rows.get(lo as usize..hi as usize).unwrap_or_default() {
            // Written so that a NaN (an overflowing state) fails the row.
            if Self::side::<N>(pool, n, r.at(), y) <= T::zero() {
                continue;
            }
            return false;
        }
        true
    }

    /// Whether hot region `i` holds `y`, from its written-out rows, in
    /// blocks of [`HOT_BLOCK`]: a block's rows are all evaluated (in SIMD
    /// lanes), and the first block with a failing row ends the check (the
    /// design puts the rows that most often fail first). Each row's sum is
    /// grouped as [`dot`]'s, so the test is the pool's.
    #[inline(always)]
    fn holds_hot<const N: usize>(&self, i: usize, y: &[T]) -> bool {
        let n = if N == 0 { self.regions.n } else { N };
        let starts = self.regions.starts;
        let (total, lo, hi) = (
            starts[self.tree.hot] as usize,
            starts[i] as usize,
            starts[i + 1] as usize,
        );
        let rows = self.regions.hot_rows;
        let mut from = lo;
        while from < hi {
            let len = (hi - from).min(HOT_BLOCK);
            // A whole block gets its own, fully unrolled copy.
            let bad = if len == HOT_BLOCK {
                Self::fails::<N>(rows, n, total, from, HOT_BLOCK, y)
            } else {
                Self::fails::<N>(rows, n, total, from, len, y)
            };
            if bad {
                return false;
            }
            from += len;
        }
        true
    }

    /// Whether any of the written-out rows `from..from + len` fails at `y`
    /// (`total` rows per column; see [`Regions::hot_rows`]).
    #[inline(always)]
    fn fails<const N: usize>(
        rows: &[T],
        n: usize,
        total: usize,
        from: usize,
        len: usize,
        y: &[T],
    ) -> bool {
        let n = if N == 0 { n } else { N };
        let col = |j: usize| &rows[j * total + from..j * total + from + len];
        let (b, mut bad) = (col(n), false);
        let mut a = [T::zero(); MAX_STATES];
        // Indexed by k in 0..len, so every column's bounds check goes (SIMD).
        #[allow(clippy::needless_range_loop)]
        for k in 0..len {
            for (j, v) in a[..n].iter_mut().enumerate() {
                *v = col(j)[k];
            }
            // Negated so that a NaN (an overflowing state) fails the row.
            #[allow(clippy::neg_cmp_op_on_partial_ord)]
            let fail = !(dot(&a[..n], y) - b[k] <= T::zero());
            bad |= fail;
        }
        bad
    }

    /// The hot regions, then the walk and the leaf's candidates. Without
    /// SIMD lanes (a Cortex-M4F) the written-out columns would only add
    /// gathers, so the hot regions are checked from the pool's rows: the
    /// same rows ([`PwaLaw::new`] checks), the same answer.
    #[inline(always)]
    fn locate<I: Index, const N: usize>(
        &self,
        rows: &[I],
        nodes: &[I],
        leaf_regions: &[I],
        y: &[T],
    ) -> Option<usize> {
        let hot = |r: usize| {
            if WIDE {
                self.holds_hot::<N>(r, y)
            } else {
                self.holds::<I, N>(rows, r, y)
            }
        };
        if let Some(r) = (0..self.tree.hot).find(|&r| hot(r)) {
            return Some(r);
        }
        let leaf = self.walk::<I, N>(nodes, y);
        let (lo, hi) = (
            self.tree.starts[leaf] as usize,
            self.tree.starts[leaf + 1] as usize,
        );
        let entries = &leaf_regions[lo..hi];
        if self.tree.laws {
            let (pool, n) = (self.regions.planes, self.regions.n);
            let (region, checks) = entries.split_first()?;
            // Written so that a NaN (an overflowing state) fails the row.
            return checks
                .iter()
                .all(|r| Self::side::<N>(pool, n, r.at(), y) <= T::zero())
                .then(|| region.at());
        }
        entries
            .iter()
            .map(|r| r.at())
            .find(|&r| self.holds::<I, N>(rows, r, y))
    }

    /// The leaf of `y`. Where a node's children are both nodes, their
    /// hyperplanes are evaluated with its own and the walk moves two levels
    /// at once: the three dot products do not wait on each other, so two
    /// levels cost little more than one (a walk is latency-bound). The leaf
    /// is the one the plain walk reaches, which a target that is not
    /// [`WIDE`] takes (one dot product a level).
    #[inline(always)]
    fn walk<I: Index, const N: usize>(&self, nodes: &[I], y: &[T]) -> usize {
        let (pool, n) = (self.regions.planes, self.regions.n);
        let count = nodes.len();
        // A node's two children as one pair, as many pairs as nodes (`new`
        // checked): an index below `count` needs no further bounds check.
        let Some(children) = self.tree.children.as_chunks::<2>().0.get(..count) else {
            return 0;
        };
        if count == 0 {
            return 0;
        }
        let right = |i: usize| Self::side::<N>(pool, n, nodes[i].at(), y) > T::zero();
        let mut i = 0;
        loop {
            let [l, r] = children[i].map(|c| c as usize);
            let c = if WIDE && l < count && r < count {
                let (here, left_right, right_right) = (right(i), right(l), right(r));
                let (c, go) = if here {
                    (r, right_right)
                } else {
                    (l, left_right)
                };
                children[c][usize::from(go)] as usize
            } else if right(i) {
                r
            } else {
                l
            };
            if c >= count {
                return c - count;
            }
            i = c;
        }
    }
}
