//! Law-leaf trees: each leaf holds one law and checks only the feasible
//! set's facets, clipping, and their tables.

use crate::{b2_n5_t1, square};
use nalgebra::{dvector, DVector};
use suspctl_design::geometry::Polytope;
use suspctl_design::mpqp::{sample_feasible, Piece, Pwa};
use suspctl_design::{QuarterCar2, Rng};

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
