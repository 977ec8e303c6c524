//! What the block trajectories hold, beside the ergodic metric: length, time on the descent,
//! time near the goal, and the sentence that says why one condition comes out more ergodic.

use super::family::{Family, fmt_mean};
use super::read::{OFFLINE, Trial, VariantData, block_trials};
use crate::config::Named;
use std::fmt::Write as _;
use strum::VariantArray;

/// What the block trajectories hold, per condition and outcome: their length, their share of
/// ticks still on the descent (more than 2 m above the goal) and near the goal. The metric is
/// a time average over a trial's ticks up to its end, so these explain which condition comes
/// out more ergodic.
pub(super) fn trajectory_contents(v: &VariantData, all: &Family) -> String {
    let mut md = String::from(
        "Trajectory contents (block trials):\n\n| condition | outcome | trials | median ticks | ticks more than 2 m above the goal | within 2 m of the goal |\n| --- | --- | --- | --- | --- | --- |\n",
    );
    // Per condition over all its trials: (median ticks, share above 2 m, mean metric).
    let mut summary = Vec::new();
    for c in OFFLINE {
        let mut every = Vec::new();
        for ok in [true, false] {
            let t: Vec<&Trial> = v
                .sessions
                .iter()
                .flat_map(|s| block_trials(s, c))
                .filter(|t| t.success() == ok && !t.x.is_empty())
                .collect();
            let k = contents(&t);
            let _ = writeln!(
                md,
                "| {c} | {} | {} | {} | {} | {} |",
                if ok { "success" } else { "failure" },
                t.len(),
                whole(k.median),
                percent_or_dash(k.descent),
                percent_or_dash(k.near)
            );
            every.extend(t);
        }
        let k = contents(&every);
        summary.push((k, all.mean_of(c)));
    }
    // The sentence, when User Only comes out more ergodic than every shared condition.
    let (uo, shared) = (summary[0], &summary[1..]);
    let more_ergodic =
        uo.1.is_some_and(|u| shared.iter().all(|s| s.1.is_some_and(|m| u < m)));
    if more_ergodic {
        let list = |f: &dyn Fn(&Contents) -> String| {
            shared
                .iter()
                .map(|s| f(&s.0))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let _ = writeln!(
            md,
            "\nUser Only comes out more ergodic here (mean metric {}) because its trials last longer (median {} ticks against {}), so the descent from the start, 7.3 m above the goal, is a smaller part of them ({} of its ticks are more than 2 m above the goal, against {} under Individual, General and Expert): a success ends the trial on arrival, so an assisted landing is mostly that descent, while the simulated pilot alone hovers around the goal until it meets the success limits.",
            fmt_mean(uo.1),
            whole(uo.0.median),
            list(&|s| whole(s.median)),
            percent_or_dash(uo.0.descent),
            list(&|s| percent_or_dash(s.descent)),
        );
    }
    md + "\n"
}

/// What a set of trajectories holds; `None` where it has no trials or ticks.
#[derive(Clone, Copy)]
struct Contents {
    median: Option<f64>,
    /// Share of ticks more than 2 m above the goal (still on the descent from the start).
    descent: Option<f64>,
    /// Share of ticks within 2 m of the goal.
    near: Option<f64>,
}

fn contents(t: &[&Trial]) -> Contents {
    let mut len: Vec<f64> = t.iter().map(|t| t.x.len() as f64).collect();
    len.sort_by(f64::total_cmp);
    let median = (!len.is_empty()).then(|| {
        let m = len.len() / 2;
        if len.len() % 2 == 1 {
            len[m]
        } else {
            (len[m - 1] + len[m]) / 2.0
        }
    });
    let ticks: usize = t.iter().map(|t| t.x.len()).sum();
    let share = |keep: &dyn Fn(&[f64; 6]) -> bool| {
        (ticks > 0)
            .then(|| t.iter().flat_map(|t| &t.x).filter(|x| keep(x)).count() as f64 / ticks as f64)
    };
    Contents {
        median,
        descent: share(&|x| x[1] > 2.0),
        near: share(&|x| x[0].hypot(x[1]) < 2.0),
    }
}

fn whole(x: Option<f64>) -> String {
    x.map_or("-".into(), |v| format!("{v:.0}"))
}

fn percent_or_dash(x: Option<f64>) -> String {
    x.map_or("-".into(), |v| crate::analysis::stats::percent(v, 0))
}

/// How the trials of each condition ended (block trials, and Online), by kind; a study trial
/// has no time limit, so `timeout` counts trials that reached the safety cap.
pub(super) fn outcome_counts(v: &VariantData) -> String {
    use crate::state::Outcome;
    let kinds = Outcome::VARIANTS;
    let mut md = String::from("How the trials ended:\n\n| condition | trials |");
    for k in kinds {
        let _ = write!(md, " {} |", k.as_str());
    }
    md += "\n| --- | --- |";
    for _ in kinds {
        md += " --- |";
    }
    md += "\n";
    let conditions = OFFLINE
        .iter()
        .copied()
        .chain([crate::config::Condition::Online]);
    for c in conditions {
        let t: Vec<&Trial> = v
            .sessions
            .iter()
            .flat_map(|s| s.iter())
            .filter(|t| {
                t.condition == c && (t.in_block() || t.phase == Some(crate::state::Phase::Online))
            })
            .collect();
        let _ = write!(md, "| {c} | {} |", t.len());
        for k in kinds {
            let _ = write!(md, " {} |", t.iter().filter(|t| t.outcome == *k).count());
        }
        md += "\n";
    }
    md + "\n"
}
