//! What a participant's ledger says was applied (`DATA/server/ledger/ID.csv`, read and written
//! by `store`): each upload's key and content hash, the ticks received per trial, the trials
//! ended.

use std::collections::HashMap;

/// One participant's applied uploads, as the ledger holds them.
#[derive(Debug, Default)]
pub(super) struct Ledger {
    /// Key -> content hash.
    pub(super) done: HashMap<String, String>,
    /// Ticks received per (run, trial).
    pub(super) ticks: HashMap<(String, u32), u32>,
    /// Trials whose row arrived, per run.
    pub(super) ended: HashMap<(String, u32), ()>,
    /// Trials started, every attempt (parts set aside included): the bound counts them.
    pub(super) started: u64,
    /// Bytes written into the participant's folder (parts set aside included).
    pub(super) bytes: u64,
}

impl Ledger {
    /// An applied upload's bytes, and the trial it started.
    pub(super) fn note_bytes(&mut self, key: &str, bytes: u64) {
        self.bytes += bytes;
        if key.starts_with("started/") {
            self.started += 1;
        }
    }

    pub(super) fn note_done(&mut self, key: &str, hash: &str, count: u32) {
        self.done.insert(key.to_string(), hash.to_string());
        let parts: Vec<&str> = key.split('/').collect();
        match parts.as_slice() {
            ["steps", run, trial, from] => {
                if let (Ok(t), Ok(f)) = (trial.parse::<u32>(), from.parse::<u32>()) {
                    let e = self.ticks.entry(((*run).to_string(), t)).or_default();
                    *e = (*e).max(f + count);
                }
            }
            ["trial", run, trial] => {
                if let Ok(t) = trial.parse::<u32>() {
                    self.ended.insert(((*run).to_string(), t), ());
                }
            }
            // The part moved aside with everything uploaded to it: its restart uploads to a
            // new folder of the same name, trial numbers from the first again.
            ["aside", part, _] => {
                let part = *part;
                let of_part = |k: &str| {
                    let mut f = k.split('/');
                    matches!(f.next(), Some("open" | "started" | "steps" | "trial"))
                        && f.next() == Some(part)
                };
                self.done.retain(|k, _| !of_part(k));
                self.ticks.retain(|(run, _), _| run != part);
                self.ended.retain(|(run, _), ()| run != part);
            }
            _ => {}
        }
    }
}

