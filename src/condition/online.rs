//! Online Koopman: the autonomy plans on a model learned live, from the paper's naive start,
//! and learns only from the ticks whose human input MDA admitted (SPEC 5 and 8).
//!
//! A sample is the transition from tick t to t+1, `psi(x_t, u_t) -> psi(x_{t+1}, u_{t+1})`, so
//! it is learned at tick t+1 once the human's input `u_{t+1}` is known, and only if tick t was
//! admitted, both ticks are in the same trial and it is no reset jump. A tick is admitted when
//! MDA passed the human's input on any axis, as in the authors' code
//! (`online_model_based_shared_control_script.py` sets `update_koopman` when the main or the
//! side thruster agrees); under the inner-product rule both axes pass or neither does. After each
//! update the planner gets the new model (and, for LQR, a new gain). The learner lives for the
//! session: switching away and back to Online keeps what it learned (same variant).
//!
//! The scene's `online` section names where this learner may differ from the authors' node
//! (`docs/fidelity.md`): `sample_input` (the raw input by default, as theirs; or the applied
//! control), `gate` (tick t's verdict by default; theirs is t+1's), `reset_skips_next`
//! (theirs skips the transition after a reset jump too), `pinv_tolerance` and
//! `planner_weights` (the offline weights by default; theirs has its own).

use crate::autonomy::planner::Planner;
use crate::autonomy::planning::ActivePlanner;
use crate::condition::{Condition, ConditionStatus, Installing, add_installer, each_due};
use crate::config::Basis;
use crate::config::OnlineStart;
use crate::config::SceneConfig;
use crate::config::Variant;
use crate::config::learning::NS;
use crate::config::online::{GateTick, SampleInput};
use crate::learning::data::is_reset;
use crate::learning::koopman::{Koopman, OnlineKoopman};
use crate::physics::lander_body::{main_power, side_power};
use crate::schedule::TickSet;
use crate::seed;
use crate::state::ActiveCondition;
use crate::state::AppliedCommand;
use crate::state::Observation;
use crate::state::OnlineSamples;
use crate::state::PilotCommand;
use crate::state::Scene;
use crate::state::{TrialPhase, TrialState};
use bevy::prelude::*;
use nalgebra::DMatrix;

#[derive(Debug, Clone, Copy, PartialEq)]
struct Pending {
    trial: u32,
    x: [f64; NS],
    u: [f64; 2],
    admitted: bool,
    /// Whether MDA cut a thrust of the human's on the main and the side axis at this tick
    /// ([`thrust_cut`]).
    cut: [bool; 2],
    /// The transition into this tick was a reset jump, and the scene's `online.reset_skips_next`
    /// skips the one out of it too.
    after_reset: bool,
}

/// A lander's live model.
#[derive(Component, Debug, Clone)]
pub struct OnlineLearner {
    pub variant: Variant,
    pub learner: OnlineKoopman,
    /// The nonlinear variant's linear model for the near-goal hand-over, learned alongside.
    pub handover: Option<OnlineKoopman>,
    /// Samples learned so far.
    pub updates: u64,
    /// The (x, y) error of the model's one-step prediction of the last learned transition,
    /// before learning it.
    pub last_one_step_error: Option<f64>,
    pending: Option<Pending>,
    /// Scratch for psi(x_t, u_t) and psi(x_{t+1}, u_{t+1}): the variant's basis, then linear.
    psi: (Vec<f64>, Vec<f64>),
    psi_linear: (Vec<f64>, Vec<f64>),
}

fn naive(basis: Basis, start: OnlineStart, seed: u64) -> Koopman {
    match start {
        OnlineStart::Uniform => Koopman::naive(
            basis,
            &mut seed::stream(seed, seed::ONLINE_STREAM ^ basis.len() as u64),
        ),
        OnlineStart::Constant(v) => {
            Koopman::with_k(basis, DMatrix::from_element(basis.len(), basis.len(), v))
        }
    }
}

impl OnlineLearner {
    /// A naive learner for `variant`, its random start drawn from `seed`.
    pub fn new(scene: &SceneConfig, variant: Variant, seed: u64) -> Self {
        let start = scene.learning.online_start;
        let make = |b: Basis| {
            let mut l = OnlineKoopman::new(naive(b, start, seed));
            l.refresh_every = scene.learning.online_refresh_every;
            l.pinv_relative = scene.online.pinv_tolerance.relative(b.len());
            l
        };
        let n = variant.basis().len();
        Self {
            variant,
            learner: make(variant.basis()),
            handover: (variant == Variant::Nonlinear).then(|| make(Basis::Linear)),
            updates: 0,
            last_one_step_error: None,
            pending: None,
            psi: (vec![0.0; n], vec![0.0; n]),
            psi_linear: (
                vec![0.0; Basis::Linear.len()],
                vec![0.0; Basis::Linear.len()],
            ),
        }
    }
}

pub struct OnlineKoopmanPlugin;

impl Plugin for OnlineKoopmanPlugin {
    fn build(&self, app: &mut App) {
        add_installer(app, crate::schedule::ConditionSet::Online, install);
        app.add_systems(FixedUpdate, learn.in_set(TickSet::Learning));
    }
}

fn install(
    mut commands: Commands,
    scene: Res<Scene>,
    mut landers: Query<Installing>,
    mut learners: Query<(&TrialState, Option<&mut OnlineLearner>)>,
) {
    each_due(&mut landers, &[Condition::Online], |e, _, v, _| {
        let Ok((trial, learner)) = learners.get_mut(e) else {
            return (None, ConditionStatus::default());
        };
        let fresh;
        let l = match learner {
            Some(l) if l.variant == v => l.into_inner(),
            _ => {
                fresh = OnlineLearner::new(&scene, v, trial.run_seed);
                commands.entity(e).insert(fresh.clone());
                &fresh
            }
        };
        // The Online condition's own weights when the scene sets them (`online.planner_weights`).
        let planner = Planner::new(
            &scene.online.autonomy(&scene.autonomy),
            v,
            scene.physics.dt,
            &l.learner.model,
            l.handover.as_ref().map(|h| &h.model),
        );
        let status = ConditionStatus {
            installed: Some((Condition::Online, v)),
            error: None,
        };
        (Some(planner), status)
    });
}

/// Whether MDA cut a thrust on the main and on the side axis: the engine that the raw input
/// `raw` fires differs from the one the applied control fires (a raw input inside an engine's
/// dead band, cut or not, fires nothing either way).
pub(crate) fn thrust_cut(scene: &SceneConfig, raw: [f64; 2], applied: [f64; 2]) -> [bool; 2] {
    let side = |u: f64| side_power(u, scene.engines.side_threshold);
    [
        main_power(raw[0]) != main_power(applied[0]),
        side(raw[1]) != side(applied[1]),
    ]
}

/// What the Online learner reads and writes of each lander.
type Learning<'a> = (
    &'a ActiveCondition,
    &'a TrialState,
    &'a Observation,
    &'a PilotCommand,
    &'a AppliedCommand,
    &'a mut OnlineLearner,
    &'a mut ActivePlanner,
    &'a mut OnlineSamples,
);

fn learn(scene: Res<Scene>, mut landers: Query<Learning>) {
    for (condition, trial, obs, human, applied, mut l, mut planner, mut samples) in &mut landers {
        if condition.0 != Condition::Online {
            continue;
        }
        if trial.phase != TrialPhase::Flying {
            l.pending = None;
            continue;
        }
        let inputs = (obs, human, applied);
        learn_one(&scene, trial, inputs, &mut l, &mut planner, &mut samples);
    }
}

fn learn_one(
    scene: &SceneConfig,
    trial: &TrialState,
    (obs, human, applied): (&Observation, &PilotCommand, &AppliedCommand),
    l: &mut OnlineLearner,
    planner: &mut ActivePlanner,
    samples: &mut OnlineSamples,
) {
    let tick = Tick {
        trial: trial.index,
        x: obs.prev,
        raw: human.u,
        applied: applied.u,
        admitted: applied.admitted,
    };
    let Some(cut) = l.learn_tick(scene, &tick) else {
        return;
    };
    let mut counts = samples.of(trial.index);
    counts.learned += 1;
    for (n, cut) in counts.cut.iter_mut().zip(cut) {
        *n += u32::from(cut);
    }
    *samples = counts;
    if let Some(pl) = planner.0.as_mut() {
        pl.set_model(&l.learner.model, l.handover.as_ref().map(|h| &h.model));
    }
}

/// What the learner sees of one flying tick: the state before it (`Observation::prev`), the
/// human's raw input, the control applied and MDA's verdict per axis. A row of `steps.csv`
/// holds the same (`session::going_on` reads it back), so a recorded session can be learned
/// again.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tick {
    pub trial: u32,
    pub x: [f64; NS],
    pub raw: [f64; 2],
    pub applied: [f64; 2],
    pub admitted: [bool; 2],
}

impl OnlineLearner {
    /// Tick `t` of a flight under Online: learns the transition into it when the scene's rules
    /// admit it (module text), and keeps it pending for the next. Returns the learned sample's
    /// thrust cuts ([`thrust_cut`]) when one was learned.
    pub fn learn_tick(&mut self, scene: &SceneConfig, t: &Tick) -> Option<[bool; 2]> {
        let online = &scene.online;
        // The control a sample pairs with its transition (`online.sample_input`).
        let u = match online.sample_input {
            SampleInput::Raw => t.raw,
            SampleInput::Applied | SampleInput::AppliedEveryTick => t.applied,
        };
        let x = t.x;
        let admitted_now = match online.sample_input {
            SampleInput::AppliedEveryTick => true,
            _ => t.admitted.iter().any(|a| *a),
        };
        let prev = self.pending.take();
        let jump = prev.is_some_and(|p| is_reset(&p.x, &x, scene.learning.reset_jump));
        let mut learned = None;
        if let Some(p) = prev
            && p.trial == t.trial
            && !jump
            && !p.after_reset
            // Which tick's verdict gates the sample (`online.gate`).
            && match online.gate {
                GateTick::Made => p.admitted,
                GateTick::Next => admitted_now,
            }
        {
            let basis = self.variant.basis();
            basis.eval(&p.x, &p.u, &mut self.psi.0);
            basis.eval(&x, &u, &mut self.psi.1);
            let z = self.learner.model.predict_psi_x(&self.psi.0);
            self.last_one_step_error = Some((z[0] - x[0]).hypot(z[1] - x[1]));
            self.learner.update(&self.psi.0, &self.psi.1);
            if let Some(h) = self.handover.as_mut() {
                Basis::Linear.eval(&p.x, &p.u, &mut self.psi_linear.0);
                Basis::Linear.eval(&x, &u, &mut self.psi_linear.1);
                h.update(&self.psi_linear.0, &self.psi_linear.1);
            }
            self.updates += 1;
            learned = Some(p.cut);
        }
        self.pending = Some(Pending {
            trial: t.trial,
            x,
            u,
            admitted: admitted_now,
            cut: thrust_cut(scene, t.raw, t.applied),
            after_reset: jump && online.reset_skips_next,
        });
        learned
    }

    /// The learner a session had after `trials` (each its flying ticks, in the order flown):
    /// a naive one from `seed`, as [`OnlineLearner::new`], taught each tick again. A page that
    /// goes on with an interrupted session (`session::going_on`) rebuilds its Online model so.
    pub fn relearned(
        scene: &SceneConfig,
        variant: Variant,
        seed: u64,
        trials: &[Vec<Tick>],
    ) -> Self {
        let mut l = Self::new(scene, variant, seed);
        for ticks in trials {
            // Between trials the learner holds nothing pending, as in flight (`learn`).
            l.pending = None;
            for t in ticks {
                l.learn_tick(scene, t);
            }
        }
        l.pending = None;
        l
    }
}
