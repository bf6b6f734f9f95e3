//! Piecewise-affine laws: merging against hand-built partitions whose
//! merged form is known, and on an explicit MPC against the unmerged law.
// Test helpers unwrap as the tests do; exact float comparisons here are the point (bit identity, exact values).
#![allow(clippy::unwrap_used, clippy::float_cmp)]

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

#[test]
fn the_on_line_form_gives_the_design_force_inside_and_the_lqr_fallback_outside() {
    use suspctl_core::Status;
    let e = b2_n5_t1();
    let online = e
        .online(&suspctl_design::laws::empc::OnlineSettings::default())
        .unwrap();
    assert!(online.merge.after < online.merge.before && online.tree.nodes > 0);
    let law = online.law().unwrap();
    assert!(online.tree.hot > 0, "{:?}", online.tree);
    let mut hits = vec![0usize; law.regions() + 1];
    for x in sample_feasible(&e.condensed().problem, 2000, 8).unwrap() {
        let (a, b) = (
            e.evaluate(x.as_slice()).unwrap(),
            online.evaluate(x.as_slice()).unwrap(),
        );
        assert!(
            a.status == Status::Inside && b.status == Status::Inside,
            "{x}"
        );
        assert!(
            (a.u - b.u).abs() <= 1e-9 * e.u_max(),
            "{x}: {} vs {}",
            a.u,
            b.u
        );
        assert_eq!(law.evaluate_sequential(x.as_slice()).unwrap(), b, "{x}");
        hits[b.region] += 1;
    }
    // The region most states fall in comes first (chosen on other seeded states than these).
    assert_eq!(
        hits.iter()
            .enumerate()
            .max_by_key(|(_, h)| **h)
            .map(|(r, _)| r),
        Some(1),
        "{hits:?}"
    );
    // Far outside: both use the LQR law of the same Q, R, saturated.
    let x = [0.9, -0.9];
    let (a, b) = (e.evaluate(&x).unwrap(), online.evaluate(&x).unwrap());
    let lqr = -(e.fallback()[0] * x[0] + e.fallback()[1] * x[1]);
    assert_eq!((a.status, b.status), (Status::Outside, Status::Outside));
    assert_eq!(
        (a.u, b.u),
        (lqr.clamp(-3000.0, 3000.0), lqr.clamp(-3000.0, 3000.0))
    );
}

#[test]
fn each_table_region_names_the_design_regions_it_is_the_union_of() {
    use suspctl_design::laws::empc::OnlineSettings;
    use suspctl_design::mpqp::{Leaves, TreeSettings};
    let e = b2_n5_t1();
    for leaves in [Leaves::Candidates, Leaves::Law] {
        let online = e
            .online(&OnlineSettings {
                tree: TreeSettings {
                    leaves,
                    ..TreeSettings::default()
                },
                ..OnlineSettings::default()
            })
            .unwrap();
        let j = online.mirror.expect("the benchmark is odd");
        let mut merged = 0;
        for x in sample_feasible(&e.condensed().problem, 2000, 12).unwrap() {
            let x = x.as_slice();
            let t = online.evaluate(x).unwrap().region;
            let d = e.evaluate(x).unwrap().region;
            // The table reports x_j < 0 by the region of -x; the design's region of x mirrors that one.
            let y: Vec<f64> = x.iter().map(|v| if x[j] < 0.0 { -v } else { *v }).collect();
            let dy = e.evaluate(&y).unwrap();
            let sources = online.design_regions(t);
            if leaves == Leaves::Candidates {
                assert!(
                    sources.contains(&dy.region),
                    "{x:?}: table {t} = {sources:?}, design {}",
                    dy.region
                );
            }
            // A law leaf reports a region of the law that holds there: each source has that law.
            for &r in &sources {
                let (k, c) = e.first_move(r - 1);
                let u = (c - k.dot(&nalgebra::DVector::from_column_slice(&y)))
                    .clamp(-e.u_max(), e.u_max());
                assert!(
                    (u - dy.u).abs() <= 1e-9 * e.u_max(),
                    "{leaves:?} {x:?}: region {r}"
                );
            }
            let dy = dy.region;
            if x[j] < 0.0 {
                assert_eq!(e.mirror(dy), Some(d), "{x:?}");
            }
            merged += usize::from(online.design_regions(t).len() > 1);
        }
        assert!(merged > 0, "some state lies in a merged region");
        assert!(online.design_regions(0).is_empty());
        assert!(online.design_regions(online.regions() + 1).is_empty());
    }
    assert_eq!(e.mirror(0), None);
    assert_eq!(e.mirror(e.solution().regions.len() + 1), None);
}

#[test]
fn the_half_with_fewest_rows_is_kept() {
    let k = dvector![1.0, 2.0];
    // [0, 1] x [-1, 1] and its mirror [-1, 0] x [-1, 1]: x1 >= 0 meets one (4 rows), x2 >= 0 both (8 rows).
    let right = square([0.0, -1.0], [1.0, 1.0], k.clone(), 0.5);
    let odd = Pwa {
        pieces: vec![
            square([-1.0, -1.0], [0.0, 1.0], k.clone(), -0.5),
            right.clone(),
        ],
    };
    let (axis, half) = odd.half().unwrap();
    assert_eq!((axis, half.pieces), (0, vec![right]));
    // A region about 0 meets every half.
    let centre = Pwa {
        pieces: vec![square([-1.0, -1.0], [1.0, 1.0], k, 0.0)],
    };
    assert_eq!(centre.half().unwrap().1.pieces.len(), 1);
    assert!(Pwa { pieces: vec![] }.half().is_err());
}

#[test]
fn bad_online_settings_are_named_and_a_higher_hot_share_tries_fewer_regions_first() {
    use suspctl_design::laws::empc::OnlineSettings;
    use suspctl_design::DesignError;
    let e = b2_n5_t1();
    let d = OnlineSettings::default();
    for (bad, name) in [
        (
            OnlineSettings {
                hot_share: 0.0,
                ..d
            },
            "hot_share",
        ),
        (
            OnlineSettings {
                hot_share: f64::NAN,
                ..d
            },
            "hot_share",
        ),
        (
            OnlineSettings {
                hot_samples: 0,
                ..d
            },
            "hot_samples",
        ),
        (
            OnlineSettings {
                order_samples: 0,
                ..d
            },
            "order_samples",
        ),
    ] {
        match e.online(&bad) {
            Err(DesignError::Invalid { name: got, .. }) => assert_eq!(got, name),
            other => panic!("{name}: {other:?}"),
        }
    }
    // The settings are used: a region holds at most all the states, so a share of 1 admits at most one hot region.
    let all = e
        .online(&OnlineSettings {
            hot_share: 1.0,
            hot_samples: 500,
            order_samples: 500,
            ..d
        })
        .unwrap();
    assert!(all.tree.hot <= 1 && e.online(&d).unwrap().tree.hot >= all.tree.hot);
}

#[test]
fn the_design_keeps_its_on_line_forms_by_settings_and_table_knobs_are_named() {
    use std::sync::Arc;
    use suspctl_design::laws::empc::{OnlineSettings, TableOptions};
    use suspctl_design::mpqp::Leaves;
    use suspctl_design::DesignError;
    let e = b2_n5_t1();
    assert_eq!(
        TableOptions::default().settings().unwrap(),
        OnlineSettings::default()
    );
    let knobs = |c: usize| TableOptions {
        tree_copies: Some(c),
        leaves: None,
    };
    // Few samples, so the builds are quick (they order rows, not decide the law).
    let quick = |o: TableOptions| OnlineSettings {
        hot_samples: 300,
        order_samples: 300,
        ..o.settings().unwrap()
    };
    let first = e.online(&quick(knobs(1))).unwrap();
    assert_eq!(first.settings.tree.copies, 1);
    // Asked again with equal settings: the form kept, not a new build.
    assert!(Arc::ptr_eq(&first, &e.online(&quick(knobs(1))).unwrap()));
    let law = TableOptions {
        tree_copies: None,
        leaves: Some(Leaves::from_name("law").unwrap()),
    };
    let law = e.online(&quick(law)).unwrap();
    assert!(law.laws && !first.laws && law.settings.tree.leaves == Leaves::Law);
    // A bounded number are kept: after enough other settings the first is built anew, to the same arrays.
    for c in 2..6 {
        e.online(&quick(knobs(c))).unwrap();
    }
    let again = e.online(&quick(knobs(1))).unwrap();
    assert!(!Arc::ptr_eq(&first, &again));
    assert_eq!(
        format!("{:?}", first.tables()),
        format!("{:?}", again.tables())
    );
    match knobs(0).settings() {
        Err(DesignError::Invalid { name, .. }) => assert_eq!(name, "tree_copies"),
        other => panic!("{other:?}"),
    }
    match Leaves::from_name("one") {
        Err(DesignError::Invalid { name, .. }) => assert_eq!(name, "leaves"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_law_leaf_tree_gives_each_state_its_law_and_checks_only_the_boundary() {
    use suspctl_design::mpqp::{Domain, Leaves, Tree, TreeSettings};
    // The pinwheel of five boxes in [0, 3]^2, with two laws shared: the
    // bottom and top rectangles (0, 2) one law, the side ones (1, 3) another.
    let boxes = [
        ([0.0, 0.0], [2.0, 1.0]),
        ([2.0, 0.0], [3.0, 2.0]),
        ([1.0, 2.0], [3.0, 3.0]),
        ([0.0, 1.0], [1.0, 3.0]),
        ([1.0, 1.0], [2.0, 2.0]),
    ];
    let gain = |r: usize| {
        if r == 4 {
            dvector![0.0, 0.0]
        } else {
            dvector![1.0 + (r % 2) as f64, 0.0]
        }
    };
    let law = Pwa {
        pieces: boxes
            .iter()
            .enumerate()
            .map(|(r, &(lo, hi))| square(lo, hi, gain(r), 0.0))
            .collect(),
    };
    let laws = law.laws(1e-12, &[3.0, 3.0]);
    assert_eq!(laws, vec![0, 1, 0, 1, 2]);
    // The feasible set is the square: its four sides, by hand.
    let mut facets = law.domain();
    facets.sort_by(|a, b| a.partial_cmp(b).unwrap());
    assert_eq!(
        facets,
        vec![
            (vec![-1.0, 0.0], 0.0),
            (vec![0.0, -1.0], 0.0),
            (vec![0.0, 1.0], 3.0),
            (vec![1.0, 0.0], 3.0)
        ]
    );
    let domain = Domain {
        facets,
        half: None,
        clip: None,
    };
    let (tree, rep) = Tree::build_laws(
        &law,
        0,
        &laws,
        &domain,
        &TreeSettings {
            leaves: Leaves::Law,
            ..TreeSettings::default()
        },
    )
    .unwrap();
    assert_eq!(
        (tree.kind, rep.max_leaf, rep.overlaps),
        (Leaves::Law, 1, 0),
        "{rep:?}"
    );
    // A candidate build is refused the law kind, by name.
    assert!(Tree::build_after(
        &law,
        0,
        &TreeSettings {
            leaves: Leaves::Law,
            ..TreeSettings::default()
        }
    )
    .unwrap_err()
    .to_string()
    .contains("leaves"));
    // Every leaf checks only sides of the square, at most the two of a corner.
    assert!(
        tree.checks
            .iter()
            .all(|c| c.len() <= 2 && c.iter().all(|f| domain.facets.contains(f))),
        "{:?}",
        tree.checks
    );
    // Brute force on a grid off every wall: the box holding x gives its law; outside, none.
    for i in 0..50 {
        for j in 0..50 {
            let x = [
                -1.0 + 5.0 * (i as f64 + 0.37) / 50.0,
                -1.0 + 5.0 * (j as f64 + 0.61) / 50.0,
            ];
            let truth = boxes
                .iter()
                .position(|(lo, hi)| (0..2).all(|k| lo[k] < x[k] && x[k] < hi[k]));
            let found = tree.locate(&law, &x);
            assert_eq!(found.map(|r| laws[r]), truth.map(|r| laws[r]), "{x:?}");
        }
    }
}

#[test]
fn a_law_leaf_on_a_many_sided_boundary_is_cut_until_its_check_is_short() {
    use nalgebra::DMatrix;
    use suspctl_design::mpqp::{Domain, Leaves, Tree, TreeSettings};
    // One law on a regular 16-gon of inradius 1: a single leaf would check
    // all 16 sides; cut through the middle, each part checks about half.
    let sides = 16;
    let angle = |k: usize| 2.0 * std::f64::consts::PI * k as f64 / sides as f64;
    let a = DMatrix::from_fn(sides, 2, |k, j| {
        if j == 0 {
            angle(k).cos()
        } else {
            angle(k).sin()
        }
    });
    let polytope = Polytope::new(a.clone(), DVector::from_element(sides, 1.0)).unwrap();
    let (centre, radius) = polytope.chebyshev(10.0).unwrap().unwrap();
    let law = Pwa {
        pieces: vec![Piece {
            polytope,
            gain: dvector![1.0, 0.0],
            offset: 0.0,
            centre,
            radius,
            sources: Vec::new(),
        }],
    };
    let domain = Domain {
        facets: law.domain(),
        half: None,
        clip: None,
    };
    assert_eq!(domain.facets.len(), sides);
    let (tree, rep) = Tree::build_laws(
        &law,
        0,
        &[0],
        &domain,
        &TreeSettings {
            leaves: Leaves::Law,
            ..TreeSettings::default()
        },
    )
    .unwrap();
    let longest = tree.checks.iter().map(Vec::len).max().unwrap();
    assert!(rep.nodes > 0 && longest <= 8, "{rep:?}: {longest} rows");
    // Brute force on a grid off every side: inside the 16-gon the law, outside none.
    for i in 0..60 {
        for j in 0..60 {
            let x = [
                -1.3 + 2.6 * (i as f64 + 0.37) / 60.0,
                -1.3 + 2.6 * (j as f64 + 0.61) / 60.0,
            ];
            let slack = (0..sides)
                .map(|k| a[(k, 0)] * x[0] + a[(k, 1)] * x[1] - 1.0)
                .fold(f64::MIN, f64::max);
            if slack.abs() < 1e-6 {
                continue;
            }
            assert_eq!(tree.locate(&law, &x), (slack < 0.0).then_some(0), "{x:?}");
        }
    }
}

#[test]
fn clipping_absorbs_saturated_regions_only_where_the_clamped_law_equals_them() {
    use suspctl_design::mpqp::{Domain, Leaves, Tree, TreeSettings};
    // Strips of [-1, 1] x [0, 1], u_max = 1: u = -1, then u = 2 x_1, then
    // u = +1. With the middle strip ending at 0.5, clamp(2 x_1) is the whole
    // law; ending at 0.4, it is not on [0.4, 0.5] (2 x_1 < 1 there).
    for (edge, one_leaf) in [(0.5, true), (0.4, false)] {
        let law = Pwa {
            pieces: vec![
                square([-1.0, 0.0], [-0.5, 1.0], dvector![0.0, 0.0], -1.0),
                square([-0.5, 0.0], [edge, 1.0], dvector![-2.0, 0.0], 0.0),
                square([edge, 0.0], [1.0, 1.0], dvector![0.0, 0.0], 1.0),
            ],
        };
        let laws = law.laws(1e-12, &[1.0, 1.0]);
        let build = |clip: Option<f64>| {
            Tree::build_laws(
                &law,
                0,
                &laws,
                &Domain {
                    facets: law.domain(),
                    half: None,
                    clip,
                },
                &TreeSettings {
                    leaves: Leaves::Law,
                    ..TreeSettings::default()
                },
            )
            .unwrap()
            .0
        };
        let (plain, clipped) = (build(None), build(Some(1.0)));
        assert!(plain.nodes.len() >= 2, "{edge}: {}", plain.nodes.len());
        assert_eq!(
            clipped.nodes.is_empty(),
            one_leaf,
            "{edge}: {}",
            clipped.nodes.len()
        );
        // Brute force off the walls: the clamped law of the region found is the strip's law.
        for i in 0..60 {
            for j in 0..7 {
                let x = [
                    -1.0 + 2.0 * (i as f64 + 0.37) / 60.0,
                    (j as f64 + 0.5) / 7.0,
                ];
                let truth = if x[0] < -0.5 {
                    -1.0
                } else if x[0] < edge {
                    2.0 * x[0]
                } else {
                    1.0
                };
                let r = clipped.locate(&law, &x).expect("inside");
                let u = law.pieces[r].value(&x).clamp(-1.0, 1.0);
                assert!((u - truth).abs() < 1e-12, "{edge} {x:?}: {u} vs {truth}");
            }
        }
    }
}

#[test]
fn the_law_leaf_table_gives_the_merged_law_and_agrees_with_the_sequential_search() {
    use suspctl_core::{Controller, Law, Mode, Status};
    use suspctl_design::export::{observer_gain, write_table, AlignedBytes, Float};
    use suspctl_design::laws::empc::OnlineSettings;
    use suspctl_design::mpqp::{Leaves, TreeSettings};
    let model = QuarterCar2::default();
    let e = b2_n5_t1();
    let (merged, merge) = e.merged().unwrap();
    let settings = OnlineSettings {
        tree: TreeSettings {
            leaves: Leaves::Law,
            ..TreeSettings::default()
        },
        ..OnlineSettings::default()
    };
    let online = e.online_of(merged, *merge, &settings).unwrap();
    assert!(
        online.laws && online.tree.max_leaf == 1 && online.tree.nodes > 0,
        "{:?}",
        online.tree
    );
    let law = online.law().unwrap();
    let u_max = e.u_max();
    // 10,000 seeded feasible states and one per lookup path: the merged
    // law (the design's, found by its own sequential search) within 1e-9 u_max.
    let paths = online.path_states().unwrap();
    let walks = paths.iter().filter(|p| p.leaf.is_some()).count();
    assert!(
        walks > online.tree.leaves / 2 && walks <= online.tree.leaves,
        "{walks} paths for {} leaves",
        online.tree.leaves
    );
    let feasible: Vec<Vec<f64>> = sample_feasible(&e.condensed().problem, 10_000, 31)
        .unwrap()
        .iter()
        .map(|x| x.iter().copied().collect())
        .collect();
    for x in feasible.iter().chain(paths.iter().map(|p| &p.x)) {
        let (_, u) = merged.evaluate(x).expect("feasible");
        let got = online.evaluate(x).unwrap();
        assert_eq!(got.status, Status::Inside, "{x:?}");
        assert!(
            (got.u - u.clamp(-u_max, u_max)).abs() <= 1e-9 * u_max,
            "{x:?}: {} vs {u}",
            got.u
        );
    }
    // 100,000 states in and around the box: the tree and the sequential
    // search give the same force and status (the region may be another of
    // the same law); the f32 table read back as well.
    let l = observer_gain(&model, None, None).unwrap();
    let blob = AlignedBytes::new(
        &write_table(&model, online.tables(), &l, Mode::Semiactive, Float::F32).unwrap(),
    );
    let ctl = Controller::<f32>::from_bytes(&blob).unwrap();
    assert!(ctl.header().tree.laws);
    let Law::PiecewiseAffine(law32) = *ctl.law() else {
        panic!("kind 3")
    };
    let mut rng = Rng::new(32);
    let (mut outside, mut inside, mut split32) = (0, 0, 0);
    for _ in 0..100_000 {
        let x: Vec<f64> = e
            .settings()
            .state_box
            .iter()
            .map(|b| 1.2 * b * rng.range(-1.0, 1.0))
            .collect();
        let (tree, seq) = (
            law.evaluate(&x).unwrap(),
            law.evaluate_sequential(&x).unwrap(),
        );
        assert_eq!(tree.status, seq.status, "{x:?}");
        assert!((tree.u - seq.u).abs() <= 1e-9 * u_max, "{x:?}");
        outside += usize::from(tree.status == Status::Outside);
        inside += usize::from(tree.status == Status::Inside);
        let x32: Vec<f32> = x.iter().map(|&v| v as f32).collect();
        let (t32, s32) = (
            law32.evaluate(&x32).unwrap(),
            law32.evaluate_sequential(&x32).unwrap(),
        );
        // In f32 the feasible set's facets and the regions' rows round apart
        // within an ulp of the boundary; inside both, one force to rounding.
        split32 += usize::from(t32.status != s32.status);
        assert!(
            t32.status != s32.status || (t32.u - s32.u).abs() <= 1e-5 * 3000.0,
            "{x:?}: {} vs {}",
            t32.u,
            s32.u
        );
    }
    assert!(
        outside > 1000 && inside > 1000,
        "both sides sampled: {inside} in, {outside} out"
    );
    assert!(
        split32 <= 10,
        "{split32} states of 100,000 on either side of the f32 boundary"
    );
}
