//! What `mbsc fit` (and `predict`) learn from: each `--data` is a trajectory CSV (SPEC 10), a
//! run folder (`steps.csv` with its `trials.csv`), or a participant's folder (its `intro/`,
//! `nonlinear/` and `linear/`); trials of a run can be chosen by phase, and the attempts the
//! protocol does not count are left out unless asked for.

use crate::bookkeeping::log::{STEPS_FILE, TRIALS_FILE};
use crate::bookkeeping::run_folder::read_run_folder;
use crate::config::{Named, Variant};
use crate::learning::data::{Trajectory, read_trajectories};
use crate::state::{Outcome, Phase};
use std::path::{Path, PathBuf};
use strum::VariantArray;

/// A `--phase` value: a protocol phase, or free play.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PhaseChoice(pub Option<Phase>);

/// The names `--phase` takes.
pub const PHASE_NAMES: &str = "training, data-collection, block1 .. block4, online, free";

/// Parses `--phase` (`data` is taken for `data-collection`, as `trials.csv` writes it).
pub fn parse_phase(s: &str) -> Result<PhaseChoice, String> {
    match s {
        "free" => Ok(PhaseChoice(None)),
        "data-collection" => Ok(PhaseChoice(Some(Phase::DataCollection))),
        other => Phase::from_label(other)
            .filter(|p| *p != Phase::Finished)
            .map(|p| PhaseChoice(Some(p)))
            .ok_or_else(|| format!("`{other}` is not a phase (one of {PHASE_NAMES})")),
    }
}

/// What the selection kept and left out, for the command's line.
#[derive(Debug, Default)]
pub struct Selection {
    pub trajectories: Vec<Trajectory>,
    /// Trials of a run left out: of another phase, and aborted ones.
    pub other_phase: usize,
    pub aborted: usize,
    /// Per `--data`: what it gave ("N01: 10 trials").
    pub sources: Vec<String>,
}

impl Selection {
    /// "30 trials (10 from model-sources/N01, ...); left out: 2 aborted, 12 of other phases".
    pub fn describe(&self) -> String {
        let n = self.trajectories.len();
        let mut s = format!(
            "{n} trial{} ({})",
            if n == 1 { "" } else { "s" },
            self.sources.join(", ")
        );
        let mut left = Vec::new();
        if self.aborted > 0 {
            left.push(format!("{} aborted", self.aborted));
        }
        if self.other_phase > 0 {
            left.push(format!("{} of other phases", self.other_phase));
        }
        if !left.is_empty() {
            s += &format!("; left out: {}", left.join(", "));
        }
        s
    }
}

/// The run folders `path` names: itself (a run folder, or the folder of a `steps.csv` that
/// has its `trials.csv` beside it), a participant's runs, or none (a plain trajectory CSV).
fn run_folders(path: &Path) -> Result<Option<Vec<PathBuf>>, String> {
    if path.is_file() {
        let dir = path.parent().unwrap_or(Path::new("."));
        let is_run =
            path.file_name().is_some_and(|n| n == STEPS_FILE) && dir.join(TRIALS_FILE).is_file();
        return Ok(is_run.then(|| vec![dir.to_path_buf()]));
    }
    if !path.is_dir() {
        return Err(format!("{}: no such file or folder", path.display()));
    }
    if path.join(STEPS_FILE).is_file() {
        return Ok(Some(vec![path.to_path_buf()]));
    }
    let runs: Vec<PathBuf> = std::iter::once("intro")
        .chain(Variant::VARIANTS.iter().map(|v| v.as_str()))
        .map(|r| path.join(r))
        .filter(|d| d.join(STEPS_FILE).is_file())
        .collect();
    if runs.is_empty() {
        return Err(format!(
            "{} is neither a run folder (steps.csv and trials.csv) nor a participant's folder (intro/, nonlinear/, linear/)",
            path.display()
        ));
    }
    Ok(Some(runs))
}

/// Every `--data`, selected by `phases` (empty: every phase) and, unless `include_aborted`,
/// without aborted trials (restarted attempts, trials cut short, ...).
pub fn select(
    paths: &[PathBuf],
    phases: &[PhaseChoice],
    include_aborted: bool,
) -> Result<Selection, String> {
    let mut sel = Selection::default();
    for p in paths {
        let Some(runs) = run_folders(p)? else {
            if !phases.is_empty() {
                return Err(format!(
                    "{}: --phase needs trials.csv, and this is a plain trajectory file; give its run folder, or leave --phase out",
                    p.display()
                ));
            }
            let t = read_trajectories(p)?;
            sel.sources
                .push(format!("{} from {}", t.len(), p.display()));
            sel.trajectories.extend(t);
            continue;
        };
        let mut kept = 0;
        for dir in runs {
            let run = read_run_folder(&dir)?;
            if let Some(d) = run.damage.first() {
                return Err(format!(
                    "{d}: the run is damaged, so it is not learned from"
                ));
            }
            for note in &run.notes {
                crate::terminal::say(&format!("note: {note}\n"));
            }
            for t in &run.trials {
                if !phases.is_empty() && !phases.contains(&PhaseChoice(t.row.phase)) {
                    sel.other_phase += 1;
                } else if t.row.outcome == Outcome::Aborted && !include_aborted {
                    sel.aborted += 1;
                } else {
                    kept += 1;
                    sel.trajectories.push(t.trajectory());
                }
            }
        }
        sel.sources.push(format!("{kept} from {}", p.display()));
    }
    Ok(sel)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phases_are_parsed_by_their_names() {
        assert_eq!(
            parse_phase("data-collection"),
            Ok(PhaseChoice(Some(Phase::DataCollection)))
        );
        assert_eq!(
            parse_phase("data"),
            Ok(PhaseChoice(Some(Phase::DataCollection)))
        );
        assert_eq!(
            parse_phase("block3"),
            Ok(PhaseChoice(Some(Phase::Block(2))))
        );
        assert_eq!(parse_phase("free"), Ok(PhaseChoice(None)));
        let e = parse_phase("warmup").unwrap_err();
        assert!(
            e.contains("`warmup` is not a phase") && e.contains("data-collection"),
            "{e}"
        );
        assert!(parse_phase("finished").is_err());
    }
}
