//! The trial cycle: spawn, start push, flight, outcome, logs, next trial.

use super::log::{AbortCause, InputRecord, StepRow, TrialRow};
use super::writer::RunWriter;
use crate::bookkeeping::outcome;
use crate::config::online::SampleInput;
use crate::config::{AllocationRule, Condition};
use crate::lander::Lander;
use crate::schedule::{RecordOnExit, TickSet};
use crate::seed;
use crate::state::ActiveCondition;
use crate::state::AppliedCommand;
use crate::state::AutonomyCommand;
use crate::state::InputSource;
use crate::state::Observation;
use crate::state::OnlineSamples;
use crate::state::Outcome;
use crate::state::PilotCommand;
use crate::state::Scene;
use crate::state::TrialStart;
use crate::state::TrialState;
use crate::state::{Phase, TrialPhase};
use bevy::prelude::*;
use std::sync::{Arc, Mutex};

/// A lander's recorder: the writer (none when the run records nothing), which gets each tick's
/// row as it is flown, and the current trial's rows until it ends.
#[derive(Component)]
pub struct RunLog {
    pub writer: Option<RunWriter>,
    pub rows: Vec<StepRow>,
    /// A person's input settings, recorded with each trial (the game sets them; `None` for
    /// simulated pilots).
    pub settings: Option<InputRecord>,
    /// The input sources that gave the current trial's commands.
    devices: [bool; 3],
    /// The first write error, if any. Shared, so that whoever started the run can read it after
    /// the App is gone (the window's event loop consumes the App).
    pub error: Arc<Mutex<Option<String>>>,
    /// The pilot's name, for `trials.csv`.
    pub pilot: String,
    /// The protocol phase the trials belong to, for `trials.csv` (`free` outside a protocol).
    pub phase: Option<Phase>,
    /// When set, every finished trial is also kept here in memory (the study runner reads it).
    pub archive: Option<Vec<(TrialRow, Vec<StepRow>)>>,
    /// The MDA rule of the trial in flight, taken from the scene when it starts (SPEC 7:
    /// every output made with the non-default rule says so).
    pub mda_rule: AllocationRule,
    /// Under Online, the learner of the trial in flight (taken from the scene when it starts)
    /// and what it has learned in it so far; `None` under the other conditions.
    pub online: Option<(SampleInput, OnlineSamples)>,
    /// How the trial in flight began (its seed, first state and start push), so that it can be
    /// written as `aborted` when the App is dropped with it unrecorded (see the `Drop` impl).
    in_flight: Option<InFlight>,
    /// On a participant's web page, the page's attention (`view::web` keeps `now`); `None`
    /// elsewhere, and the columns stay empty.
    pub attention: Option<AttentionClock>,
}

/// What a participant's page says of their attention, counted from the page's opening.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Attention {
    pub hidden_seconds: f64,
    pub unfocused_seconds: f64,
    pub fullscreen_exits: u32,
}

/// [`Attention`] at the start of the trial in flight and now: the trial's row gets the
/// difference.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AttentionClock {
    pub at_start: Attention,
    pub now: Attention,
}

impl AttentionClock {
    /// The trial's share.
    pub fn in_trial(&self) -> Attention {
        Attention {
            hidden_seconds: (self.now.hidden_seconds - self.at_start.hidden_seconds).max(0.0),
            unfocused_seconds: (self.now.unfocused_seconds - self.at_start.unfocused_seconds)
                .max(0.0),
            fullscreen_exits: self
                .now
                .fullscreen_exits
                .saturating_sub(self.at_start.fullscreen_exits),
        }
    }
}

/// What `trials.csv` needs of a trial that has begun.
#[derive(Debug, Clone, Copy)]
struct InFlight {
    seed: u64,
    first_state: [f64; 6],
    force: [f64; 2],
}

impl InFlight {
    fn of(trial: &TrialState, start: Option<&TrialStart>) -> Self {
        Self {
            seed: trial.seed,
            first_state: trial.first_state,
            force: start.map_or([0.0, 0.0], |s| s.0.force),
        }
    }
}

/// The last line of defence for recorded data: when the App goes away with a trial in flight
/// that no exit system recorded (a render error or a lost window surface quits the game after
/// `Last` has run; a run stopped by its tick budget), its rows are written as `aborted`, as
/// the exit systems would have written them. A killed process (SIGKILL) is the one way out
/// that skips this.
impl Drop for RunLog {
    fn drop(&mut self) {
        let (Some(f), Some(last)) = (self.in_flight.take(), self.rows.last()) else {
            return;
        };
        if self.writer.is_none() {
            return;
        }
        let row = self.trial_row(
            last.trial,
            last.condition,
            (Outcome::Aborted, Some(AbortCause::Exit)),
            self.rows.len() as u32,
            f,
        );
        if let Some(w) = self.writer.as_mut()
            && let Err(e) = w.end_trial(&row)
        {
            use std::io::Write;
            let _ = writeln!(
                std::io::stderr(),
                "mbsc: could not record the trial in flight in {}: {e}",
                w.dir().display()
            );
        }
    }
}

impl Default for RunLog {
    fn default() -> Self {
        Self::new(None, "")
    }
}

impl RunLog {
    pub fn new(writer: Option<RunWriter>, pilot: &str) -> Self {
        Self {
            writer,
            rows: Vec::new(),
            settings: None,
            devices: [false; 3],
            error: Arc::default(),
            pilot: pilot.to_string(),
            phase: None,
            archive: None,
            mda_rule: AllocationRule::default(),
            online: None,
            in_flight: None,
            attention: None,
        }
    }

    /// The first write error, if any.
    pub fn first_error(&self) -> Option<String> {
        self.error.lock().ok().and_then(|e| e.clone())
    }

    /// The `trials.csv` row of trial `index`, begun as `f` says, ended by `outcome` (and, for
    /// `aborted`, its cause) after `ticks` recorded ticks.
    fn trial_row(
        &self,
        index: u32,
        condition: Condition,
        (outcome, aborted_by): (Outcome, Option<AbortCause>),
        ticks: u32,
        f: InFlight,
    ) -> TrialRow {
        let x0 = f.first_state;
        let settings = self.settings.unwrap_or_default();
        let away = self.attention.map(|a| a.in_trial());
        TrialRow {
            trial: index,
            condition,
            phase: self.phase,
            pilot: self.pilot.clone(),
            outcome,
            ticks,
            seed: f.seed,
            x0: x0[0] as f32,
            y0: x0[1] as f32,
            theta0: x0[2] as f32,
            xdot0: x0[3] as f32,
            ydot0: x0[4] as f32,
            thetadot0: x0[5] as f32,
            force_x: f.force[0] as f32,
            force_y: f.force[1] as f32,
            mda_rule: Some(self.mda_rule),
            aborted_by,
            dominant_hand: settings.dominant_hand,
            invert_side_axis: settings.invert_side_axis,
            dead_zone: settings.dead_zone.map(|d| d as f32),
            input_device: self.settings.map(|_| self.device_name()),
            online_learner: self.online.map(|o| o.0),
            online_samples: self.online.map(|o| o.1.learned),
            online_cut_main: self.online.map(|o| o.1.cut[0]),
            online_cut_side: self.online.map(|o| o.1.cut[1]),
            hidden_seconds: away.map(|a| a.hidden_seconds as f32),
            unfocused_seconds: away.map(|a| a.unfocused_seconds as f32),
            fullscreen_exits: away.map(|a| a.fullscreen_exits),
        }
    }

    /// The current trial's input sources as `trials.csv` names them.
    fn device_name(&self) -> String {
        let names: Vec<&str> = ["gamepad", "keyboard", "script"]
            .into_iter()
            .zip(self.devices)
            .filter_map(|(n, used)| used.then_some(n))
            .collect();
        if names.is_empty() {
            "none".into()
        } else {
            names.join("+")
        }
    }

    /// Keeps the first write error, for whoever started the run.
    fn keep_error(&self, e: std::io::Error) {
        if let (Some(w), Ok(mut first)) = (self.writer.as_ref(), self.error.lock())
            && first.is_none()
        {
            *first = Some(format!("writing to {}: {e}", w.dir().display()));
        }
    }

    /// A trial begins: the writer is told (a person's recording notes its start at once).
    fn begin_trial(&mut self, trial: &TrialState, condition: Condition, f: InFlight) {
        self.in_flight = Some(f);
        self.devices = [false; 3];
        if let Some(a) = self.attention.as_mut() {
            a.at_start = a.now;
        }
        let row = self.trial_row(trial.index, condition, (Outcome::Aborted, None), 0, f);
        if let Some(w) = self.writer.as_mut()
            && let Err(e) = w.begin_trial(&row)
        {
            self.keep_error(e);
        }
    }

    /// One tick's row: to the writer at once, and kept for the trial's end.
    fn record_step(&mut self, row: StepRow, source: InputSource) {
        match source {
            InputSource::Gamepad => self.devices[0] = true,
            InputSource::Keyboard => self.devices[1] = true,
            InputSource::Script => self.devices[2] = true,
            InputSource::None => {}
        }
        if let Some(w) = self.writer.as_mut()
            && let Err(e) = w.write_step(&row)
        {
            self.keep_error(e);
        }
        self.rows.push(row);
    }

    fn finish_trial(
        &mut self,
        trial: &TrialState,
        condition: Condition,
        ended: (Outcome, Option<AbortCause>),
        start: Option<&TrialStart>,
    ) {
        let begun = self.in_flight.unwrap_or_else(|| InFlight::of(trial, start));
        let row = self.trial_row(trial.index, condition, ended, trial.step, begun);
        if let Some(w) = self.writer.as_mut()
            && let Err(e) = w.end_trial(&row)
        {
            self.keep_error(e);
        }
        if let Some(a) = self.archive.as_mut() {
            a.push((row, std::mem::take(&mut self.rows)));
        }
        self.rows.clear();
        self.in_flight = None;
    }
}

/// Outcomes, the trial counter and the logs, in the tick's `Bookkeeping` set.
pub struct TrialPlugin;

impl Plugin for TrialPlugin {
    fn build(&self, app: &mut App) {
        // What a lander needs from bookkeeping: its log, and what the Online learner learned in
        // the trial (for its row).
        app.register_required_components::<Lander, RunLog>()
            .register_required_components::<Lander, OnlineSamples>()
            .add_systems(FixedUpdate, bookkeep.in_set(TickSet::Bookkeeping))
            .add_systems(Last, keep_unfinished_trial_on_exit.in_set(RecordOnExit));
    }
}

/// What bookkeeping reads and writes of each lander.
type Books<'a> = (
    &'a mut TrialState,
    &'a mut RunLog,
    &'a Observation,
    &'a PilotCommand,
    &'a AutonomyCommand,
    &'a AppliedCommand,
    &'a ActiveCondition,
    Option<&'a TrialStart>,
    &'a OnlineSamples,
);

fn bookkeep(scene: Res<Scene>, mut landers: Query<Books>) {
    for (mut trial, mut log, obs, human, autonomy, applied, condition, start, online) in
        &mut landers
    {
        bookkeep_one(
            &scene,
            &mut trial,
            &mut log,
            (obs, human, autonomy, applied),
            condition,
            start,
            online,
        );
    }
}

fn bookkeep_one(
    scene: &Scene,
    trial: &mut TrialState,
    log: &mut RunLog,
    (obs, human, autonomy, applied): (
        &Observation,
        &PilotCommand,
        &AutonomyCommand,
        &AppliedCommand,
    ),
    condition: &ActiveCondition,
    start: Option<&TrialStart>,
    online: &OnlineSamples,
) {
    match trial.phase {
        TrialPhase::Kick => {
            trial.phase = TrialPhase::Flying;
            trial.step = 0;
            trial.first_state = obs.x;
            log.mda_rule = scene.allocation.rule;
            log.online = (condition.0 == Condition::Online).then(|| {
                let none = OnlineSamples::default().of(trial.index);
                (scene.online.sample_input, none)
            });
            let begun = InFlight::of(trial, start);
            log.begin_trial(trial, condition.0, begun);
            return;
        }
        TrialPhase::Flying => {}
        TrialPhase::Spawn | TrialPhase::Done => return,
    }
    let x = obs.prev;
    let ua = autonomy.0;
    let row = StepRow {
        trial: trial.index,
        step: trial.step,
        x: x[0] as f32,
        y: x[1] as f32,
        theta: x[2] as f32,
        xdot: x[3] as f32,
        ydot: x[4] as f32,
        thetadot: x[5] as f32,
        u1: human.u[0] as f32,
        u2: human.u[1] as f32,
        ua1: ua.map(|u| u[0] as f32),
        ua2: ua.map(|u| u[1] as f32),
        applied1: applied.u[0] as f32,
        applied2: applied.u[1] as f32,
        admitted1: u8::from(applied.admitted[0]),
        admitted2: u8::from(applied.admitted[1]),
        condition: condition.0,
    };
    log.record_step(row, human.source);
    if let Some(o) = log.online.as_mut() {
        o.1 = online.of(trial.index);
    }
    trial.step += 1;
    trial.total_ticks += 1;
    let Some(outcome) = outcome::judge(scene, &obs.x, obs.contacts, trial.step) else {
        return;
    };
    log.finish_trial(trial, condition.0, (outcome, None), start);
    end_trial(trial, outcome);
}

fn end_trial(trial: &mut TrialState, outcome: Outcome) {
    *trial.counts.entry(outcome).or_default() += 1;
    trial.last_outcome = Some(outcome);
    trial.trials_done += 1;
    if trial.max_trials.is_some_and(|m| trial.trials_done >= m) {
        trial.phase = TrialPhase::Done;
    } else {
        trial.index += 1;
        trial.seed = seed::trial_seed(trial.run_seed, trial.index);
        trial.phase = TrialPhase::Spawn;
        trial.step = 0;
    }
}

/// Ends the current trial as `aborted` for `cause` (its rows are written) and readies the
/// next one; a trial that has not started yet is simply started again.
///
/// With [`AbortCause::Restart`] the trial is flown again: the attempt keeps its row (marked
/// `restart`) but is not a trial done, so the protocol still gets every trial of its phase, and
/// the next attempt has a trial number (and seed) of its own. Any other cause ends the trial as
/// the protocol counts it.
pub fn abort_trial(
    trial: &mut TrialState,
    log: &mut RunLog,
    condition: &ActiveCondition,
    start: Option<&TrialStart>,
    cause: AbortCause,
) {
    match trial.phase {
        TrialPhase::Flying => {
            log.finish_trial(trial, condition.0, (Outcome::Aborted, Some(cause)), start);
            if cause == AbortCause::Restart {
                trial.last_outcome = None;
                trial.index += 1;
                trial.seed = seed::trial_seed(trial.run_seed, trial.index);
                trial.phase = TrialPhase::Spawn;
                trial.step = 0;
            } else {
                end_trial(trial, Outcome::Aborted);
            }
        }
        TrialPhase::Kick => trial.phase = TrialPhase::Spawn,
        TrialPhase::Spawn | TrialPhase::Done => {}
    }
}

/// When the program stops during a trial, each lander's rows are written with outcome `aborted`.
fn keep_unfinished_trial_on_exit(
    mut exits: MessageReader<AppExit>,
    mut landers: Query<(
        &mut TrialState,
        &mut RunLog,
        &ActiveCondition,
        Option<&TrialStart>,
    )>,
) {
    if exits.read().next().is_none() {
        return;
    }
    for (mut trial, mut log, condition, start) in &mut landers {
        if trial.phase != TrialPhase::Flying || log.rows.is_empty() {
            continue;
        }
        log.finish_trial(
            &trial,
            condition.0,
            (Outcome::Aborted, Some(AbortCause::Exit)),
            start,
        );
        end_trial(&mut trial, Outcome::Aborted);
        trial.phase = TrialPhase::Done;
    }
}
