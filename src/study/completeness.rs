//! Whether a study folder is whole: every participant has every phase of the protocol with
//! its trial counts, every CSV row is whole, and the parameters file parses. `mbsc report`
//! checks it before it computes, and `mbsc study --resume` keeps only whole participants.

use crate::bookkeeping::log::{StepRow, TrialRow, read_rows as rows};
use crate::config::{Named, ProtocolConfig, Variant};
use crate::state::Phase;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;

/// What `participant.ron` must tell for the check (its other fields are not read here).
#[derive(Deserialize)]
struct ParticipantHead {
    training_trials: u32,
    protocol: ProtocolConfig,
}

/// The problems of one run folder holding `want` trials per phase: rows that do not parse,
/// missing trials, trials whose steps are not all there.
fn run_problems(dir: &Path, want: &[(Option<Phase>, u32)]) -> Vec<String> {
    let trials = match rows::<TrialRow<f64>>(&dir.join("trials.csv")) {
        Ok(t) => t,
        Err(e) => return vec![e],
    };
    let steps = match rows::<StepRow<f64>>(&dir.join("steps.csv")) {
        Ok(s) => s,
        Err(e) => return vec![e],
    };
    let mut out = Vec::new();
    let mut by_phase: BTreeMap<String, u32> = BTreeMap::new();
    for t in &trials {
        *by_phase.entry(phase_name(t.phase)).or_default() += 1;
    }
    for (phase, n) in want {
        let got = by_phase.get(&phase_name(*phase)).copied().unwrap_or(0);
        if got != *n {
            out.push(format!(
                "{}: {} of {n} {} trials",
                dir.display(),
                got,
                phase_name(*phase)
            ));
        }
    }
    let mut ticks: BTreeMap<u32, u32> = BTreeMap::new();
    for s in &steps {
        *ticks.entry(s.trial).or_default() += 1;
    }
    for t in &trials {
        let got = ticks.get(&t.trial).copied().unwrap_or(0);
        if got != t.ticks {
            out.push(format!(
                "{}: trial {} has {got} of its {} steps",
                dir.display(),
                t.trial,
                t.ticks
            ));
        }
    }
    out
}

fn phase_name(p: Option<Phase>) -> String {
    p.map_or_else(|| "free".to_string(), Phase::label)
}

/// What is missing or damaged in participant folder `dir` for the `variants` (empty: whole).
pub fn participant_problems(dir: &Path, variants: &[Variant]) -> Vec<String> {
    let file = dir.join("participant.ron");
    let head: ParticipantHead = match std::fs::read_to_string(&file)
        .map_err(|e| e.to_string())
        .and_then(|t| {
            ron::Options::default()
                .from_str(&t)
                .map_err(|e| e.to_string())
        }) {
        Ok(h) => h,
        Err(e) => return vec![format!("{}: {e}", file.display())],
    };
    let p = &head.protocol;
    let mut out = run_problems(
        &dir.join("intro"),
        &[
            (Some(Phase::Training), head.training_trials),
            (Some(Phase::DataCollection), p.data_collection_trials),
        ],
    );
    let mut want: Vec<(Option<Phase>, u32)> = (0..p.conditions.len())
        .map(|k| (Some(Phase::Block(k)), p.trials_per_condition))
        .collect();
    want.push((Some(Phase::Online), p.online_trials));
    for v in variants {
        let d = dir.join(v.as_str());
        if d.is_dir() {
            out.extend(run_problems(&d, &want));
        } else {
            out.push(format!("{}: no `{v}` session", dir.display()));
        }
    }
    out
}
