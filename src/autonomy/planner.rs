//! The autonomy as one value: a Koopman model, the planner on it, and the near-goal hand-over.

use super::horizon::Horizon;
use super::lqr::{LqrGain, lqr_gain};
use super::sac::Sac;
use super::sac_classic::SacClassic;
use super::state_space::{StateSpace, Vec7, lift};
use crate::config::AutonomyConfig;
use crate::config::PlannerKind;
use crate::config::learning::NS;
use crate::config::protocol::Variant;
use crate::learning::koopman::Koopman;
use std::sync::OnceLock;

/// The nonlinear variant's hand-over: the linear model's state space, the radius, and its LQR
/// gain once solved (`None` inside when a matrix to invert is singular).
struct Handover {
    ss: StateSpace,
    radius: f64,
    gain: OnceLock<Option<LqrGain>>,
}

/// The LQR gain of `ss` with the configured weights, tolerance and iteration cap (SPEC 6).
fn solve_lqr(c: &AutonomyConfig, ss: &StateSpace) -> Option<LqrGain> {
    lqr_gain(
        &ss.a,
        &ss.b0,
        &c.lqr_q,
        &c.lqr_r,
        c.lqr_tolerance,
        c.lqr_max_iterations,
    )
}

enum Engine {
    Sac(Box<Sac>),
    Classic(Box<SacClassic>),
    Lqr,
}

/// A planner on a model. `control` never returns NaN or infinity, and stays in [-1, 1].
pub(crate) struct Planner {
    pub(crate) kind: PlannerKind,
    ss: StateSpace,
    engine: Engine,
    /// The linear variant's gain (of `ss`); `None` for the nonlinear variant.
    lqr: Option<LqrGain>,
    /// The nonlinear variant's hand-over LQR, when enabled and its model given.
    handover: Option<Handover>,
    cfg: AutonomyConfig,
    /// Whether the last control came from the hand-over LQR.
    pub(crate) handed_over: bool,
    /// The state cost's weights and goal, for [`Planner::predicted_cost`].
    costs: Horizon,
}

impl Planner {
    /// `model` must be nonlinear for `sac`/`sac-classic` and linear for `lqr`; `handover` is the
    /// linear model on the same data (used only by the nonlinear variant, when enabled).
    pub(crate) fn new(
        cfg: &AutonomyConfig,
        variant: Variant,
        tick_seconds: f64,
        model: &Koopman,
        handover: Option<&Koopman>,
    ) -> Self {
        let kind = match variant {
            Variant::Linear => PlannerKind::Lqr,
            Variant::Nonlinear => match cfg.nonlinear_planner {
                PlannerKind::Lqr => PlannerKind::Sac,
                k => k,
            },
        };
        let engine = match kind {
            PlannerKind::Sac => Engine::Sac(Box::new(Sac::new(cfg))),
            PlannerKind::SacClassic => {
                Engine::Classic(Box::new(SacClassic::new(cfg, tick_seconds)))
            }
            PlannerKind::Lqr => Engine::Lqr,
        };
        let mut p = Self {
            kind,
            ss: StateSpace::from_koopman(model),
            engine,
            lqr: None,
            handover: None,
            cfg: cfg.clone(),
            handed_over: false,
            costs: Horizon::new(cfg),
        };
        p.set_gains(handover);
        p
    }

    /// A new model (Online, after each update): the state space and any LQR gain are recomputed.
    pub(crate) fn set_model(&mut self, model: &Koopman, handover: Option<&Koopman>) {
        self.ss = StateSpace::from_koopman(model);
        self.set_gains(handover);
    }

    /// The LQR gain of the linear variant, or the hand-over gain of the nonlinear one.
    fn set_gains(&mut self, handover: Option<&Koopman>) {
        let c = &self.cfg;
        match self.kind {
            // The linear variant's gain is of the planner's own model, whose state space is
            // already built (Online recomputes it every tick).
            PlannerKind::Lqr => {
                self.lqr = solve_lqr(c, &self.ss);
                self.handover = None;
            }
            _ => {
                self.lqr = None;
                self.handover = handover.filter(|_| c.handover).map(|m| Handover {
                    ss: StateSpace::from_koopman(m),
                    radius: c.handover_radius,
                    gain: OnceLock::new(),
                });
            }
        }
    }

    /// The LQR gain the planner falls back on: the linear variant's, or the hand-over gain of
    /// the nonlinear one (solved when first needed: Online gives a new model every tick, and
    /// most ticks are flown outside the radius).
    fn lqr(&self) -> Option<LqrGain> {
        match &self.handover {
            Some(h) => *h.gain.get_or_init(|| solve_lqr(&self.cfg, &h.ss)),
            None => self.lqr,
        }
    }

    /// Whether goal-relative state `x` is inside the hand-over radius of a hand-over gain.
    fn near(&self, x: &[f64; NS]) -> bool {
        self.handover
            .as_ref()
            .is_some_and(|h| x[0].hypot(x[1]) <= h.radius)
            && self.lqr().is_some()
    }

    /// A new trial: forget the plan.
    pub(crate) fn reset(&mut self) {
        match &mut self.engine {
            Engine::Sac(s) => s.reset(),
            Engine::Classic(s) => s.reset(),
            Engine::Lqr => {}
        }
    }

    /// The autonomy's control for goal-relative state `x`. Inside the hand-over radius the
    /// LQR control is applied, but SAC keeps planning every tick, as in the authors' code, so
    /// its warm start is fresh when the lander leaves the radius again.
    pub(crate) fn control(&mut self, x: &[f64; NS]) -> [f64; 2] {
        let near = self.near(x);
        self.handed_over = near;
        let planned = match &mut self.engine {
            Engine::Sac(s) => Some(s.control(&self.ss, x)),
            Engine::Classic(s) => Some(s.control(&self.ss, x)),
            Engine::Lqr => None,
        };
        let u = match planned {
            Some(u) if !near => u,
            _ => self.lqr().map_or([0.0; 2], |g| g.control(x)),
        };
        if u.iter().all(|v| v.is_finite()) {
            [u[0].clamp(-1.0, 1.0), u[1].clamp(-1.0, 1.0)]
        } else {
            [0.0; 2]
        }
    }
}

impl Planner {
    /// Rolls the model over the horizon from state `x`, where the control `first` is applied
    /// now: then the rest of SAC's plan, or the LQR law on the predicted state (inside the
    /// hand-over radius too). Calls `each` with every lifted state from `x` on; stops early if
    /// the model leaves the finite numbers.
    fn roll(&self, x: &[f64; NS], first: [f64; 2], mut each: impl FnMut(&Vec7)) {
        let plan: &[[f64; 2]] = match &self.engine {
            Engine::Sac(s) => s.plan(),
            Engine::Classic(s) => s.plan(),
            Engine::Lqr => &[],
        };
        let n = self.cfg.horizon.max(1);
        let mut z = lift(x);
        each(&z);
        for k in 0..n {
            let u = if k == 0 {
                first
            } else {
                let xs: [f64; NS] = std::array::from_fn(|i| z[i]);
                match plan.get(k - 1) {
                    Some(u) if !self.near(&xs) => *u,
                    planned => match self.lqr() {
                        Some(g) => g.control(&xs),
                        None => planned.copied().unwrap_or([0.0; 2]),
                    },
                }
            };
            let u = [u[0].clamp(-1.0, 1.0), u[1].clamp(-1.0, 1.0)];
            z = self.ss.step(&z, &u).0;
            if !z.iter().all(|v| v.is_finite()) {
                break;
            }
            each(&z);
        }
    }

    /// The model's predicted goal-relative (x, y, angle) over the horizon from state `x`, where
    /// the control `first` was just applied (see [`Planner::roll`]). For display only (the
    /// experimenter's ghost).
    pub(crate) fn predicted_path(&self, x: &[f64; NS], first: [f64; 2]) -> Vec<[f64; 3]> {
        let mut out = Vec::with_capacity(self.cfg.horizon.max(1) + 1);
        self.roll(x, first, |z| out.push([z[0], z[1], z[2]]));
        out
    }

    /// The planner's cost of applying `first` now and then following its plan: SAC's state cost
    /// (SPEC 6, the authors' line-search form: `1/2 e^T Q e` over the states, the last also
    /// `e^T Q_T e`) of the rollout of [`Planner::roll`]. Infinite if the model's prediction
    /// leaves the finite numbers. `arbitration` ranks its candidates by it.
    pub(crate) fn predicted_cost(&self, x: &[f64; NS], first: [f64; 2]) -> f64 {
        let n = self.cfg.horizon.max(1) + 1;
        let mut states = 0;
        let mut running = 0.0;
        let mut last = Vec7::zeros();
        self.roll(x, first, |z| {
            running += self.costs.stage(z, &self.costs.q);
            last = *z;
            states += 1;
        });
        if states < n {
            return f64::INFINITY;
        }
        running + 2.0 * self.costs.stage(&last, &self.costs.qt)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::autonomy::sac::tests::lander_like;
    use crate::config::Basis;

    #[test]
    fn each_planner_gives_finite_bounded_controls() {
        let nl = lander_like(Basis::Nonlinear);
        let lin = lander_like(Basis::Linear);
        for (variant, planner) in [
            (Variant::Nonlinear, PlannerKind::Sac),
            (Variant::Nonlinear, PlannerKind::SacClassic),
            (Variant::Linear, PlannerKind::Lqr),
        ] {
            let cfg = AutonomyConfig {
                nonlinear_planner: planner,
                ..AutonomyConfig::default()
            };
            let model = if variant == Variant::Linear {
                &lin
            } else {
                &nl
            };
            let mut p = Planner::new(&cfg, variant, 0.02, model, Some(&lin));
            assert_eq!(p.kind, planner);
            for x in [
                [0.0, 5.0, 0.0, 0.0, -3.0, 0.0],
                [1.0, 1.0, 0.2, 0.5, -0.5, 0.1],
                [f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0],
            ] {
                let u = p.control(&x);
                assert!(
                    u.iter().all(|v| v.is_finite() && v.abs() <= 1.0),
                    "{planner:?} {x:?}: {u:?}"
                );
            }
        }
    }

    #[test]
    fn the_nonlinear_variant_hands_over_to_lqr_near_the_goal() {
        let mut p = Planner::new(
            &AutonomyConfig::default(),
            Variant::Nonlinear,
            0.02,
            &lander_like(Basis::Nonlinear),
            Some(&lander_like(Basis::Linear)),
        );
        p.control(&[3.0, 3.0, 0.0, 0.0, 0.0, 0.0]);
        assert!(!p.handed_over);
        let solved = |p: &Planner| p.handover.as_ref().and_then(|h| h.gain.get().copied());
        assert_eq!(
            solved(&p),
            None,
            "the hand-over gain is solved only when needed"
        );
        p.control(&[1.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
        assert!(p.handed_over);
        // The gain solved on demand is the one of the hand-over model.
        let cfg = AutonomyConfig::default();
        let ss = StateSpace::from_koopman(&lander_like(Basis::Linear));
        let eager = solve_lqr(&cfg, &ss);
        assert!(eager.is_some());
        assert_eq!(solved(&p), Some(eager));
        // Inside the radius SAC keeps planning (the authors' code): its plan is not reset.
        let Engine::Sac(s) = &p.engine else {
            panic!("the nonlinear variant plans with SAC")
        };
        assert!(
            s.plan().iter().any(|u| u != &[0.0, 0.0]),
            "the plan was dropped inside the radius"
        );
        let cfg = AutonomyConfig {
            handover: false,
            ..AutonomyConfig::default()
        };
        let mut p = Planner::new(
            &cfg,
            Variant::Nonlinear,
            0.02,
            &lander_like(Basis::Nonlinear),
            Some(&lander_like(Basis::Linear)),
        );
        p.control(&[1.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
        assert!(!p.handed_over);
    }

    #[test]
    fn the_predicted_path_follows_the_model_over_the_horizon() {
        let model = lander_like(Basis::Nonlinear);
        let cfg = AutonomyConfig::default();
        let mut p = Planner::new(&cfg, Variant::Nonlinear, 0.02, &model, None);
        let x = [2.0, 4.0, 0.0, 0.5, -1.0, 0.0];
        let u = p.control(&x);
        let path = p.predicted_path(&x, u);
        assert_eq!(path.len(), cfg.horizon + 1);
        assert_eq!(path[0], [2.0, 4.0, 0.0]);
        // Its first step is the model's one-step prediction under the applied control.
        let ss = StateSpace::from_koopman(&model);
        let z1 = ss.step(&crate::autonomy::state_space::lift(&x), &u).0;
        assert!((path[1][0] - z1[0]).abs() < 1e-12 && (path[1][1] - z1[1]).abs() < 1e-12);
        // The lander moves right and down along it, as its velocity says.
        assert!(
            path[5][0] > path[0][0] && path[5][1] < path[0][1],
            "{path:?}"
        );
    }
}
