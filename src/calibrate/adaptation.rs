//! Does the person adapt to the autonomy? The share of a trial's ticks on which the person held
//! the main engine on and MDA cut it, trial by trial through the MDA blocks (the Individual,
//! General and Expert conditions, in the order flown), and its trend: the least-squares slope
//! on the trial's number within each participant (each one's own mean removed, the fixed-effects
//! estimator), with its 95% interval from Student's t.
//!
//! A person who learns what MDA lets through would hold the engine on less often against it:
//! the share would fall. The simulated operator has no such trait; it is added only if a lab's
//! pilots show the fall.

use crate::analysis::report::{Participant, Trial};
use crate::config::Condition;
use serde::Serialize;
use statrs::distribution::{ContinuousCDF, StudentsT};
use std::fmt::Write;

/// The cut share's trend over the MDA block trials.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct CutTrend {
    pub(crate) participants: usize,
    pub(crate) trials: usize,
    /// The mean share on each trial number (1 = the first MDA block trial flown).
    pub(crate) by_trial: Vec<f64>,
    /// Change of the share per trial, and its 95% interval (`None`: too few trials).
    pub(crate) slope: Option<f64>,
    pub(crate) ci95: Option<(f64, f64)>,
}

impl CutTrend {
    /// Whether the share falls: the interval below 0.
    pub(crate) fn falls(&self) -> bool {
        self.ci95.is_some_and(|(_, hi)| hi < 0.0)
    }
}

fn is_mda_block(t: &Trial) -> bool {
    t.in_block()
        && matches!(
            t.condition,
            Condition::Individual | Condition::General | Condition::Expert
        )
}

/// Each participant's cut shares, trial by trial.
fn shares(people: &[Participant]) -> Vec<Vec<f64>> {
    people
        .iter()
        .map(|p| {
            let mut t: Vec<&Trial> = super::pilots::session(p)
                .iter()
                .filter(|t| is_mda_block(t))
                .collect();
            t.sort_by_key(|t| t.index);
            t.iter()
                .filter(|t| !t.x.is_empty())
                .map(|t| t.main_cut as f64 / t.x.len() as f64)
                .collect()
        })
        .filter(|s: &Vec<f64>| !s.is_empty())
        .collect()
}

/// The trend of `people`'s cut shares.
pub(crate) fn cut_trend(people: &[Participant]) -> CutTrend {
    let s = shares(people);
    let longest = s.iter().map(Vec::len).max().unwrap_or(0);
    let by_trial = (0..longest)
        .map(|k| {
            let v: Vec<f64> = s.iter().filter_map(|p| p.get(k).copied()).collect();
            v.iter().sum::<f64>() / v.len() as f64
        })
        .collect();
    let (mut sxy, mut sxx, mut n) = (0.0, 0.0, 0usize);
    let mut centred = Vec::new();
    for p in &s {
        let mx = (p.len() as f64 - 1.0) / 2.0;
        let my = p.iter().sum::<f64>() / p.len() as f64;
        for (k, y) in p.iter().enumerate() {
            let (x, y) = (k as f64 - mx, y - my);
            sxy += x * y;
            sxx += x * x;
            centred.push((x, y));
            n += 1;
        }
    }
    let df = n as f64 - s.len() as f64 - 1.0;
    let (slope, ci95) = if sxx > 0.0 && df >= 1.0 {
        let b = sxy / sxx;
        let rss: f64 = centred.iter().map(|(x, y)| (y - b * x).powi(2)).sum();
        let se = (rss / df / sxx).sqrt();
        let t = StudentsT::new(0.0, 1.0, df)
            .map(|d| d.inverse_cdf(0.975))
            .unwrap_or(f64::NAN);
        (Some(b), Some((b - t * se, b + t * se)))
    } else {
        (None, None)
    };
    CutTrend {
        participants: s.len(),
        trials: n,
        by_trial,
        slope,
        ci95,
    }
}

/// The section of `calibration.md`: the pilots' trend beside their population's.
pub(crate) fn markdown(pilots: &CutTrend, fit: &CutTrend) -> String {
    let mut md = String::from(
        "## Does the person adapt to MDA's cuts?\n\nThe share of a trial's ticks on which the main engine was held on and MDA cut it, through the MDA blocks trial by trial, and its change per trial (each participant's own mean removed; 95% interval).\n\n| who | participants | trials | first trial | last trial | change per trial [95%] |\n| --- | --- | --- | --- | --- | --- |\n",
    );
    for (who, t) in [("pilots", pilots), ("the population's study", fit)] {
        let first = t.by_trial.first().map_or("-".into(), |v| format!("{v:.3}"));
        let last = t.by_trial.last().map_or("-".into(), |v| format!("{v:.3}"));
        let slope = match (t.slope, t.ci95) {
            (Some(b), Some((lo, hi))) => format!("{b:+.5} [{lo:+.5}, {hi:+.5}]"),
            _ => "not computable: too few MDA block trials".into(),
        };
        let _ = writeln!(
            md,
            "| {who} | {} | {} | {first} | {last} | {slope} |",
            t.participants, t.trials
        );
    }
    md += if pilots.falls() {
        "\nThe pilots' share falls: they adapt to MDA's cuts, which the simulated operator does not. Its predictions of the MDA conditions are to be read with that in mind.\n\n"
    } else {
        "\nThe pilots' share does not fall: nothing here asks for adaptation to MDA's cuts, and the operator is left as it is.\n\n"
    };
    md
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::{Outcome, Phase};

    /// A participant whose MDA block trials (100 ticks each) had `cut` ticks cut in turn.
    fn pilot(cut: &[u64]) -> Participant {
        let trials = cut
            .iter()
            .enumerate()
            .map(|(k, &c)| Trial {
                index: k as u32,
                condition: Condition::Individual,
                phase: Some(Phase::Block(1)),
                outcome: Outcome::Crash,
                mda_rule: None,
                aborted_by: None,
                x: vec![[0.0; 6]; 100],
                u: vec![[0.0; 2]; 100],
                admitted: [0; 2],
                main_cut: c,
                online: None,
                autonomy_ticks: 0,
                ergodic: Default::default(),
            })
            .collect();
        let mut p = Participant::default();
        p.sessions.insert(crate::config::Variant::Nonlinear, trials);
        p
    }

    #[test]
    fn a_share_that_falls_trial_by_trial_is_found_and_a_flat_one_is_not() {
        let falling = [
            pilot(&[20, 18, 17, 14, 12, 11]),
            pilot(&[30, 27, 27, 24, 21, 20]),
        ];
        let t = cut_trend(&falling);
        assert_eq!((t.participants, t.trials), (2, 12));
        assert!((t.by_trial[0] - 0.25).abs() < 1e-12);
        assert!(t.slope.unwrap() < 0.0 && t.falls(), "{t:?}");
        let flat = [
            pilot(&[15, 17, 15, 16, 15, 17]),
            pilot(&[16, 15, 17, 15, 16, 15]),
        ];
        assert!(!cut_trend(&flat).falls());
        // One trial each: no trend to compute.
        let one = [pilot(&[10]), pilot(&[12])];
        assert_eq!(cut_trend(&one).slope, None);
    }
}
