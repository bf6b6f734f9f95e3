//! Piecewise-affine laws: the tree walk, hot regions, mirrored laws, law
//! leaves and the refusal of broken tables, on hand-built ones.

use suspctl_core::{Error, Indices, Input, PwaLaw, Regions, Status, Tree, OUTSIDE};

// 1-D: region 1 = [-2, 0] with u = 1 - 3 x, region 2 = [0, 2] with u = 1 + x
// (continuous at 0); one node x <= 0 (left leaf 0 = {1}, right leaf 1 = {2});
// fallback u = 0 - 100 x, saturated at 50. The pool holds x = 0, x = 2,
// x = -2; a reference is 2 p for `<=` and 2 p + 1 for `>=` plane p.
const PLANES: [f64; 6] = [1.0, 0.0, 1.0, 2.0, 1.0, -2.0];
const ROWS: [u32; 4] = [0, 5, 1, 2];
const STARTS: [u32; 3] = [0, 2, 4];
const GAINS: [f64; 2] = [3.0, -1.0];
const AFFINE: [f64; 2] = [1.0, 1.0];
const FALLBACK: [f64; 2] = [100.0, 0.0];
// Region 1's rows written out, column-major `[a; b]`: x <= 0 and -x <= 2.
const HOT1: [f64; 4] = [1.0, -1.0, 0.0, 2.0];

fn regions(rows: Indices<'_>, mirror: Option<usize>) -> Regions<'_, f64> {
    Regions {
        n: 1,
        u_max: 50.0,
        planes: &PLANES,
        starts: &STARTS,
        rows,
        hot_rows: &[],
        gains: &GAINS,
        affine: &AFFINE,
        fallback: &FALLBACK,
        mirror,
    }
}

fn law<'a>(
    children: &'a [u32],
    starts: &'a [u32],
    regions: &'a [u32],
) -> Result<PwaLaw<'a, f64>, Error> {
    law_after(0, children, starts, regions)
}

/// The law with regions `0..hot` tried before the walk.
fn law_after<'a>(
    hot: usize,
    children: &'a [u32],
    starts: &'a [u32],
    leaf_regions: &'a [u32],
) -> Result<PwaLaw<'a, f64>, Error> {
    let r = Regions {
        hot_rows: if hot == 1 { &HOT1 } else { &[] },
        ..regions(Indices::U32(&ROWS), None)
    };
    PwaLaw::new(
        r,
        Tree {
            nodes: Indices::U32(&[0]),
            children,
            starts,
            regions: Indices::U32(leaf_regions),
            laws: false,
            hot,
        },
    )
}

#[test]
fn the_tree_walk_and_leaf_check_give_the_affine_law() {
    let l = law(&[1, 2], &[0, 1, 2], &[0, 1]).unwrap();
    for (x, u, region) in [(-1.5, 5.5, 1), (-0.0, 1.0, 1), (0.5, 1.5, 2), (2.0, 3.0, 2)] {
        let e = l.evaluate(&[x]).unwrap();
        assert_eq!(
            (e.u, e.region, e.status),
            (u, region, Status::Inside),
            "x = {x}"
        );
    }
    // Outside both: the fallback, saturated, region 0.
    let e = l.evaluate(&[3.0]).unwrap();
    assert_eq!((e.u, e.region, e.status), (-50.0, OUTSIDE, Status::Outside));
    assert_eq!(l.evaluate(&[f64::NAN]), Err(Error::NonFinite(Input::State)));
    assert_eq!(l.evaluate(&[0.0, 1.0]), Err(Error::Length(Input::State)));
}

#[test]
fn a_deeper_unbalanced_tree_finds_the_sequential_region_everywhere() {
    // Eight unit intervals [k - 4, k - 3], u = k + 1 on interval k; the pool
    // holds x = -4..=4. Nodes split at 0, -2, 2, -3, -1, 3; the leaf right of
    // -2 < x <= 2's left branch keeps two candidates, so the walk takes both
    // its one-level and its two-level steps.
    let planes: Vec<f64> = (0..9).flat_map(|j| [1.0, f64::from(j) - 4.0]).collect();
    let rows: Vec<u32> = (0..8).flat_map(|k| [2 * k + 1, 2 * (k + 1)]).collect();
    let starts: Vec<u32> = (0..=8).map(|k| 2 * k).collect();
    let affine: Vec<f64> = (1..=8).map(f64::from).collect();
    let r = Regions {
        n: 1,
        u_max: 50.0,
        planes: &planes,
        starts: &starts,
        rows: Indices::U32(&rows),
        hot_rows: &[],
        gains: &[0.0; 8],
        affine: &affine,
        fallback: &[0.0, 0.0],
        mirror: None,
    };
    let (six, nodes) = (6, [8u32, 4, 12, 2, 6, 14]);
    let children = [
        1,
        2,
        3,
        4,
        six,
        5,
        six + 1,
        six + 2,
        six + 3,
        six + 4,
        six + 5,
        six + 6,
    ];
    let tree = Tree {
        nodes: Indices::U32(&nodes),
        children: &children,
        starts: &[0, 2, 3, 4, 5, 6, 7, 8],
        regions: Indices::U32(&[4, 5, 0, 1, 2, 3, 6, 7]),
        laws: false,
        hot: 0,
    };
    let law = PwaLaw::new(r, tree).unwrap();
    for i in 0..=64 {
        let x = -4.0 + f64::from(i) / 8.0;
        let (tree, sequential) = (
            law.evaluate(&[x]).unwrap(),
            law.evaluate_sequential(&[x]).unwrap(),
        );
        assert_eq!(tree, sequential, "x = {x}");
        // The first interval holding x: the one below at a breakpoint.
        let k = ((x + 4.0).ceil() as usize).clamp(1, 8);
        assert_eq!(
            (tree.region, tree.u, tree.status),
            (k, k as f64, Status::Inside),
            "x = {x}"
        );
    }
}

#[test]
fn sixteen_bit_indices_give_the_same_law() {
    let wide = law(&[1, 2], &[0, 1, 2], &[0, 1]).unwrap();
    let rows: Vec<u16> = ROWS.iter().map(|&r| r as u16).collect();
    let narrow = PwaLaw::new(
        regions(Indices::U16(&rows), None),
        Tree {
            nodes: Indices::U16(&[0]),
            children: &[1, 2],
            starts: &[0, 1, 2],
            regions: Indices::U16(&[0, 1]),
            laws: false,
            hot: 0,
        },
    )
    .unwrap();
    for x in [-2.5, -1.5, -0.0, 0.0, 0.5, 2.0, 2.5] {
        assert_eq!(narrow.evaluate(&[x]), wide.evaluate(&[x]), "x = {x}");
    }
    // One width throughout.
    let mixed = PwaLaw::new(
        regions(Indices::U16(&rows), None),
        Tree {
            nodes: Indices::U32(&[0]),
            children: &[1, 2],
            starts: &[0, 1, 2],
            regions: Indices::U16(&[0, 1]),
            laws: false,
            hot: 0,
        },
    );
    assert_eq!(mixed.map(|_| ()), Err(Error::Inconsistent(Input::Tree)));
}

#[test]
fn an_odd_law_is_looked_up_at_minus_x_below_the_mirror_axis() {
    // Only region 2 = [0, 2] stored, u = 1 + x there: mirrored, u(x) = -(1 - x) = x - 1 for x in [-2, 0).
    let (starts, rows) = ([0u32, 2], [1u32, 2]);
    let r = Regions {
        starts: &starts,
        rows: Indices::U32(&rows),
        gains: &GAINS[1..],
        affine: &AFFINE[1..],
        ..regions(Indices::U32(&ROWS), Some(0))
    };
    let odd = PwaLaw::new(
        r,
        Tree {
            nodes: Indices::U32(&[]),
            children: &[],
            starts: &[0, 1],
            regions: Indices::U32(&[0]),
            laws: false,
            hot: 0,
        },
    )
    .unwrap();
    for (x, u) in [(1.5, 2.5), (0.0, 1.0), (-0.5, -1.5), (-2.0, -3.0)] {
        for e in [
            odd.evaluate(&[x]).unwrap(),
            odd.evaluate_sequential(&[x]).unwrap(),
        ] {
            assert_eq!((e.u, e.region, e.status), (u, 1, Status::Inside), "x = {x}");
        }
    }
    // Outside on either side: the fallback at x itself.
    assert_eq!(odd.evaluate(&[-2.1]).unwrap().u, 50.0);
    assert_eq!(odd.evaluate(&[2.1]).unwrap().u, -50.0);
    let beyond = Regions {
        mirror: Some(1),
        ..r
    };
    assert_eq!(
        PwaLaw::new(
            beyond,
            Tree {
                nodes: Indices::U32(&[]),
                children: &[],
                starts: &[0, 1],
                regions: Indices::U32(&[0]),
                laws: false,
                hot: 0
            }
        )
        .map(|_| ()),
        Err(Error::Inconsistent(Input::Mirror))
    );
}

#[test]
fn hot_regions_are_tried_before_the_walk_and_the_sequential_search_agrees() {
    // Region 1 tried first; the tree's leaves then list only region 2 (the left leaf is empty).
    let hot = law_after(1, &[1, 2], &[0, 0, 1], &[1]).unwrap();
    let plain = law(&[1, 2], &[0, 1, 2], &[0, 1]).unwrap();
    for (x, u, region) in [
        (-1.5, 5.5, 1),
        (0.0, 1.0, 1),
        (0.5, 1.5, 2),
        (2.0, 3.0, 2),
        (3.0, -50.0, OUTSIDE),
        (-2.5, 50.0, OUTSIDE),
    ] {
        for (what, e) in [
            ("hot", hot.evaluate(&[x])),
            ("sequential", hot.evaluate_sequential(&[x])),
            ("no hot, sequential", plain.evaluate_sequential(&[x])),
        ] {
            let e = e.unwrap();
            assert_eq!((e.u, e.region), (u, region), "{what}, x = {x}");
        }
    }
    assert_eq!(
        hot.evaluate_sequential(&[f64::INFINITY]),
        Err(Error::NonFinite(Input::State))
    );
    assert_eq!(
        law_after(3, &[1, 2], &[0, 1, 2], &[0, 1]).map(|_| ()),
        Err(Error::Inconsistent(Input::Tree)),
        "3 hot regions of 2"
    );
}

#[test]
fn hot_rows_other_than_the_pools_are_refused() {
    let tree = Tree {
        nodes: Indices::U32(&[0]),
        children: &[1, 2],
        starts: &[0, 0, 1],
        regions: Indices::U32(&[1]),
        laws: false,
        hot: 1,
    };
    let with = |hot_rows: &[f64]| {
        PwaLaw::new(
            Regions {
                hot_rows,
                ..regions(Indices::U32(&ROWS), None)
            },
            tree,
        )
        .map(|_| ())
    };
    assert_eq!(with(&HOT1), Ok(()));
    let bad = Err(Error::Inconsistent(Input::HotRows));
    assert_eq!(with(&[]), bad, "missing");
    assert_eq!(with(&HOT1[..3]), bad, "short");
    assert_eq!(
        with(&[1.0, 1.0, 0.0, -2.0]),
        bad,
        "a row not oriented as its reference"
    );
    assert_eq!(
        with(&[1.0, -1.0, 0.0, 2.0 + f64::EPSILON * 2.0]),
        bad,
        "an offset one unit in the last place off"
    );
}

#[test]
fn law_leaves_check_only_their_facets_and_are_validated() {
    // Leaf 0 = region 1's law where x >= -2 (reference 5), leaf 1 =
    // region 2's where x <= 2 (reference 2): the feasible set [-2, 2].
    let tree = |starts: &'static [u32], entries: &'static [u32], laws: bool| Tree {
        nodes: Indices::U32(&[0]),
        children: &[1, 2],
        starts,
        regions: Indices::U32(entries),
        laws,
        hot: 0,
    };
    let l = PwaLaw::new(
        regions(Indices::U32(&ROWS), None),
        tree(&[0, 2, 4], &[0, 5, 1, 2], true),
    )
    .unwrap();
    for (x, u, region) in [
        (-1.5, 5.5, 1),
        (-2.0, 7.0, 1),
        (0.5, 1.5, 2),
        (2.0, 3.0, 2),
        (3.0, -50.0, OUTSIDE),
        (-2.5, 50.0, OUTSIDE),
    ] {
        let e = l.evaluate(&[x]).unwrap();
        assert_eq!((e.u, e.region), (u, region), "x = {x}");
        assert_eq!(e.u, l.evaluate_sequential(&[x]).unwrap().u, "x = {x}");
    }
    // A law leaf's force is clamped at u_max (its law may be clipped
    // over saturated regions); a candidate leaf's is the region's law.
    let low = |t: Tree<'static>| {
        PwaLaw::new(
            Regions {
                u_max: 6.0,
                ..regions(Indices::U32(&ROWS), None)
            },
            t,
        )
        .unwrap()
        .evaluate(&[-2.0])
        .unwrap()
    };
    assert_eq!(low(tree(&[0, 2, 4], &[0, 5, 1, 2], true)).u, 6.0);
    assert_eq!(low(tree(&[0, 1, 2], &[0, 1], false)).u, 7.0);
    // An empty law leaf is outside the feasible set.
    let empty = PwaLaw::new(
        regions(Indices::U32(&ROWS), None),
        tree(&[0, 2, 2], &[0, 5], true),
    )
    .unwrap();
    assert_eq!(empty.evaluate(&[0.5]).unwrap().status, Status::Outside);
    let bad = Err(Error::Inconsistent(Input::Tree));
    assert_eq!(
        PwaLaw::new(
            regions(Indices::U32(&ROWS), None),
            tree(&[0, 2, 4], &[2, 5, 1, 2], true)
        )
        .map(|_| ()),
        bad,
        "a law leaf naming region 3 of 2"
    );
    assert_eq!(
        PwaLaw::new(
            regions(Indices::U32(&ROWS), None),
            tree(&[0, 2, 4], &[0, 6, 1, 2], true)
        )
        .map(|_| ()),
        bad,
        "a check naming plane 4 of 3"
    );
    // Read as candidates, the references would be regions 6 and 3 of 2.
    assert_eq!(
        PwaLaw::new(
            regions(Indices::U32(&ROWS), None),
            tree(&[0, 2, 4], &[0, 5, 1, 2], false)
        )
        .map(|_| ()),
        bad,
        "candidates"
    );
}

#[test]
fn a_broken_tree_or_pool_is_refused() {
    let bad = Err(Error::Inconsistent(Input::Tree));
    assert_eq!(
        law(&[0, 2], &[0, 1, 2], &[0, 1]).map(|_| ()),
        bad,
        "a node child at or before its parent"
    );
    assert_eq!(
        law(&[1, 3], &[0, 1, 2], &[0, 1]).map(|_| ()),
        bad,
        "a leaf beyond the last"
    );
    assert_eq!(
        law(&[1, 2], &[0, 2, 1], &[0, 1]).map(|_| ()),
        bad,
        "leaf ranges decreasing"
    );
    assert_eq!(
        law(&[1, 2], &[0, 1, 2], &[0, 2]).map(|_| ()),
        bad,
        "a leaf naming region 3 of 2"
    );
    assert_eq!(
        law(&[1, 2], &[0, 1, 3], &[0, 1]).map(|_| ()),
        bad,
        "leaf ranges past the entries"
    );
    let node_beyond = PwaLaw::new(
        regions(Indices::U32(&ROWS), None),
        Tree {
            nodes: Indices::U32(&[6]),
            children: &[1, 2],
            starts: &[0, 1, 2],
            regions: Indices::U32(&[0, 1]),
            laws: false,
            hot: 0,
        },
    );
    assert_eq!(node_beyond.map(|_| ()), bad, "a node naming plane 4 of 3");
    let row_beyond = PwaLaw::new(
        regions(Indices::U32(&[0, 5, 1, 7]), None),
        Tree {
            nodes: Indices::U32(&[0]),
            children: &[1, 2],
            starts: &[0, 1, 2],
            regions: Indices::U32(&[0, 1]),
            laws: false,
            hot: 0,
        },
    );
    assert_eq!(
        row_beyond.map(|_| ()),
        Err(Error::Inconsistent(Input::Rows)),
        "a row naming plane 4 of 3"
    );
}

#[test]
fn a_law_of_more_than_max_states_is_refused() {
    // One region, x_0 <= 1, with every array the right length for order
    // n; the lookup holds the state on the stack, so n is bounded.
    let plane = |n: usize| -> Vec<f64> {
        (0..=n)
            .map(|j| if j == 0 || j == n { 1.0 } else { 0.0 })
            .collect()
    };
    let tree = Tree {
        nodes: Indices::U32(&[]),
        children: &[],
        starts: &[0, 1],
        regions: Indices::U32(&[0]),
        laws: false,
        hot: 0,
    };
    for (n, ok) in [
        (suspctl_core::table::MAX_STATES, true),
        (suspctl_core::table::MAX_STATES + 1, false),
    ] {
        let (planes, gains, fallback) = (plane(n), vec![0.0; n], vec![0.0; n + 1]);
        let r = Regions {
            n,
            u_max: 50.0,
            planes: &planes,
            starts: &[0, 1],
            rows: Indices::U32(&[0]),
            hot_rows: &[],
            gains: &gains,
            affine: &[0.0],
            fallback: &fallback,
            mirror: None,
        };
        let got = PwaLaw::new(r, tree).map(|_| ());
        assert_eq!(
            got,
            if ok {
                Ok(())
            } else {
                Err(Error::Length(Input::State))
            },
            "order {n}"
        );
    }
}
