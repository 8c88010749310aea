//! Which demonstrations and which of their control steps train, and which are held out.
//!
//! `shots` demonstrations per task (the lowest seeds) train; the next recorded
//! demonstration of each task, if any, is held out whole. Without one (the 1-shot setting),
//! every `round(1 / heldout_fraction)`-th one-chunk block of each training episode is held
//! out instead ([`block_is_heldout`]): an optimistic signal, since the held-out blocks sit
//! between training blocks.

use crate::learn::demo::Episode;
use nsvla_support::hash::fnv1a;
use std::collections::BTreeMap;

/// Training and held-out episodes.
pub struct Split<'a> {
    pub train: Vec<&'a Episode>,
    pub heldout: Vec<&'a Episode>,
    /// With no held-out episode: every tenth H-step block of training episodes is held out.
    pub block_heldout: bool,
}

/// Length of a held-out block in control steps, in chunks of H (see [`block_is_heldout`]).
pub const HELDOUT_BLOCK_CHUNKS: usize = 1;

/// Which control steps of an episode a row set takes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepSelection {
    All,
    /// The steps outside the held-out blocks (training rows of a block split).
    OutsideHeldoutBlocks {
        fraction: f64,
    },
    /// The steps inside the held-out blocks.
    InsideHeldoutBlocks {
        fraction: f64,
    },
}

impl StepSelection {
    /// Whether control step `t` of an episode (block phase `key`) is taken, with chunk
    /// horizon `h`.
    pub fn takes(self, t: usize, h: usize, key: u64) -> bool {
        match self {
            StepSelection::All => true,
            StepSelection::OutsideHeldoutBlocks { fraction } => {
                !block_is_heldout(t, h, key, fraction)
            }
            StepSelection::InsideHeldoutBlocks { fraction } => {
                block_is_heldout(t, h, key, fraction)
            }
        }
    }
}

/// The per-episode phase of the held-out blocks: a hash of its suite, task and seed.
pub fn block_key(ep: &Episode) -> u64 {
    fnv1a(format!("{}|{}|{}", ep.suite, ep.task, ep.seed).as_bytes())
}

pub fn split(episodes: &[Episode], shots: usize, heldout_fraction: f64) -> Split<'_> {
    let mut by_task: BTreeMap<(&str, &str), Vec<&Episode>> = BTreeMap::new();
    for e in episodes {
        by_task
            .entry((e.suite.as_str(), e.task.as_str()))
            .or_default()
            .push(e);
    }
    let mut train = Vec::new();
    let mut heldout = Vec::new();
    for eps in by_task.values_mut() {
        eps.sort_by_key(|e| e.seed); // stable: file order breaks ties
        train.extend(eps.iter().take(shots));
        heldout.extend(eps.iter().skip(shots).take(1));
    }
    let block_heldout = heldout.is_empty() && heldout_fraction > 0.0;
    Split {
        train,
        heldout,
        block_heldout,
    }
}

impl<'a> Split<'a> {
    /// The step selections of the training rows and of the held-out rows (`None`: nothing
    /// is held out).
    pub fn selections(&self, fraction: f64) -> (StepSelection, Option<StepSelection>) {
        if self.block_heldout {
            (
                StepSelection::OutsideHeldoutBlocks { fraction },
                Some(StepSelection::InsideHeldoutBlocks { fraction }),
            )
        } else if self.heldout.is_empty() {
            (StepSelection::All, None)
        } else {
            (StepSelection::All, Some(StepSelection::All))
        }
    }

    /// The episodes the held-out rows come from: the training episodes themselves under a
    /// block split. The pointer's rollout accuracy is measured on them.
    pub fn heldout_source(&self) -> Vec<&'a Episode> {
        if self.block_heldout {
            self.train.clone()
        } else {
            self.heldout.clone()
        }
    }

    /// Hash of the training data that determines the run (episode identities and lengths,
    /// the split) together with the config's fingerprint.
    pub fn fingerprint(&self, config_fingerprint: &str) -> String {
        let mut s = String::new();
        for (tag, eps) in [("t", &self.train), ("h", &self.heldout)] {
            for e in eps {
                let first = e.steps.first().map(|s| s.action).unwrap_or_default();
                let last = e.steps.last().map(|s| s.action).unwrap_or_default();
                s.push_str(&format!(
                    "{tag}|{}|{}|{}|{}|{:?}|{:?};",
                    e.suite,
                    e.task,
                    e.seed,
                    e.steps.len(),
                    first,
                    last
                ));
            }
        }
        s.push_str(config_fingerprint);
        format!("{:016x}", fnv1a(s.as_bytes()))
    }
}

/// Whether control step `t` of an episode lies in a held-out block: blocks are one chunk
/// (`h` steps) long, every `round(1 / fraction)`-th block is held out, and the phase is
/// shifted per episode (by `key`, a hash of its task and seed) so that short episodes
/// (LIBERO demonstrations are 40-120 steps here) still contribute held-out rows.
pub(super) fn block_is_heldout(t: usize, h: usize, key: u64, fraction: f64) -> bool {
    let period = (1.0 / fraction).round().max(2.0) as usize;
    let block = t / (h.max(1) * HELDOUT_BLOCK_CHUNKS);
    (block + (key % period as u64) as usize) % period == period - 1
}
