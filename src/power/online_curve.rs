//! Online's learning curve in a power run: per size, the mean success by trial within Online
//! over the studies, and the share of studies whose 3-trial mean has reached their offline
//! level by each trial (the seventh-trial finding's numbers, `docs/online-learners.md`).
//! It also holds the two small helpers the power tables share (`quantile`, `pct`).

use crate::analysis::report::OnlineCurve;
use crate::analysis::stats::{percent, quantile};
use serde::Serialize;
use std::fmt::Write;

/// Online's learning curve at one size, over the studies (the numbers behind the
/// seventh-trial finding).
#[derive(Debug, Clone, Serialize)]
pub(crate) struct OnlineAtSize {
    pub(crate) participants: usize,
    /// Studies with an Online curve.
    pub(crate) studies: usize,
    /// The mean over the studies of the share of participants succeeding in each trial within
    /// Online.
    pub(crate) success_by_trial: Vec<f64>,
    /// The offline Koopman conditions' success, the mean over the studies.
    pub(crate) offline_level: f64,
    /// The share of studies whose 3-trial mean has reached their offline level by each trial.
    pub(crate) reached_by_trial: Vec<f64>,
    /// The median of the trial at which it first does, over the studies that reach it; and the
    /// studies that never do.
    pub(crate) median_reach: Option<f64>,
    pub(crate) never: usize,
}

impl OnlineAtSize {
    pub(super) fn of(participants: usize, curves: &[&OnlineCurve]) -> Option<Self> {
        let n = curves.iter().map(|c| c.success_by_trial.len()).max()?;
        let studies = curves.len();
        let mean_at = |k: usize| {
            let v: Vec<f64> = curves
                .iter()
                .filter_map(|c| c.success_by_trial.get(k).copied())
                .collect();
            v.iter().sum::<f64>() / v.len().max(1) as f64
        };
        let mut reach: Vec<f64> = curves
            .iter()
            .filter_map(|c| c.reaches_at)
            .map(|t| t as f64)
            .collect();
        reach.sort_by(f64::total_cmp);
        Some(Self {
            participants,
            studies,
            success_by_trial: (0..n).map(mean_at).collect(),
            offline_level: curves.iter().map(|c| c.offline_level).sum::<f64>() / studies as f64,
            reached_by_trial: (1..=n)
                .map(|t| {
                    curves
                        .iter()
                        .filter(|c| c.reaches_at.is_some_and(|r| r <= t))
                        .count() as f64
                        / studies as f64
                })
                .collect(),
            median_reach: quantile(&reach, 0.5),
            never: studies - reach.len(),
        })
    }
}

/// Online's learning curve by size: the mean success by trial, and the share of studies whose
/// 3-trial mean has reached the offline level by then.
pub(super) fn markdown(online: &[OnlineAtSize]) -> String {
    let Some(n) = online.iter().map(|o| o.success_by_trial.len()).max() else {
        return String::new();
    };
    let mut md = String::from(
        "## Online's success by trial (the main variant)\n\nPer trial within Online: the share of participants succeeding (the mean over the studies), and the share of studies whose 3-trial mean of it has reached their offline Koopman conditions' success by that trial (the paper: \"by around trial 7\"; the seventh-trial finding holds when it first does at trials 5-9).\n\n| trial within Online |",
    );
    for o in online {
        let _ = write!(
            md,
            " {0} participants: success | {0}: reached |",
            o.participants
        );
    }
    md += "\n| --- |";
    for _ in online {
        md += " --- | --- |";
    }
    md += "\n";
    for k in 0..n {
        let _ = write!(md, "| {} |", k + 1);
        for o in online {
            let cell = |v: &[f64]| v.get(k).map_or("-".to_string(), |x| format!("{x:.2}"));
            let reached = o
                .reached_by_trial
                .get(k)
                .map_or("-".to_string(), |x| percent(*x, 0));
            let _ = write!(md, " {} | {} |", cell(&o.success_by_trial), reached);
        }
        md += "\n";
    }
    md += "| offline level |";
    for o in online {
        let _ = write!(md, " {:.2} | |", o.offline_level);
    }
    md += "\n| first reached (median) |";
    for o in online {
        let m = o
            .median_reach
            .map_or("-".to_string(), |m| format!("trial {m:.0}"));
        let _ = write!(md, " {m} | never in {} of {} |", o.never, o.studies);
    }
    md += "\n\n";
    md
}
