//! Where the game records, in the layout `mbsc study` writes, so `mbsc report --in sessions`
//! analyses people as it analyses simulated participants.
//!
//! Under the sessions root (`sessions/` by default), per participant ID:
//! - `ID/participant.ron`: who, the Latin-square row, the protocol, the models used (written
//!   when the introduction ends, once the number of training trials is known);
//! - `ID/intro/`: training and data collection (`steps.csv`, `trials.csv`);
//! - `ID/nonlinear/`, `ID/linear/`: the blocks and Online under that variant;
//! - `ID/models/`: the Individual model fitted at the end of the data collection, and copies of
//!   the General and Expert models the session used;
//! - `ID/free-play-<time>/`: one folder per start of free play, trials counted from the first.
//!
//! "Run protocol" for an ID with no introduction runs the whole protocol; for an ID whose
//! introduction is whole and who has no session of the chosen variant yet, only the conditions
//! (as `mbsc study` runs each variant after one introduction). An interrupted introduction or
//! session (the game closed, "Back to menu") is restarted when "Run protocol" is chosen a
//! second time: what was recorded moves aside to `ID/intro-interrupted-N/` (with the
//! participant's `models/` and `participant.ron`) or `ID/<variant>-interrupted-N/`, which the
//! report does not read, and nothing is lost. A whole session is refused: recorded data is
//! never overwritten.
use crate::error::{Error, Result};

use crate::bookkeeping::files::write_new_file;
use crate::bookkeeping::run_folder::read_run_folder;
use crate::bookkeeping::trial::RunLog;
use crate::bookkeeping::writer::RunWriter;
use crate::condition::library::ModelLibrary;
use crate::config::Named;
use crate::config::{Condition, InputConfig, ProtocolConfig, SceneConfig, Variant};
use crate::experiment::participant_folder::INTRO;
use crate::experiment::participant_record::{ExpertUsed, ModelUsed};
use crate::experiment::web_record::WebRecord;
use crate::experiment::{ParticipantFolder, ParticipantRecord};
use crate::input::gamepad::InputSettings;
use crate::state::Phase;
use crate::study::completeness::participant_problems;
use crate::study::follower::ProtocolRun;
use crate::study::protocol::{Protocol, Stage};
use bevy::prelude::*;
use std::path::{Path, PathBuf};

/// What "Run protocol" does for a participant.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "start", rename_all = "kebab-case")]
pub enum ProtocolStart {
    /// Training, data collection, then the conditions.
    Full,
    /// The introduction is recorded: only the conditions, numbered on from `next_trial`.
    ConditionsOnly { next_trial: u32 },
    /// An interrupted introduction or session: "Run protocol" again restarts it (this says
    /// how), keeping what was recorded aside.
    Interrupted { message: String },
}

/// How many trials a recorded run folder holds, for people ("7 trials", "7 trials, 1
/// recovered after a crash").
fn trials_in(run: &Path) -> String {
    read_run_folder(run).map_or_else(|e| format!("unreadable: {e}"), |r| r.describe())
}

/// What "Run protocol" for `id` under `variant` does, or why it cannot run. With `restart`
/// (the experimenter chose "Run protocol" again after being told), an interrupted introduction
/// or session is set aside and run again.
pub fn plan_protocol(
    root: &Path,
    id: &str,
    variant: Variant,
    protocol: &ProtocolConfig,
    restart: bool,
) -> Result<ProtocolStart> {
    let folder = ParticipantFolder::of(root, id);
    let (dir, intro) = (folder.dir(), folder.intro());
    if !intro.exists() {
        return Ok(ProtocolStart::Full);
    }
    if !participant_problems(dir, &[]).is_empty() {
        if !restart {
            return Ok(ProtocolStart::Interrupted {
                message: format!(
                    "{id}'s introduction was interrupted ({} in {}). Run protocol again restarts it from the first training trial, and moves what was recorded to {}",
                    trials_in(&intro),
                    intro.display(),
                    folder.aside_dir(INTRO).display()
                ),
            });
        }
        folder.set_aside(INTRO)?;
        return Ok(ProtocolStart::Full);
    }
    let recorded = ParticipantRecord::read(dir).map_err(|e| {
        Error::refused(format!(
            "{e}; it names the protocol the introduction followed"
        ))
    })?;
    if &recorded.protocol != protocol {
        return Err(Error::refused(format!(
            "{id}'s introduction in {} followed another protocol than this scene's; run the conditions with that scene, or choose another participant ID",
            dir.display()
        )));
    }
    let session = folder.session(variant);
    if session.exists() {
        if participant_problems(dir, &[variant]).is_empty() {
            return Err(Error::refused(format!(
                "{id} already has a whole {} session in {}; recorded data is never overwritten: choose the other variant or another participant ID",
                variant.as_str(),
                session.display()
            )));
        }
        if !restart {
            return Ok(ProtocolStart::Interrupted {
                message: format!(
                    "{id}'s {} session was interrupted ({} in {}). Run protocol again restarts its conditions from the first block, and moves what was recorded to {}",
                    variant.as_str(),
                    trials_in(&session),
                    session.display(),
                    folder.aside_dir(variant.as_str()).display()
                ),
            });
        }
        folder.set_aside(variant.as_str())?;
    }
    // The conditions' trials are numbered on from the introduction's last (restarted
    // attempts included: every trial number is used once).
    let next_trial = read_run_folder(&intro)?.next_trial();
    Ok(ProtocolStart::ConditionsOnly { next_trial })
}

/// "Run protocol" as a study server answers a page (which cannot read the participant's
/// folder): [`plan_protocol`]'s answer, what it becomes once the page restarts an interrupted
/// recording, and the Individual model the conditions fly with.
#[derive(Resource, Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RemotePlan {
    /// [`plan_protocol`] without a restart, or why it cannot run.
    pub now: std::result::Result<ProtocolStart, PlanRefused>,
    /// The interrupted part (`intro`, or the variant's folder) and what "Run protocol" does
    /// once it is set aside.
    pub restart: Option<(String, ProtocolStart)>,
    /// The interrupted part as recorded, for a participant's page to go on with at its next
    /// trial (`session::going_on`); `None` when nothing is interrupted (or it cannot be read:
    /// `restart` stands).
    #[serde(default)]
    pub going_on: Option<super::going_on::GoingOn>,
    /// `models/individual.ron`, when the introduction saved it.
    pub individual: Option<String>,
    /// The page's visit as the server recorded it, with the row it assigned: the protocol
    /// follows that row, and `participant.ron` records it all.
    #[serde(default)]
    pub web: Option<WebRecord>,
}

/// Why the server's [`plan_protocol`] cannot run, as the page is told it (on the wire, the
/// message itself).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(transparent)]
pub struct PlanRefused(pub String);

impl RemotePlan {
    /// What [`plan_protocol`] would say on the server's folder; a restart asks the server to
    /// set the interrupted part aside.
    pub fn plan(&self, id: &str, restart: bool) -> Result<ProtocolStart> {
        match (&self.now, restart, &self.restart) {
            (Ok(ProtocolStart::Interrupted { .. }), true, Some((part, after))) => {
                ParticipantFolder::of(Path::new(""), id).set_aside(part)?;
                Ok(after.clone())
            }
            (now, _, _) => now.clone().map_err(|PlanRefused(m)| Error::refused(m)),
        }
    }
}

/// The [`RemotePlan`] for `id` on the server's sessions root (nothing is moved).
pub fn remote_plan(
    root: &Path,
    id: &str,
    variant: Variant,
    protocol: &ProtocolConfig,
) -> RemotePlan {
    let folder = ParticipantFolder::of(root, id);
    let dir = folder.dir();
    let now = plan_protocol(root, id, variant, protocol, false);
    let restart = match &now {
        Ok(ProtocolStart::Interrupted { .. }) if !participant_problems(dir, &[]).is_empty() => {
            Some((INTRO.to_string(), ProtocolStart::Full))
        }
        Ok(ProtocolStart::Interrupted { .. }) => read_run_folder(&folder.intro()).ok().map(|r| {
            (
                variant.as_str().to_string(),
                ProtocolStart::ConditionsOnly {
                    next_trial: r.next_trial(),
                },
            )
        }),
        _ => None,
    };
    let going_on = restart
        .as_ref()
        .and_then(|(part, _)| super::going_on::going_on(&folder, part).ok());
    let individual = std::fs::read_to_string(folder.individual_model()).ok();
    // A page is told of the participant's own folders, not of where the server keeps them.
    let root_shown = format!("{}/", root.display());
    let now = match now {
        Ok(ProtocolStart::Interrupted { message }) => Ok(ProtocolStart::Interrupted {
            message: message.replace(&root_shown, ""),
        }),
        Err(e) => Err(PlanRefused(e.to_string().replace(&root_shown, ""))),
        Ok(start) => Ok(start),
    };
    RemotePlan {
        now,
        restart,
        going_on,
        individual,
        web: None,
    }
}

/// A model as a person's `participant.ron` names it.
fn model_used(library: &ModelLibrary, c: Condition) -> ModelUsed {
    ModelUsed {
        from: library.origin(c).unwrap_or("none").to_string(),
        file: library.source(c).cloned(),
    }
}

/// A protocol session's recording, while the introduction is under way: where the variant's
/// folder goes once it ends.
#[derive(Resource, Debug, Clone)]
pub struct ProtocolRecording {
    pub participant: String,
    pub dir: PathBuf,
    pub variant: Variant,
    /// Whether the introduction is still being recorded in `intro/`.
    pub in_intro: bool,
    /// The participant's Latin-square row.
    pub row: usize,
    /// A visit to the study's web page (recorded in `participant.ron`).
    pub web: Option<WebRecord>,
}

impl ProtocolRecording {
    /// The writer of the session's first folder: `intro/`, or the variant's when only the
    /// conditions run.
    pub fn first_writer(&self) -> Result<RunWriter> {
        RunWriter::create_for_person(&self.part())
    }

    /// The folder being recorded: `intro`, or the variant's.
    pub fn part(&self) -> PathBuf {
        let folder = ParticipantFolder::at(&self.dir);
        if self.in_intro {
            folder.intro()
        } else {
            folder.session(self.variant)
        }
    }
}

/// The protocol of a participant on Latin-square row `row`, from `stage`.
pub fn participant_protocol(
    cfg: &SceneConfig,
    row: usize,
    ticks_per_second: f64,
    stage: Stage,
) -> Protocol {
    Protocol::at(cfg.protocol.clone(), row, ticks_per_second, stage)
}

/// Follows the protocol's phases in the tick's `Session` set.
pub struct RecordingPlugin;

impl Plugin for RecordingPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(
            FixedUpdate,
            leave_intro.in_set(crate::schedule::SessionSet::Recording),
        );
    }
}

/// When the introduction ends: `participant.ron` and the models are written, and the log
/// moves to the variant's folder before the first block's trial is recorded.
fn leave_intro(
    rec: Option<ResMut<ProtocolRecording>>,
    lander: Single<(Option<&mut ProtocolRun>, &mut RunLog, &ModelLibrary)>,
    time: Res<Time<Fixed>>,
    scene: Res<crate::state::Scene>,
    settings: Res<InputSettings>,
) {
    let (run, mut log, library) = lander.into_inner();
    let (Some(mut rec), Some(mut run)) = (rec, run) else {
        return;
    };
    let intro_over = matches!(
        log.phase,
        Some(Phase::Block(_) | Phase::Online | Phase::Finished)
    );
    if !rec.in_intro || !intro_over {
        return;
    }
    rec.in_intro = false;
    let training_trials = log
        .archive
        .iter()
        .flatten()
        .filter(|(t, _)| t.phase == Some(Phase::Training) && t.counts())
        .count() as u32;
    let result = write_participant(
        &rec,
        &settings.0,
        &run.protocol,
        training_trials,
        &log,
        library,
        &time,
        &scene,
    )
    .and_then(|()| {
        RunWriter::create_for_person(&ParticipantFolder::at(&rec.dir).session(rec.variant))
    });
    match result {
        Ok(w) => log.writer = Some(w),
        Err(e) => {
            // Nothing more is recorded; the menu shows why.
            log.writer = None;
            run.error = Some(e.to_string());
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn write_participant(
    rec: &ProtocolRecording,
    input: &InputConfig,
    protocol: &Protocol,
    training_trials: u32,
    log: &RunLog,
    library: &ModelLibrary,
    time: &Time<Fixed>,
    scene: &SceneConfig,
) -> Result<()> {
    let mut input_devices: Vec<String> = log
        .archive
        .iter()
        .flatten()
        .filter_map(|(t, _)| t.input_device.clone())
        .flat_map(|d| d.split('+').map(str::to_string).collect::<Vec<_>>())
        .collect();
    input_devices.sort();
    input_devices.dedup();
    ParticipantRecord {
        participant: Some(rec.participant.clone()),
        index: rec.row,
        pilot: Some(log.pilot.clone()),
        params: None,
        block_order: protocol.block_conditions(),
        training_trials,
        general_sources: None,
        ticks_per_second: Some(1.0 / time.timestep().as_secs_f64()),
        input: Some(input.clone()),
        input_devices: Some(input_devices),
        individual_model: Some(model_used(library, Condition::Individual)),
        general_model: Some(model_used(library, Condition::General)),
        expert_model: Some(ExpertUsed::Read(model_used(library, Condition::Expert))),
        mda_rule: scene.allocation.rule,
        protocol: protocol.cfg.clone(),
        online: (!scene.online.is_default()).then(|| scene.online.clone()),
        web: rec.web.clone(),
    }
    .write(&rec.dir)?;
    for c in [Condition::General, Condition::Expert] {
        let path = ParticipantFolder::at(&rec.dir)
            .model(c)
            .expect("a saved model");
        if let Some(m) = library.get(c)
            && !path.exists()
        {
            write_new_file(&path, &m.to_ron_string())?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_participant_folder_decides_what_run_protocol_does() {
        let tmp = tempfile::tempdir().unwrap();
        let cfg = ProtocolConfig::default();
        let plan = |v, restart| plan_protocol(tmp.path(), "P01", v, &cfg, restart);
        assert_eq!(
            plan(Variant::Nonlinear, false).ok(),
            Some(ProtocolStart::Full)
        );
        // Free play alone leaves the protocol to run.
        std::fs::create_dir_all(tmp.path().join("P01/free-play-x")).unwrap();
        assert_eq!(
            plan(Variant::Nonlinear, false).ok(),
            Some(ProtocolStart::Full)
        );
        // An introduction cut short: offered for a restart, naming the folder, no OS error.
        RunWriter::create(&tmp.path().join("P01/intro")).unwrap();
        let Ok(ProtocolStart::Interrupted { message }) = plan(Variant::Nonlinear, false) else {
            panic!("an interrupted introduction is offered for a restart");
        };
        assert!(
            message.contains("P01's introduction was interrupted (0 trials in"),
            "{message}"
        );
        assert!(message.contains("intro-interrupted-1"), "{message}");
        assert!(!message.contains("os error"), "{message}");
        // Restarted: the recording moves aside, whole, and the protocol runs from the start.
        assert_eq!(
            plan(Variant::Nonlinear, true).ok(),
            Some(ProtocolStart::Full)
        );
        let aside = tmp.path().join("P01/intro-interrupted-1");
        assert!(aside.join("intro/trials.csv").exists() && !tmp.path().join("P01/intro").exists());
        // A second interruption goes beside the first.
        RunWriter::create(&tmp.path().join("P01/intro")).unwrap();
        assert_eq!(
            plan(Variant::Nonlinear, true).ok(),
            Some(ProtocolStart::Full)
        );
        assert!(tmp.path().join("P01/intro-interrupted-2/intro").exists());
    }
}
