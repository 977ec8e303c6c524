//! Whether a study folder is whole: every participant has every phase of the protocol with
//! its trial counts, every CSV row is whole, and the parameters file parses. `mbsc report`
//! checks it before it computes, and `mbsc study --resume` keeps only whole participants.

use crate::bookkeeping::run_folder::read_run_folder;
use crate::config::Variant;
use crate::experiment::ParticipantFolder;
use crate::experiment::ParticipantRecord;
use crate::state::Phase;
use std::collections::BTreeMap;
use std::path::Path;

/// The problems of one run folder holding `want` trials per phase: rows that do not parse,
/// missing trials, trials whose steps are not all there. Only the trials the protocol counts
/// are counted (a restarted attempt, or one recovered after a crash, is not).
fn run_problems(dir: &Path, want: &[(Option<Phase>, u32)]) -> Vec<String> {
    let run = match read_run_folder(dir) {
        Ok(r) => r,
        Err(e) => return vec![e.to_string()],
    };
    let mut out = run.damage.clone();
    let mut by_phase: BTreeMap<String, u32> = BTreeMap::new();
    for t in run.counted() {
        *by_phase.entry(phase_name(t.row.phase)).or_default() += 1;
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
    for t in run.trials.iter().filter(|t| t.recovered()) {
        out.push(format!(
            "{}: trial {} was cut short by a crash (recovered as aborted)",
            dir.display(),
            t.row.trial
        ));
    }
    out
}

fn phase_name(p: Option<Phase>) -> String {
    p.map_or_else(|| "free".to_string(), Phase::label)
}

/// What is missing or damaged in participant folder `dir` for the `variants` (empty: whole).
pub fn participant_problems(dir: &Path, variants: &[Variant]) -> Vec<String> {
    let folder = ParticipantFolder::at(dir);
    let file = folder.record();
    let head = match ParticipantRecord::read(dir) {
        Ok(h) => h,
        Err(_) if !file.exists() => {
            let mut out = vec![format!(
                "{}: no participant.ron, which is written when the introduction ends: the introduction did not end",
                dir.display()
            )];
            // What the introduction holds so far: a trial cut short, a damaged row.
            if folder.intro().is_dir() {
                out.extend(run_problems(&folder.intro(), &[]));
            }
            return out;
        }
        Err(e) => return vec![e.to_string()],
    };
    let p = &head.protocol;
    let mut out = run_problems(
        &folder.intro(),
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
        let d = folder.session(*v);
        if d.is_dir() {
            out.extend(run_problems(&d, &want));
        } else {
            out.push(format!("{}: no `{v}` session", dir.display()));
        }
    }
    out
}
