//! How the on-line form is built ([`OnlineSettings`], [`TableOptions`]),
//! and the forms an [`Empc`](crate::laws::empc::Empc) has made.

use super::EmpcTables;
use crate::mpqp::{Leaves, TreeSettings};
use crate::Result;
use std::sync::{Arc, Mutex};

/// How [`Empc::online`](crate::laws::empc::Empc::online) builds the on-line form: the search tree, and the
/// seeded feasible states that pick the regions tried before the walk and
/// order what a lookup tries. Every field has its default in
/// [`OnlineSettings::default`]; [`OnlineSettings::check`] names a bad one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OnlineSettings {
    /// The search tree ([`TreeSettings`]).
    pub tree: TreeSettings,
    /// Seeded feasible states that pick the regions tried first. Default 20,000.
    pub hot_samples: usize,
    /// Seed of those states (not the benchmarks' seeds, so they time other states). Default 0x7ee.
    pub hot_seed: u64,
    /// Share of those states a region must hold to be tried before the
    /// tree walk, in (0, 1]. Default a fiftieth, so at most fifty regions
    /// are. On SIMD targets their rows are checked in lanes, so a region
    /// this likely saves more walks than its rows cost the states that miss
    /// it (the measurement is in `benches/RESULTS.md`).
    pub hot_share: f64,
    /// Seeded feasible states that order each leaf's candidates and each region's rows. Default 100,000.
    pub order_samples: usize,
    /// Seed of those states. Default 0x0de7.
    pub order_seed: u64,
}

impl Default for OnlineSettings {
    fn default() -> Self {
        Self {
            tree: TreeSettings::default(),
            hot_samples: 20_000,
            hot_seed: 0x7ee,
            hot_share: 0.02,
            order_samples: 100_000,
            order_seed: 0x0de7,
        }
    }
}

/// The table knobs a caller gives where a table is made (Python's
/// `online`, `to_bytes`, `export_rust`); `None` keeps the default of
/// [`OnlineSettings::default`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct TableOptions {
    /// [`TreeSettings::copies`]: leaf entries per region (>= 1).
    pub tree_copies: Option<usize>,
    /// [`TreeSettings::leaves`]: candidate lists or one law per leaf.
    pub leaves: Option<Leaves>,
}

impl TableOptions {
    /// The default on-line settings with these knobs applied, or an error
    /// naming `tree_copies` if it is 0.
    pub fn settings(&self) -> Result<OnlineSettings> {
        if self.tree_copies == Some(0) {
            return Err(crate::DesignError::Invalid {
                name: "tree_copies",
                reason: "must be at least 1, got 0".into(),
            });
        }
        let d = OnlineSettings::default();
        Ok(OnlineSettings {
            tree: TreeSettings {
                copies: self.tree_copies.unwrap_or(d.tree.copies),
                leaves: self.leaves.unwrap_or(d.tree.leaves),
                ..d.tree
            },
            ..d
        })
    }
}

impl OnlineSettings {
    /// These settings, or an error naming the first bad field (the tree's
    /// are [`Tree::build`](crate::mpqp::Tree::build)'s to check).
    pub fn check(&self) -> Result<&Self> {
        let bad = |name: &'static str, reason: &str| {
            Err(crate::DesignError::Invalid {
                name,
                reason: reason.into(),
            })
        };
        if self.hot_samples == 0 {
            return bad("hot_samples", "must be at least 1");
        }
        if self.order_samples == 0 {
            return bad("order_samples", "must be at least 1");
        }
        if !(self.hot_share > 0.0 && self.hot_share <= 1.0) {
            return bad("hot_share", "must be in (0, 1]");
        }
        Ok(self)
    }
}

/// The on-line forms an [`Empc`](crate::laws::empc::Empc) has made, by settings: the last
/// [`Forms::KEPT`], so a sweep over settings holds a bounded amount.
#[derive(Debug, Default)]
pub(in crate::laws::empc) struct Forms(Mutex<Vec<(OnlineSettings, Arc<EmpcTables>)>>);

impl Clone for Forms {
    fn clone(&self) -> Self {
        Self(Mutex::new(self.lock().clone()))
    }
}

impl Forms {
    /// How many forms are kept.
    pub(super) const KEPT: usize = 4;

    /// The list; a panic in another holder cannot leave it half-written (a push or a remove).
    pub(super) fn lock(&self) -> std::sync::MutexGuard<'_, Vec<(OnlineSettings, Arc<EmpcTables>)>> {
        self.0
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }
}
