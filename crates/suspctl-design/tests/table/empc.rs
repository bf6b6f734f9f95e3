//! Explicit MPC tables (kind 3): the design's law bit for bit, every broken
//! tree or pool rejected with its reason, and a state on every lookup path.

use crate::{empc_online, model_of};
use suspctl_core::table::TableError;
use suspctl_core::{Controller, Mode};
use suspctl_design::export::{observer_gain, write_table, AlignedBytes, Float, LawTables};
use suspctl_design::laws::empc::{design_empc, EmpcSettings, OnlineSettings, Terminal};
use suspctl_design::QuarterCar2;

#[test]
fn explicit_mpc_tables_give_the_design_law_bit_for_bit_in_f64() {
    for (order, online) in empc_online() {
        let model = model_of(*order);
        let l = observer_gain(model.as_ref(), None, None).unwrap();
        let (b64, b32) = (
            write_table(
                model.as_ref(),
                online.tables(),
                &l,
                Mode::Semiactive,
                Float::F64,
            )
            .unwrap(),
            write_table(
                model.as_ref(),
                online.tables(),
                &l,
                Mode::Semiactive,
                Float::F32,
            )
            .unwrap(),
        );
        let (buf64, buf32) = (AlignedBytes::new(&b64), AlignedBytes::new(&b32));
        let (c64, c32) = (
            Controller::<f64>::from_bytes(&buf64).unwrap(),
            Controller::<f32>::from_bytes(&buf32).unwrap(),
        );
        let hd = c64.header();
        assert_eq!(
            (
                hd.regions,
                hd.tree.nodes,
                hd.tree.leaves,
                hd.tree.hyperplanes,
                hd.tree.mirror
            ),
            (
                online.regions(),
                online.tree.nodes,
                online.tree.leaves,
                online.hyperplanes(),
                online.mirror
            )
        );
        let mut rng = suspctl_design::Rng::new(5);
        let scale = if *order == 2 { 0.3 } else { 0.05 };
        for _ in 0..2000 {
            let x: Vec<f64> = (0..*order).map(|_| rng.range(-scale, scale)).collect();
            let e = online.evaluate(&x).unwrap();
            assert_eq!(c64.law().evaluate(&x).unwrap(), e, "{x:?}");
            // f32: the same law to float rounding (the law is continuous inside).
            let x32: Vec<f32> = x.iter().map(|&v| v as f32).collect();
            let e32 = c32.law().evaluate(&x32).unwrap();
            assert!(
                (f64::from(e32.u) - e.u).abs() <= 1e-3 * 3000.0 && e32.status == e.status,
                "{x:?}: {e32:?} vs {e:?}"
            );
        }
    }
}

/// The arrays of a kind-3 table that a corruption replaces; the others
/// stay the design's.
#[derive(Clone, Copy)]
struct TreeArrays<'a> {
    rows: &'a [u32],
    hot_rows: &'a [f64],
    nodes: &'a [u32],
    children: &'a [u32],
    leaf_starts: &'a [u32],
    leaf_regions: &'a [u32],
    hot: usize,
    mirror: Option<usize>,
}

impl<'a> TreeArrays<'a> {
    /// The arrays of `law` (kind 3).
    fn of(law: LawTables<'a>) -> Self {
        let LawTables::PiecewiseAffine {
            rows,
            hot_rows,
            nodes,
            children,
            leaf_starts,
            leaf_regions,
            hot,
            mirror,
            ..
        } = law
        else {
            panic!("kind 3")
        };
        Self {
            rows,
            hot_rows,
            nodes,
            children,
            leaf_starts,
            leaf_regions,
            hot,
            mirror,
        }
    }

    /// `law` (kind 3) with these arrays in place of its own.
    fn in_law(self, law: LawTables<'a>) -> LawTables<'a> {
        let LawTables::PiecewiseAffine {
            starts,
            planes,
            gains,
            affine,
            fallback,
            laws,
            ..
        } = law
        else {
            panic!("kind 3")
        };
        LawTables::PiecewiseAffine {
            starts,
            planes,
            rows: self.rows,
            hot_rows: self.hot_rows,
            gains,
            affine,
            fallback,
            nodes: self.nodes,
            children: self.children,
            leaf_starts: self.leaf_starts,
            leaf_regions: self.leaf_regions,
            hot: self.hot,
            mirror: self.mirror,
            laws,
        }
    }
}

/// Corrupted copies of a tree's arrays: each keeps the sizes (so the
/// checksum is valid) and breaks one rule.
struct Broken {
    cycle: Vec<u32>,
    beyond: Vec<u32>,
    no_region: Vec<u32>,
    unordered: Vec<u32>,
    node_off_pool: Vec<u32>,
    row_off_pool: Vec<u32>,
    hot_off_pool: Vec<f64>,
}

impl Broken {
    /// The corruptions of `t`, a table of `regions` regions over a pool of
    /// `hyperplanes` hyperplanes.
    fn of(t: TreeArrays<'_>, regions: usize, hyperplanes: usize) -> Self {
        let count = t.nodes.len() as u32;
        let leaves = t.leaf_starts.len() as u32 - 1;
        let no_plane = 2 * hyperplanes as u32;
        let changed = |v: &[u32], at: usize, to: u32| {
            let mut v = v.to_vec();
            v[at] = to;
            v
        };
        let unordered = {
            let mut s = t.leaf_starts.to_vec();
            s.swap(1, 2);
            if s[1] == s[2] {
                s[1] += 1;
            }
            s
        };
        let hot_off_pool = {
            let mut v = t.hot_rows.to_vec();
            v[1] *= 1.0 + 4.0 * f64::EPSILON;
            v
        };
        Self {
            cycle: changed(t.children, 3, 0),
            beyond: changed(t.children, 0, count + leaves),
            no_region: changed(t.leaf_regions, 0, regions as u32),
            unordered,
            node_off_pool: changed(t.nodes, 0, no_plane),
            row_off_pool: changed(t.rows, 0, no_plane + 1),
            hot_off_pool,
        }
    }

    /// One table per rule: what is broken, the start of the reason the
    /// reader gives, and `sound` with that corruption.
    fn each_rule<'a>(
        &'a self,
        sound: TreeArrays<'a>,
    ) -> [(&'static str, &'static str, TreeArrays<'a>); 6] {
        [
            (
                "cycle",
                "search tree",
                TreeArrays {
                    children: &self.cycle,
                    ..sound
                },
            ),
            (
                "child out of range",
                "search tree",
                TreeArrays {
                    children: &self.beyond,
                    ..sound
                },
            ),
            (
                "leaf names no region",
                "search tree",
                TreeArrays {
                    leaf_regions: &self.no_region,
                    ..sound
                },
            ),
            (
                "leaf ranges out of order",
                "search tree",
                TreeArrays {
                    leaf_starts: &self.unordered,
                    ..sound
                },
            ),
            (
                "node names no hyperplane",
                "search tree",
                TreeArrays {
                    nodes: &self.node_off_pool,
                    ..sound
                },
            ),
            (
                "row names no hyperplane",
                "regions",
                TreeArrays {
                    rows: &self.row_off_pool,
                    ..sound
                },
            ),
        ]
    }
}

#[test]
fn explicit_mpc_tables_with_a_broken_tree_are_rejected_with_a_reason() {
    let (order, online) = &empc_online()[1];
    let model = model_of(*order);
    let l = observer_gain(model.as_ref(), None, None).unwrap();
    let law = online.tables();
    let LawTables::PiecewiseAffine { starts, planes, .. } = law else {
        panic!("kind 3")
    };
    let sound = TreeArrays::of(law);
    let broken = Broken::of(sound, starts.len() - 1, planes.len() / (order + 1));
    let read = |t: TreeArrays<'_>| {
        let bytes = write_table(
            model.as_ref(),
            t.in_law(law),
            &l,
            Mode::Semiactive,
            Float::F64,
        );
        let buf = AlignedBytes::new(&bytes.unwrap());
        Controller::<f64>::from_bytes(&buf).map(|c| *c.header())
    };
    assert!(
        sound.hot > 0 && sound.hot_rows[1] != 0.0,
        "the benchmark has hot regions"
    );
    let off_pool = TreeArrays {
        hot_rows: &broken.hot_off_pool,
        ..sound
    };
    match read(off_pool) {
        Err(TableError::BadValue(reason)) => assert!(reason.starts_with("hot rows"), "{reason}"),
        other => panic!("hot rows off the pool: {other:?}"),
    }
    for (what, why, t) in broken.each_rule(sound) {
        match read(t) {
            Err(TableError::BadValue(reason)) => {
                assert!(reason.starts_with(why), "{what}: {reason}")
            }
            other => panic!("{what}: {other:?}"),
        }
    }
    // More regions tried before the walk than there are, or a mirror axis past n: the header is inconsistent.
    let too_hot = TreeArrays {
        hot: starts.len(),
        ..sound
    };
    assert_eq!(
        read(too_hot).err(),
        Some(TableError::BadDimensions),
        "hot regions beyond the table"
    );
    let mirror_past_n = TreeArrays {
        mirror: Some(*order),
        ..sound
    };
    assert_eq!(
        read(mirror_past_n).err(),
        Some(TableError::BadDimensions),
        "mirror axis beyond the state"
    );
}

#[test]
fn a_law_leaf_table_with_a_broken_leaf_is_rejected_and_a_sound_one_read_back() {
    use suspctl_design::mpqp::{Leaves, TreeSettings};
    let model = QuarterCar2::default();
    let settings = OnlineSettings {
        tree: TreeSettings {
            leaves: Leaves::Law,
            ..TreeSettings::default()
        },
        ..OnlineSettings::default()
    };
    let online = design_empc(
        &model,
        &EmpcSettings::benchmark(&model, 5, Terminal::LqrInvariant),
        &mut |_| {},
    )
    .unwrap()
    .online(&settings)
    .unwrap();
    let l = observer_gain(&model, None, None).unwrap();
    let suspctl_design::export::LawTables::PiecewiseAffine {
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
        hot,
        mirror,
        laws,
    } = online.tables()
    else {
        panic!("kind 3")
    };
    assert!(laws);
    let table = |leaf_regions: &[u32]| {
        let law = suspctl_design::export::LawTables::PiecewiseAffine {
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
            hot,
            mirror,
            laws,
        };
        AlignedBytes::new(&write_table(&model, law, &l, Mode::Semiactive, Float::F64).unwrap())
    };
    let sound = table(leaf_regions);
    assert!(
        Controller::<f64>::from_bytes(&sound)
            .unwrap()
            .header()
            .tree
            .laws
    );
    // A leaf with a region and a check: break each.
    let leaf = (0..leaf_starts.len() - 1)
        .find(|&j| leaf_starts[j + 1] - leaf_starts[j] >= 2)
        .expect("a leaf that checks a facet");
    let at = leaf_starts[leaf] as usize;
    let no_region = {
        let mut r = leaf_regions.to_vec();
        r[at] = starts.len() as u32 - 1;
        r
    };
    let no_plane = {
        let mut r = leaf_regions.to_vec();
        r[at + 1] = 2 * (planes.len() / 3) as u32;
        r
    };
    for (what, broken) in [
        ("law leaf names no region", no_region),
        ("check names no hyperplane", no_plane),
    ] {
        match Controller::<f64>::from_bytes(&table(&broken)) {
            Err(TableError::BadValue(reason)) => {
                assert!(reason.starts_with("search tree"), "{what}: {reason}")
            }
            other => panic!("{what}: {other:?}"),
        }
    }
}

#[test]
fn every_lookup_path_has_a_state_the_lookup_finds_there() {
    for (order, online) in empc_online() {
        let law = online.law().unwrap();
        let (parts, tree) = (law.parts(), law.tree());
        let n = *order;
        // The walk written plainly from the table's arrays: a node's row
        // reference `r` names plane `r / 2`, `a' x <= b` (r even) or `>= b`
        // (r odd) holding to the left.
        let leaf_of = |x: &[f64]| -> usize {
            let count = tree.nodes.len();
            let mut i = 0;
            while i < count {
                let r = tree.nodes.get(i);
                let p = &parts.planes[(r / 2) * (n + 1)..(r / 2 + 1) * (n + 1)];
                let s: f64 = p[..n].iter().zip(x).map(|(a, v)| a * v).sum::<f64>() - p[n];
                let left = if r % 2 == 0 { s <= 0.0 } else { s >= 0.0 };
                i = tree.children[2 * i + usize::from(!left)] as usize;
            }
            i - count
        };
        let states = online.path_states().unwrap();
        // Every stored region is on some path; a leaf entry meets its cell
        // in a ball, but for a mirrored law perhaps only where x_j < 0 (not looked up there).
        let mut reached = vec![false; law.regions()];
        states.iter().for_each(|s| reached[s.region] = true);
        assert!(
            reached.iter().all(|&r| r),
            "order {n}: unreached {:?}",
            (0..law.regions())
                .filter(|&i| !reached[i])
                .collect::<Vec<_>>()
        );
        assert!(states.len() <= tree.hot + tree.regions.len());
        for s in &states {
            match s.leaf {
                None => assert!(s.region < tree.hot),
                Some(l) => {
                    assert_eq!(leaf_of(&s.x), l, "{s:?}");
                    let mut listed = (tree.starts[l] as usize..tree.starts[l + 1] as usize)
                        .map(|e| tree.regions.get(e));
                    assert!(listed.any(|r| r == s.region), "{s:?}");
                }
            }
            let e = law.evaluate(&s.x).unwrap();
            assert_eq!(
                (e.region, e.status),
                (s.region + 1, suspctl_core::Status::Inside),
                "{s:?}"
            );
            assert_eq!(law.evaluate_sequential(&s.x).unwrap(), e, "{s:?}");
        }
    }
}
