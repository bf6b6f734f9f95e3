//! The orders a lookup tries things in: each leaf's candidates, likeliest
//! first, and each region's rows, the ones that reject a wrong state first.

use crate::mpqp::{Leaves, Pwa, Tree};
use nalgebra::DVector;

/// `tree` with each leaf's candidates ordered by decreasing share of the
/// states `ys` (in the stored half) it locates there (no share: the wider
/// first), so a leaf tries its likeliest candidate first. Ties keep the
/// order given.
pub(super) fn likeliest_first(law: &Pwa, mut tree: Tree, ys: &[DVector<f64>]) -> Tree {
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
pub(super) fn rejecting_first(law: &Pwa, tree: &Tree, ys: &[DVector<f64>]) -> Vec<Vec<usize>> {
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
