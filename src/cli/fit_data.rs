//! `mbsc fit` and `mbsc predict`, and what they learn from: each `--data` is a trajectory CSV (SPEC 10), a
//! run folder (`steps.csv` with its `trials.csv`), or a participant's folder (its `intro/`,
//! `nonlinear/` and `linear/`); trials of a run can be chosen by phase, and the attempts the
//! protocol does not count are left out unless asked for.
use crate::error::{Error, Result};

use super::args::{FitArgs, PredictArgs};
use super::load_scene;
use super::values::PhaseChoice;
use crate::bookkeeping::files::write_new_file;
use crate::bookkeeping::log::{STEPS_FILE, TRIALS_FILE};
use crate::bookkeeping::run_folder::read_run_folder;
use crate::config::Variant;
use crate::learning::data::{Trajectory, read_trajectories};
use crate::learning::hstep::horizon_errors;
use crate::learning::model_file::LearnedModel;
use crate::state::Outcome;
use crate::terminal::say;
use std::path::{Path, PathBuf};
use strum::VariantArray;

/// What the selection kept and left out, for the command's line.
#[derive(Debug, Default)]
pub(crate) struct Selection {
    pub(crate) trajectories: Vec<Trajectory>,
    /// Trials of a run left out: of another phase, and aborted ones.
    pub(crate) other_phase: usize,
    pub(crate) aborted: usize,
    /// Per `--data`: what it gave ("N01: 10 trials").
    pub(crate) sources: Vec<String>,
}

impl Selection {
    /// "30 trials (10 from model-sources/N01, ...); left out: 2 aborted, 12 of other phases".
    pub(crate) fn describe(&self) -> String {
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
fn run_folders(path: &Path) -> Result<Option<Vec<PathBuf>>> {
    if path.is_file() {
        let dir = path.parent().unwrap_or(Path::new("."));
        let is_run =
            path.file_name().is_some_and(|n| n == STEPS_FILE) && dir.join(TRIALS_FILE).is_file();
        return Ok(is_run.then(|| vec![dir.to_path_buf()]));
    }
    if !path.is_dir() {
        return Err(Error::config(format!(
            "{}: no such file or folder",
            path.display()
        )));
    }
    if path.join(STEPS_FILE).is_file() {
        return Ok(Some(vec![path.to_path_buf()]));
    }
    let folder = crate::experiment::ParticipantFolder::at(path);
    let runs: Vec<PathBuf> = std::iter::once(folder.intro())
        .chain(Variant::VARIANTS.iter().map(|&v| folder.session(v)))
        .filter(|d| d.join(STEPS_FILE).is_file())
        .collect();
    if runs.is_empty() {
        return Err(Error::config(format!(
            "{} is neither a run folder (steps.csv and trials.csv) nor a participant's folder (intro/, nonlinear/, linear/)",
            path.display()
        )));
    }
    Ok(Some(runs))
}

/// Every `--data`, selected by `phases` (empty: every phase) and, unless `include_aborted`,
/// without aborted trials (restarted attempts, trials cut short, ...).
pub(crate) fn select(
    paths: &[PathBuf],
    phases: &[PhaseChoice],
    include_aborted: bool,
) -> Result<Selection> {
    let mut sel = Selection::default();
    for p in paths {
        let Some(runs) = run_folders(p)? else {
            if !phases.is_empty() {
                return Err(Error::config(format!(
                    "{}: --phase needs trials.csv, and this is a plain trajectory file; give its run folder, or leave --phase out",
                    p.display()
                )));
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
                return Err(Error::config(format!(
                    "{d}: the run is damaged, so it is not learned from"
                )));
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

/// Reads every `--data` file.
fn read_data(paths: &[PathBuf]) -> Result<Vec<Trajectory>> {
    let mut all = Vec::new();
    for p in paths {
        all.extend(read_trajectories(p)?);
    }
    Ok(all)
}

/// `mbsc fit`.
pub(crate) fn fit(a: &FitArgs) -> Result<()> {
    let scene = load_scene(a.scene.as_ref())?;
    let basis = a.basis;
    if a.out.exists() {
        return Err(Error::config(format!(
            "{} exists; a model file is never overwritten",
            a.out.display()
        )));
    }
    let selection = select(&a.data, &a.phase, a.include_aborted)?;
    let data = &selection.trajectories;
    let jump = scene.learning.reset_jump;
    let phases: Vec<String> = a
        .phase
        .iter()
        .map(|p| {
            p.0.map_or_else(|| "free".to_string(), crate::state::Phase::label)
        })
        .collect();
    let source = a
        .data
        .iter()
        .map(|p| {
            if phases.is_empty() {
                p.display().to_string()
            } else {
                format!("{} ({} trials)", p.display(), phases.join(", "))
            }
        })
        .collect();
    let learned = LearnedModel::fit(basis, data, jump, scene.physics.dt, source);
    if learned.model.samples == 0 {
        return Err(Error::config(format!(
            "the data hold no transitions to learn from: {}{}",
            selection.describe(),
            if selection.aborted > 0 && !a.include_aborted {
                " (--include-aborted learns from aborted trials too)"
            } else {
                ""
            }
        )));
    }
    if !learned.model.is_finite() {
        return Err(Error::config(
            "the fit gave a model with non-finite entries",
        ));
    }
    let err = horizon_errors(&learned.model, data, 1, jump);
    write_new_file(&a.out, &learned.to_ron_string())?;
    say(&format!(
        "fitted a {basis} model on {} transitions of {}; one-step (x, y) error on the data {:.2e} m; wrote {}\n",
        learned.model.samples,
        selection.describe(),
        err[0].mean,
        a.out.display()
    ));
    Ok(())
}

/// `mbsc predict`.
pub(crate) fn predict(a: &PredictArgs) -> Result<()> {
    let scene = load_scene(a.scene.as_ref())?;
    if a.horizon == 0 {
        return Err(Error::config("--horizon must be at least 1"));
    }
    let m = LearnedModel::load(&a.model)?;
    let data = read_data(&a.data)?;
    let rows = horizon_errors(&m.model, &data, a.horizon, scene.learning.reset_jump);
    // A horizon no trial reaches has no error to report: refuse it rather than print NaN.
    let reached = rows.iter().take_while(|r| r.count > 0).count();
    if reached == 0 {
        return Err(Error::config(format!(
            "the data is too short to predict: no trial has two consecutive rows without a reset jump (|dx| + |dy| >= {} m)",
            scene.learning.reset_jump
        )));
    }
    if reached < a.horizon {
        return Err(Error::config(format!(
            "--horizon {} is longer than any trial reaches: the longest prediction the data allows is {reached} ticks (choose --horizon {reached} or less)",
            a.horizon
        )));
    }
    let mut out = String::from("h,mean_error_m,var_error_m2,mean_velocity_error_m_s\n");
    for r in rows {
        out.push_str(&format!(
            "{},{:e},{:e},{:e}\n",
            r.h, r.mean, r.var, r.velocity_mean
        ));
    }
    say(&out);
    Ok(())
}
