//! The population numbers a study can be fitted to (`mbsc calibrate`) and that `mbsc power`
//! reports for every simulated study: success over the four blocks, the mean Online trial
//! length, the success ANOVA's effect size, and the share of trials that hit the safety cap.

use super::report::Participant;
use super::stats::eta_squared;
use crate::config::{Condition, Variant};
use crate::state::{Outcome, Phase};
use serde::{Deserialize, Serialize};

/// The paper's numbers the calibration fits (`shared/PEOPLE.md`).
pub(crate) const PAPER_SUCCESS: f64 = 329.0 / 643.0;
/// About 18 s at 10 ticks per second (the paper's Discussion).
pub(crate) const PAPER_ONLINE_TICKS: f64 = 180.0;
/// 3F / (3F + 59) of the success ANOVA, F(3, 59) = 4.58.
pub(crate) const PAPER_ETA_SQUARED: f64 = 3.0 * 4.58 / (3.0 * 4.58 + 59.0);

/// What one study shows of its population (`None`: no such trials).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(crate) struct Targets {
    /// Share of successful trials over the four counterbalanced blocks.
    pub(crate) success: Option<f64>,
    /// Mean Online trial length, ticks.
    pub(crate) online_ticks: Option<f64>,
    /// Eta squared of the success ANOVA over the four block conditions.
    pub(crate) eta_squared: Option<f64>,
    /// Share of all trials (introduction included) that ended as `timeout`.
    pub(crate) timeouts: f64,
    /// Trials in all.
    pub(crate) trials: usize,
}

/// The numbers of `variant`'s sessions (the introduction counts toward timeouts).
pub(crate) fn targets(people: &[Participant], variant: Variant) -> Targets {
    let sessions: Vec<&[crate::analysis::report::Trial]> = people
        .iter()
        .filter_map(|p| p.sessions.get(&variant).map(Vec::as_slice))
        .collect();
    let blocks: Vec<_> = sessions
        .iter()
        .flat_map(|s| s.iter())
        .filter(|t| t.in_block())
        .collect();
    let success = (!blocks.is_empty())
        .then(|| blocks.iter().filter(|t| t.success()).count() as f64 / blocks.len() as f64);
    let online: Vec<usize> = sessions
        .iter()
        .flat_map(|s| s.iter())
        .filter(|t| t.phase == Some(Phase::Online))
        .map(|t| t.x.len())
        .collect();
    let online_ticks =
        (!online.is_empty()).then(|| online.iter().sum::<usize>() as f64 / online.len() as f64);
    let conditions = [
        Condition::UserOnly,
        Condition::Individual,
        Condition::General,
        Condition::Expert,
    ];
    let groups: Vec<Vec<f64>> = conditions
        .iter()
        .map(|&c| {
            sessions
                .iter()
                .filter(|s| s.iter().any(|t| t.in_block() && t.condition == c))
                .map(|s| {
                    s.iter()
                        .filter(|t| t.in_block() && t.condition == c && t.success())
                        .count() as f64
                })
                .collect()
        })
        .collect();
    let all = people
        .iter()
        .flat_map(|p| p.intro.iter().chain(p.sessions.values().flatten()));
    let (mut trials, mut timeouts) = (0usize, 0usize);
    for t in all {
        trials += 1;
        timeouts += usize::from(t.outcome == Outcome::Timeout);
    }
    Targets {
        success,
        online_ticks,
        eta_squared: eta_squared(&groups),
        timeouts: if trials == 0 {
            0.0
        } else {
            timeouts as f64 / trials as f64
        },
        trials,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::report::Trial;

    fn trial(condition: Condition, phase: Phase, outcome: Outcome, ticks: usize) -> Trial {
        Trial {
            index: 0,
            condition,
            phase: Some(phase),
            outcome,
            mda_rule: None,
            aborted_by: None,
            x: vec![[0.0; 6]; ticks],
            u: vec![[0.0; 2]; ticks],
            admitted: [0; 2],
            online: None,
            autonomy_ticks: 0,
            ergodic: Default::default(),
        }
    }

    #[test]
    fn targets_count_blocks_online_and_timeouts_by_hand() {
        use Condition::*;
        let mut people = Vec::new();
        // Two people; in each block person k succeeds on trials < its count.
        for (k, counts) in [[1, 3, 3, 3], [3, 5, 5, 5]].iter().enumerate() {
            let mut s = Vec::new();
            for (b, (&c, &n)) in [UserOnly, Individual, General, Expert]
                .iter()
                .zip(counts)
                .enumerate()
            {
                for i in 0..10 {
                    let o = if i < n {
                        Outcome::Success
                    } else {
                        Outcome::Crash
                    };
                    s.push(trial(c, Phase::Block(b), o, 50));
                }
            }
            s.push(trial(
                Online,
                Phase::Online,
                Outcome::Success,
                100 + 100 * k,
            ));
            s.push(trial(Online, Phase::Online, Outcome::Timeout, 300));
            let mut p = Participant::default();
            p.intro
                .push(trial(UserOnly, Phase::Training, Outcome::Crash, 10));
            p.sessions.insert(Variant::Nonlinear, s);
            people.push(p);
        }
        let t = targets(&people, Variant::Nonlinear);
        assert_eq!(t.success, Some(28.0 / 80.0));
        assert_eq!(t.online_ticks, Some((100.0 + 300.0 + 200.0 + 300.0) / 4.0));
        assert_eq!(t.trials, 2 * (40 + 2 + 1));
        assert_eq!(t.timeouts, 2.0 / 86.0);
        // Groups [1, 3], [3, 5], [3, 5], [3, 5]: grand 3.5, SSB = 2 (2.5^2) + 6 (0.5^2)... by hand:
        // means 2, 4, 4, 4; SSB = 2 (1.5^2 + 3 x 0.5^2) = 6; SST = SSB + 4 groups x 2 = 14.
        let eta = t.eta_squared.unwrap();
        assert!((eta - 6.0 / 14.0).abs() < 1e-12, "{eta}");
        assert_eq!(targets(&people, Variant::Linear).success, None);
        assert!((PAPER_ETA_SQUARED - 0.1889).abs() < 1e-3);
    }
}
