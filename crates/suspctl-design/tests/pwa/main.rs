//! Piecewise-affine laws: merging against hand-built partitions whose
//! merged form is known, and on an explicit MPC against the unmerged law.
//! The on-line form's tests are in `online.rs`, the law-leaf trees' in
//! `law_leaves.rs`.
// Test helpers unwrap as the tests do; exact float comparisons here are the point (bit identity, exact values).
#![allow(clippy::unwrap_used, clippy::float_cmp)]

mod law_leaves;
mod online;

use nalgebra::{dvector, DVector};
use suspctl_design::geometry::Polytope;
use suspctl_design::laws::empc::{design_empc, EmpcSettings, Terminal};
use suspctl_design::mpqp::{sample_feasible, Piece, Pwa};
use suspctl_design::{QuarterCar2, Rng};

/// The smallest benchmark, B2-N5-T1.
fn b2_n5_t1() -> suspctl_design::laws::empc::Empc {
    let model = QuarterCar2::default();
    design_empc(
        &model,
        &EmpcSettings::benchmark(&model, 5, Terminal::LqrInvariant),
        &mut |_| {},
    )
    .unwrap()
}

fn square(lo: [f64; 2], hi: [f64; 2], gain: DVector<f64>, offset: f64) -> Piece {
    let polytope = Polytope::from_box(&lo, &hi).unwrap();
    let (centre, radius) = polytope.chebyshev(10.0).unwrap().unwrap();
    Piece {
        polytope,
        gain,
        offset,
        centre,
        radius,
        sources: Vec::new(),
    }
}

#[test]
fn two_halves_of_a_rectangle_with_one_law_merge_into_the_rectangle() {
    let k = dvector![1.0, -2.0];
    let pwa = Pwa {
        pieces: vec![
            square([0.0, 0.0], [1.0, 1.0], k.clone(), 0.5),
            square([1.0, 0.0], [2.0, 1.0], k.clone(), 0.5),
        ],
    };
    let (m, rep) = pwa.merge(1e-12, &[2.0, 2.0]).unwrap();
    assert_eq!((rep.before, rep.after), (2, 1));
    let whole = Polytope::from_box(&[0.0, 0.0], &[2.0, 1.0]).unwrap();
    let p = &m.pieces[0].polytope;
    assert!(
        p.contains(&whole).unwrap() && whole.contains(p).unwrap(),
        "merged {p:?}"
    );
    assert_eq!(p.rows(), 4, "irredundant: the shared facet is gone");
    // A different offset keeps them apart.
    let pwa = Pwa {
        pieces: vec![
            square([0.0, 0.0], [1.0, 1.0], k.clone(), 0.5),
            square([1.0, 0.0], [2.0, 1.0], k, 0.6),
        ],
    };
    assert_eq!(pwa.merge(1e-12, &[2.0, 2.0]).unwrap().1.after, 2);
}

#[test]
fn an_l_shape_is_not_convex_so_three_squares_become_two_regions() {
    let k = dvector![0.0, 0.0];
    let pieces = vec![
        square([0.0, 0.0], [1.0, 1.0], k.clone(), 1.0),
        square([1.0, 0.0], [2.0, 1.0], k.clone(), 1.0),
        square([0.0, 1.0], [1.0, 2.0], k, 1.0),
    ];
    let (m, rep) = Pwa { pieces }.merge(0.0, &[2.0, 2.0]).unwrap();
    assert_eq!(
        rep.after, 2,
        "square 0 takes square 1 (lowest index first); the L with square 2 is not convex"
    );
    let bottom = Polytope::from_box(&[0.0, 0.0], &[2.0, 1.0]).unwrap();
    assert!(
        m.pieces[0].polytope.contains(&bottom).unwrap()
            && bottom.contains(&m.pieces[0].polytope).unwrap()
    );
}

#[test]
fn merging_an_explicit_mpc_keeps_its_law_and_its_domain() {
    let e = b2_n5_t1();
    let (law, (merged, rep)) = (e.law(), e.merged().unwrap());
    assert!(
        rep.after < rep.before && rep.before == law.pieces.len(),
        "{rep:?}"
    );
    for x in sample_feasible(&e.condensed().problem, 10_000, 5).unwrap() {
        let (_, u) = law
            .evaluate(x.as_slice())
            .expect("feasible states are covered");
        let (_, v) = merged
            .evaluate(x.as_slice())
            .expect("merging keeps every feasible state covered");
        assert!((u - v).abs() <= 1e-9 * e.u_max(), "{x}: {u} vs {v}");
    }
    // States outside the feasible set stay outside.
    let mut rng = Rng::new(9);
    for _ in 0..10_000 {
        let x = [rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)];
        assert_eq!(
            law.evaluate(&x).is_some(),
            merged.evaluate(&x).is_some(),
            "{x:?}"
        );
    }
}

/// The region the core's sequential rule picks: the first whose rows all
/// hold exactly (no tolerance), written out here.
fn sequential(law: &Pwa, x: &[f64]) -> Option<usize> {
    law.pieces.iter().position(|p| {
        (0..p.polytope.rows()).all(|r| {
            p.polytope
                .a()
                .row(r)
                .iter()
                .zip(x)
                .map(|(a, v)| a * v)
                .sum::<f64>()
                <= p.polytope.b()[r]
        })
    })
}

#[test]
fn the_search_tree_separates_strips_whose_walls_mirror_each_other() {
    use suspctl_design::mpqp::{Tree, TreeSettings};
    // x1 <= -1, -1 <= x1 <= 1, x1 >= 1 in [-3, 3]^2: once one wall is a cell
    // wall, the other (same normal, offset negated) must still be tried.
    let k = dvector![0.0, 0.0];
    let strips: Vec<Piece> = [(-3.0, -1.0), (-1.0, 1.0), (1.0, 3.0)]
        .iter()
        .map(|&(lo, hi)| square([lo, -3.0], [hi, 3.0], k.clone(), lo))
        .collect();
    let law = Pwa { pieces: strips };
    let (tree, rep) = Tree::build(&law, &TreeSettings::default()).unwrap();
    assert_eq!(
        (rep.nodes, rep.leaves, rep.depth, rep.max_leaf),
        (2, 3, 2, 1),
        "{rep:?}"
    );
    for (x, strip) in [([-2.0, 0.5], 0), ([0.0, -2.5], 1), ([2.5, 2.0], 2)] {
        assert_eq!(tree.locate(&law, &x), Some(strip), "{x:?}");
    }
}

#[test]
fn a_pinwheel_needs_copies_and_the_copy_budget_bounds_them() {
    use suspctl_design::mpqp::{Tree, TreeSettings};
    // Four rectangles around a centre square in [0, 3]^2: every facet line
    // cuts one rectangle, so any split lists a region twice.
    let k = dvector![0.0, 0.0];
    let boxes = [
        ([0.0, 0.0], [2.0, 1.0]),
        ([2.0, 0.0], [3.0, 2.0]),
        ([1.0, 2.0], [3.0, 3.0]),
        ([0.0, 1.0], [1.0, 3.0]),
        ([1.0, 1.0], [2.0, 2.0]),
    ];
    let law = Pwa {
        pieces: boxes
            .iter()
            .map(|&(lo, hi)| square(lo, hi, k.clone(), 0.0))
            .collect(),
    };
    let (tree, rep) = Tree::build(&law, &TreeSettings::default()).unwrap();
    assert!(
        rep.max_leaf == 1 && rep.entries > 5 && rep.worst_rows == 4,
        "{rep:?}"
    );
    for (r, (lo, hi)) in boxes.iter().enumerate() {
        let x = [0.3 * lo[0] + 0.7 * hi[0], 0.6 * lo[1] + 0.4 * hi[1]];
        assert_eq!(tree.locate(&law, &x), Some(r), "{x:?}");
    }
    // One entry per region: no split fits, the root is the one leaf.
    let (tree, rep) = Tree::build(
        &law,
        &TreeSettings {
            copies: 1,
            ..TreeSettings::default()
        },
    )
    .unwrap();
    assert_eq!(
        (rep.nodes, rep.leaves, rep.entries, rep.worst_rows),
        (0, 1, 5, 20),
        "{rep:?}"
    );
    assert_eq!(tree.locate(&law, &[1.5, 1.5]), Some(4));
    // No entry per region would list none: refused, by name.
    let err = Tree::build(
        &law,
        &TreeSettings {
            copies: 0,
            ..TreeSettings::default()
        },
    )
    .unwrap_err();
    assert!(err.to_string().contains("copies"), "{err}");
}

#[test]
fn the_search_tree_finds_the_sequential_region_at_100_000_states() {
    use suspctl_core::{Controller, Law, Mode};
    use suspctl_design::export::{observer_gain, write_table, AlignedBytes, Float};
    use suspctl_design::mpqp::{Child, Tree, TreeSettings};
    use suspctl_design::QuarterCar4;
    let car4 = QuarterCar4::default();
    let car2 = QuarterCar2::default();
    for (model, n, terminal, draws, anywhere) in [
        (
            &car2 as &dyn suspctl_design::Model,
            10,
            Terminal::LqrInvariant,
            2_000,
            18_000,
        ),
        (&car4, 3, Terminal::None, 5_000, 95_000),
    ] {
        let e = design_empc(
            model,
            &EmpcSettings::benchmark(model, n, terminal),
            &mut |_| {},
        )
        .unwrap();
        let (law, merge) = e.merged().unwrap();
        // Drawn inside the feasible set (hit-and-run), and anywhere in the box:
        // 100,000 states for the 4th-order partition.
        let mut xs: Vec<Vec<f64>> = sample_feasible(&e.condensed().problem, draws, 21)
            .unwrap()
            .iter()
            .map(|x| x.iter().copied().collect())
            .collect();
        let mut rng = Rng::new(22);
        xs.extend((0..anywhere).map(|_| {
            (0..model.order())
                .map(|_| rng.range(-1.0, 1.0))
                .collect::<Vec<f64>>()
        }));
        // The plain tree, and one with the first 5 regions tried before the walk.
        for hot in [0, 5] {
            let (tree, rep) = Tree::build_after(law, hot, &TreeSettings::default()).unwrap();
            assert_eq!(
                (rep.nodes, rep.leaves, rep.hot, tree.hot),
                (tree.nodes.len(), tree.leaves.len(), hot, hot)
            );
            assert!(rep.nodes > 10 && rep.depth <= 64, "{rep:?}");
            // Breadth first: children after parents; leaves list real regions, increasing.
            for (i, node) in tree.nodes.iter().enumerate() {
                for c in [node.left, node.right] {
                    match c {
                        Child::Node(j) => assert!(j > i && j < tree.nodes.len()),
                        Child::Leaf(l) => assert!(l < tree.leaves.len()),
                    }
                }
            }
            assert!(tree.leaves.iter().all(|l| l.windows(2).all(|w| w[0] < w[1])
                && l.iter().all(|&i| i >= hot && i < law.pieces.len())));
            let mut inside = 0;
            for x in &xs {
                let s = sequential(law, x);
                inside += usize::from(s.is_some());
                assert_eq!(tree.locate(law, x), s, "{x:?}");
                // The rows of every region the lookup tries stay within the reported bound.
                let tried: Vec<usize> = (0..hot)
                    .chain(tree.leaves[tree.leaf(x)].iter().copied())
                    .collect();
                let upto = s
                    .and_then(|r| tried.iter().position(|&i| i == r))
                    .map_or(tried.len(), |p| p + 1);
                assert!(
                    tried[..upto]
                        .iter()
                        .map(|&i| law.pieces[i].polytope.rows())
                        .sum::<usize>()
                        <= rep.worst_rows,
                    "{x:?}"
                );
            }
            assert!(
                inside >= draws,
                "the feasible draws are all inside: {inside}"
            );
        }
        // The core's lookup of the on-line form (hot regions checked in SIMD
        // blocks, leaves in their sampled order), f64 and the f32 table.
        let online = e
            .online_of(
                law,
                *merge,
                &suspctl_design::laws::empc::OnlineSettings::default(),
            )
            .unwrap();
        let law = online.law().unwrap();
        let l = observer_gain(model, None, None).unwrap();
        let blob = AlignedBytes::new(
            &write_table(model, online.tables(), &l, Mode::Semiactive, Float::F32).unwrap(),
        );
        let ctl = Controller::<f32>::from_bytes(&blob).unwrap();
        let Law::PiecewiseAffine(law32) = *ctl.law() else {
            panic!("kind 3")
        };
        for x in &xs {
            assert_eq!(law.evaluate(x), law.evaluate_sequential(x), "{x:?}");
            let x32: Vec<f32> = x.iter().map(|&v| v as f32).collect();
            assert_eq!(
                law32.evaluate(&x32),
                law32.evaluate_sequential(&x32),
                "{x:?}"
            );
        }
    }
}
