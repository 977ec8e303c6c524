//! The population numbers a study can be fitted to (`mbsc calibrate`) and that `mbsc power`
//! reports for every simulated study: success over the four blocks, the mean Online trial
//! length, the success ANOVA's effect size, and the share of trials that hit the safety cap.

use super::report::Participant;
use super::stats::eta_squared;
use crate::config::{Condition, Variant};
use crate::error::{Error, Result};
use crate::state::{Outcome, Phase};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The paper's targets, the default of `mbsc calibrate` and the column `mbsc power` compares
/// with: `assets/targets/paper.ron`, carried in the binary.
const PAPER_TARGETS: &str = include_str!("../../assets/targets/paper.ron");

/// One number a calibration fits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct Target {
    pub(crate) value: f64,
    /// The distance's unit for this number: a difference of one `scale` counts 1.
    pub(crate) scale: f64,
    /// The value as the targets table shows it.
    pub(crate) shown: String,
}

/// A targets file (`assets/targets/*.ron`, `mbsc calibrate --targets`): the three numbers a
/// calibration fits, where they come from, and the targets table's column for them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct TargetFile {
    pub(crate) source: String,
    pub(crate) column: String,
    /// Share of successful trials over the four counterbalanced blocks.
    pub(crate) success: Target,
    /// Mean Online trial length, ticks.
    pub(crate) online_ticks: Target,
    /// Eta squared of the success ANOVA over the four block conditions.
    pub(crate) eta_squared: Target,
    /// Numbers of the same people that the fit does not see, to check it by (`--pilots`
    /// computes them; the paper's file has none).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub(crate) held_out: Vec<HeldOut>,
}

/// A number of the people a targets file describes that no fit enters: the mean over them of
/// a per-person number, with its standard error.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct HeldOut {
    pub(crate) name: String,
    pub(crate) value: f64,
    pub(crate) standard_error: f64,
}

impl TargetFile {
    /// The paper's numbers (`assets/targets/paper.ron`).
    pub(crate) fn paper() -> Self {
        Self::from_ron_str(PAPER_TARGETS, "assets/targets/paper.ron")
            .expect("the shipped targets file parses")
    }

    /// Parses and checks a targets file; `origin` names it in messages.
    pub(crate) fn from_ron_str(text: &str, origin: &str) -> Result<Self> {
        let f: Self = ron::from_str(text).map_err(|e| Error::Parse {
            origin: origin.to_string(),
            at: Some((e.span.start.line, e.span.start.col)),
            message: e.code.to_string(),
        })?;
        for (name, t) in f.named() {
            if !t.value.is_finite() {
                return Err(Error::config(format!(
                    "{origin}: `{name}.value` must be a finite number (got {})",
                    t.value
                )));
            }
            if !(t.scale.is_finite() && t.scale > 0.0) {
                return Err(Error::config(format!(
                    "{origin}: `{name}.scale` must be > 0 (got {}): it is the unit the fit's distance measures the number in",
                    t.scale
                )));
            }
        }
        Ok(f)
    }

    /// Reads a targets file.
    pub(crate) fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(Error::io("read targets file", path))?;
        Self::from_ron_str(&text, &path.display().to_string())
    }

    /// Whether these are the paper's numbers.
    pub(crate) fn is_paper(&self) -> bool {
        *self == Self::paper()
    }

    /// The three targets by name, in the objective's order.
    pub(crate) fn named(&self) -> [(&'static str, &Target); 3] {
        [
            ("success", &self.success),
            ("online_ticks", &self.online_ticks),
            ("eta_squared", &self.eta_squared),
        ]
    }
}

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
            main_cut: 0,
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
    }

    #[test]
    fn the_paper_targets_file_holds_the_papers_numbers_to_the_bit() {
        let p = TargetFile::paper();
        assert_eq!(p.success.value.to_bits(), (329.0_f64 / 643.0).to_bits());
        assert_eq!(p.online_ticks.value.to_bits(), 180.0_f64.to_bits());
        let eta = 3.0 * 4.58 / (3.0 * 4.58 + 59.0);
        assert_eq!(p.eta_squared.value.to_bits(), f64::to_bits(eta));
        assert_eq!(
            [p.success.scale, p.online_ticks.scale, p.eta_squared.scale],
            [0.05, 20.0, 0.05]
        );
        assert!(p.is_paper());
    }

    #[test]
    fn a_bad_targets_file_is_refused_naming_the_field() {
        let text = PAPER_TARGETS.replace("scale: 20.0", "scale: 0.0");
        let e = TargetFile::from_ron_str(&text, "t.ron")
            .unwrap_err()
            .to_string();
        assert!(e.contains("t.ron: `online_ticks.scale` must be > 0"), "{e}");
        let e = TargetFile::from_ron_str("(source: \"x\")", "t.ron")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("t.ron:1:"), "{e}");
    }
}
