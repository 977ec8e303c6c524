//! The study protocol (SPEC 8) as a state machine, used by the headless runner and the game.
//!
//! Training (User Only) until `training_successes_in_a_row` successes in a row or
//! `training_minutes` of wall time at the scene's pace; `data_collection_trials` recorded User
//! Only trials (the Individual model's data); then User Only, Individual, General and Expert x
//! `trials_per_condition` each, in the order of the participant's row of a balanced Latin square;
//! then Online x `online_trials`.

use crate::config::Condition;

use crate::config::protocol::ProtocolConfig;
pub use crate::state::Phase;

/// A balanced Latin square (Williams design) of order `n`: row `r` is the order for participant
/// `r mod n`. For even `n` every condition follows every other exactly once across the rows; for
/// odd `n` the mirrored rows are appended (2n rows) to get the same balance.
pub fn latin_square(n: usize) -> Vec<Vec<usize>> {
    if n == 0 {
        return vec![];
    }
    // First row 0, 1, n-1, 2, n-2, ...
    let mut first = Vec::with_capacity(n);
    let (mut lo, mut hi) = (0usize, n);
    for j in 0..n {
        if j % 2 == 0 {
            first.push(lo);
            lo += 1;
        } else {
            hi -= 1;
            first.push(hi);
        }
    }
    let mut rows: Vec<Vec<usize>> = (0..n)
        .map(|r| first.iter().map(|&c| (c + r) % n).collect())
        .collect();
    if n % 2 == 1 {
        let mirrored: Vec<Vec<usize>> = rows
            .iter()
            .map(|r| r.iter().rev().copied().collect())
            .collect();
        rows.extend(mirrored);
    }
    rows
}

/// How much of a run a protocol has been told: trials and ticks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Fed {
    pub trials: u32,
    pub ticks: u64,
}

/// One participant's session.
#[derive(Debug, Clone, PartialEq)]
pub struct Protocol {
    pub cfg: ProtocolConfig,
    /// The block order: indices into `cfg.conditions`.
    pub order: Vec<usize>,
    pub phase: Phase,
    /// Trials done in the current phase.
    pub in_phase: u32,
    successes_in_a_row: u32,
    training_ticks: u64,
    max_training_ticks: u64,
}

/// Where a protocol session starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// At the first training trial (or the data collection, when the scene has no training).
    Introduction,
    /// At the first block: the introduction was run before (`mbsc study`'s second variant,
    /// the game's "Run protocol" for a participant whose introduction is recorded).
    Conditions,
}

impl Protocol {
    /// Participant `index`'s session from the start; `ticks_per_second` converts the
    /// training time limit.
    pub fn new(cfg: ProtocolConfig, index: usize, ticks_per_second: f64) -> Self {
        Self::at(cfg, index, ticks_per_second, Stage::Introduction)
    }

    /// Participant `index`'s session from `stage`.
    pub fn at(cfg: ProtocolConfig, index: usize, ticks_per_second: f64, stage: Stage) -> Self {
        let square = latin_square(cfg.conditions.len());
        let order = square[index % square.len()].clone();
        let max_training_ticks = (cfg.training_minutes * 60.0 * ticks_per_second).round() as u64;
        let mut p = Self {
            cfg,
            order,
            phase: Phase::Training,
            in_phase: 0,
            successes_in_a_row: 0,
            training_ticks: 0,
            max_training_ticks,
        };
        if p.max_training_ticks == 0 || p.cfg.training_successes_in_a_row == 0 {
            p.phase = Phase::DataCollection;
        }
        if stage == Stage::Conditions {
            p.phase = if p.order.is_empty() {
                Phase::Online
            } else {
                Phase::Block(0)
            };
        }
        p
    }

    /// Participant `index`'s session from `stage`, told of the trials already flown in it
    /// (success and ticks each, in the order flown, those the protocol counts): where a
    /// recorded session stands, for a page that goes on with it (`session::going_on`).
    pub fn replayed(
        cfg: ProtocolConfig,
        index: usize,
        ticks_per_second: f64,
        stage: Stage,
        flown: &[(bool, u64)],
    ) -> Self {
        let mut p = Self::at(cfg, index, ticks_per_second, stage);
        for &(success, ticks) in flown {
            p.record(success, ticks);
        }
        p
    }

    /// The condition of the next trial (`None` when finished).
    pub fn condition(&self) -> Option<Condition> {
        match self.phase {
            Phase::Training | Phase::DataCollection => Some(Condition::UserOnly),
            Phase::Block(k) => Some(self.cfg.conditions[self.order[k]]),
            Phase::Online => Some(Condition::Online),
            Phase::Finished => None,
        }
    }

    /// The block order as conditions.
    pub fn block_conditions(&self) -> Vec<Condition> {
        self.order.iter().map(|&i| self.cfg.conditions[i]).collect()
    }

    /// Records a finished trial of `ticks` ticks; returns true when the phase changed.
    pub fn record(&mut self, success: bool, ticks: u64) -> bool {
        self.in_phase += 1;
        let next = match self.phase {
            Phase::Training => {
                self.training_ticks += ticks;
                self.successes_in_a_row = if success {
                    self.successes_in_a_row + 1
                } else {
                    0
                };
                (self.successes_in_a_row >= self.cfg.training_successes_in_a_row
                    || self.training_ticks >= self.max_training_ticks)
                    .then_some(Phase::DataCollection)
            }
            Phase::DataCollection => {
                (self.in_phase >= self.cfg.data_collection_trials).then_some(self.after_data())
            }
            Phase::Block(k) => {
                (self.in_phase >= self.cfg.trials_per_condition).then(|| self.after_block(k))
            }
            Phase::Online => (self.in_phase >= self.cfg.online_trials).then_some(Phase::Finished),
            Phase::Finished => None,
        };
        match next {
            Some(p) => {
                self.phase = p;
                self.in_phase = 0;
                // Skip empty phases.
                if matches!(p, Phase::Block(_)) && self.cfg.trials_per_condition == 0 {
                    self.phase = if self.cfg.online_trials == 0 {
                        Phase::Finished
                    } else {
                        Phase::Online
                    };
                }
                if p == Phase::Online && self.cfg.online_trials == 0 {
                    self.phase = Phase::Finished;
                }
                true
            }
            None => false,
        }
    }

    /// Records the trial that ended if the run's `trials_done` moved past `fed` (the run's
    /// `total_ticks` give its length); returns the phase that ended when the phase changed.
    pub fn feed(
        &mut self,
        fed: &mut Fed,
        trials_done: u32,
        total_ticks: u64,
        success: bool,
    ) -> Option<Phase> {
        if trials_done == fed.trials {
            return None;
        }
        let ticks = total_ticks - fed.ticks;
        *fed = Fed {
            trials: trials_done,
            ticks: total_ticks,
        };
        let was = self.phase;
        self.record(success, ticks).then_some(was)
    }

    fn after_data(&self) -> Phase {
        Phase::Block(0)
    }

    fn after_block(&self, k: usize) -> Phase {
        if k + 1 < self.order.len() {
            Phase::Block(k + 1)
        } else {
            Phase::Online
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_latin_square_is_balanced() {
        for n in 2..=7 {
            let sq = latin_square(n);
            let rows = sq.len();
            // Each condition once per row, and equally often in every position.
            for r in &sq {
                let mut s = r.clone();
                s.sort();
                assert_eq!(s, (0..n).collect::<Vec<_>>());
            }
            for pos in 0..n {
                let mut count = vec![0; n];
                for r in &sq {
                    count[r[pos]] += 1;
                }
                assert!(
                    count.iter().all(|&c| c == rows / n),
                    "n {n} position {pos}: {count:?}"
                );
            }
            // Carry-over balance: every ordered pair (a, b), a != b, is adjacent equally often.
            let mut follows = vec![vec![0; n]; n];
            for r in &sq {
                for w in r.windows(2) {
                    follows[w[0]][w[1]] += 1;
                }
            }
            let want = if n % 2 == 0 { 1 } else { 2 };
            for (a, row) in follows.iter().enumerate() {
                for (b, &count) in row.iter().enumerate() {
                    if a != b {
                        assert_eq!(count, want, "n {n}: {a} -> {b}");
                    }
                }
            }
        }
    }

    #[test]
    fn a_session_runs_the_phases_in_order() {
        let cfg = ProtocolConfig::default();
        let mut p = Protocol::new(cfg, 1, 10.0);
        assert_eq!(p.phase, Phase::Training);
        // Two successes, a failure, then three in a row end training.
        for s in [true, true, false, true, true] {
            assert!(!p.record(s, 100));
        }
        assert!(p.record(true, 100));
        assert_eq!(p.phase, Phase::DataCollection);
        for _ in 0..9 {
            assert!(!p.record(false, 100));
        }
        assert!(p.record(false, 100));
        let mut seen = vec![];
        while let Phase::Block(k) = p.phase {
            seen.push(p.condition().unwrap());
            for _ in 0..10 {
                p.record(true, 100);
            }
            assert!(matches!(p.phase, Phase::Block(j) if j == k + 1) || p.phase == Phase::Online);
        }
        assert_eq!(seen, p.block_conditions());
        assert_eq!(seen.len(), 4);
        assert_eq!(p.condition(), Some(Condition::Online));
        for _ in 0..15 {
            p.record(false, 100);
        }
        assert_eq!(p.phase, Phase::Finished);
        assert_eq!(p.condition(), None);
    }

    #[test]
    fn a_replayed_session_stands_where_the_flown_one_does() {
        let cfg = ProtocolConfig::default();
        let flown: Vec<(bool, u64)> = (0..37).map(|i| (i % 3 != 0 || i > 20, 90 + i)).collect();
        let mut live = Protocol::new(cfg.clone(), 2, 10.0);
        for &(s, t) in &flown {
            live.record(s, t);
        }
        let replayed = Protocol::replayed(cfg.clone(), 2, 10.0, Stage::Introduction, &flown);
        assert_eq!(replayed, live);
        assert!(matches!(live.phase, Phase::Block(_)), "{:?}", live.phase);
        // From the conditions: the blocks counted on from the first.
        let p = Protocol::replayed(cfg, 2, 10.0, Stage::Conditions, &flown[..12]);
        assert_eq!((p.phase, p.in_phase), (Phase::Block(1), 2));
    }

    #[test]
    fn training_stops_at_its_time_limit() {
        let mut p = Protocol::new(ProtocolConfig::default(), 0, 10.0);
        // 15 minutes at 10 ticks per second = 9000 ticks.
        for _ in 0..8 {
            assert!(!p.record(false, 1000));
        }
        assert!(p.record(false, 1000));
        assert_eq!(p.phase, Phase::DataCollection);
    }
}
