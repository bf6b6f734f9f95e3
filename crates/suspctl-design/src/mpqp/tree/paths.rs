//! A state on each path of the on-line lookup: the states that bound its
//! work.

use super::RADIUS_TOL;
use crate::mpqp::lp::Rows;
use crate::mpqp::region::chebyshev;

/// A state that takes one path of the on-line lookup
/// ([`crate::laws::empc::EmpcTables::path_states`]).
#[derive(Debug, Clone, PartialEq)]
pub struct PathState {
    /// The state, units of the law's state.
    pub x: Vec<f64>,
    /// The leaf the walk reaches (`None`: a hot region, found before the walk).
    pub leaf: Option<usize>,
    /// The region (0-based) the lookup returns: the one holding `x`, or a
    /// law leaf's region (of the law holding at `x`).
    pub region: usize,
    /// Radius of the ball about `x` inside the region (a law leaf: the
    /// feasible set) and the leaf's cell, units of x.
    pub radius: f64,
}

/// A state inside each path the on-line lookup of `law` can take to a
/// region: the Chebyshev centre of every hot
/// region, and of every leaf candidate within its leaf's cell (the cell
/// of the core's tree: the walk's node rows down to the leaf), where the
/// two share a ball of radius above 1e-9 (and, for a mirrored law, in
/// the half `x_j >= 0` it stores); of a law leaf, of its cell within its
/// facet checks. Over these states the lookup takes
/// every walk and, in every leaf, stops at every candidate in turn, the
/// earlier ones failing first: the paths that bound its work, which a
/// sample of states can miss (a long leaf's last candidates).
/// In leaf order, hot regions first.
pub(crate) fn path_states(law: &suspctl_core::PwaLaw<'_, f64>) -> Vec<PathState> {
    let (r, t) = (law.parts(), law.tree());
    let n = r.n;
    // Row reference `k` as `a' x <= b` (see `suspctl_core::Regions`).
    let oriented = |k: usize| -> (Vec<f64>, f64) {
        let s = if k & 1 == 1 { -1.0 } else { 1.0 };
        let p = &r.planes[(k >> 1) * (n + 1)..((k >> 1) + 1) * (n + 1)];
        (p[..n].iter().map(|v| s * v).collect(), s * p[n])
    };
    // A mirrored law is looked up at -x where x_j < 0: stay in x_j >= 0.
    let half: Option<(Vec<f64>, f64)> = r.mirror.map(|j| {
        (
            (0..n).map(|i| if i == j { -1.0 } else { 0.0 }).collect(),
            0.0,
        )
    });
    let centre = |region: usize, cell: &[(Vec<f64>, f64)]| -> Option<(Vec<f64>, f64)> {
        let (mut rows, mut g) = (Rows::new(n), Vec::new());
        let refs = r.starts[region] as usize..r.starts[region + 1] as usize;
        for (a, b) in refs
            .map(|k| oriented(r.rows.get(k)))
            .chain(cell.iter().cloned())
            .chain(half.clone())
        {
            rows.push(&a);
            g.push(b);
        }
        chebyshev(&rows, &g, &vec![0.0; n], 1.0).filter(|(_, rad)| *rad > RADIUS_TOL)
    };
    let mut out: Vec<PathState> = (0..t.hot)
        .filter_map(|region| {
            centre(region, &[]).map(|(x, radius)| PathState {
                x,
                leaf: None,
                region,
                radius,
            })
        })
        .collect();
    let count = t.nodes.len();
    // Every node's cell, depth first; a child code `c >= count` is leaf `c - count`.
    let (mut stack, mut leaves) = if count == 0 {
        (Vec::new(), vec![(0, Vec::new())])
    } else {
        (vec![(0usize, Vec::new())], Vec::new())
    };
    while let Some((i, cell)) = stack.pop() {
        let (a, b) = oriented(t.nodes.get(i));
        let right = (a.iter().map(|v| -v).collect::<Vec<f64>>(), -b);
        for (c, row) in [(t.children[2 * i], (a, b)), (t.children[2 * i + 1], right)] {
            let mut cell = cell.clone();
            cell.push(row);
            let c = c as usize;
            if c < count {
                stack.push((c, cell));
            } else {
                leaves.push((c - count, cell));
            }
        }
    }
    leaves.sort_by_key(|(l, _)| *l);
    for (l, mut cell) in leaves {
        let entries = t.starts[l] as usize..t.starts[l + 1] as usize;
        if t.laws {
            // One path: the walk, then every facet check passing.
            let Some(region) = entries.clone().next().map(|e| t.regions.get(e)) else {
                continue;
            };
            cell.extend(entries.skip(1).map(|e| oriented(t.regions.get(e))));
            let (mut rows, mut g) = (Rows::new(n), Vec::new());
            for (a, b) in cell.iter().chain(half.iter()) {
                rows.push(a);
                g.push(*b);
            }
            let ball =
                chebyshev(&rows, &g, &vec![0.0; n], 1.0).filter(|(_, rad)| *rad > RADIUS_TOL);
            out.extend(ball.map(|(x, radius)| PathState {
                x,
                leaf: Some(l),
                region,
                radius,
            }));
            continue;
        }
        for e in entries {
            let region = t.regions.get(e);
            out.extend(centre(region, &cell).map(|(x, radius)| PathState {
                x,
                leaf: Some(l),
                region,
                radius,
            }));
        }
    }
    out
}
