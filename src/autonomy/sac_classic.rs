//! `sac-classic`: Sequential Action Control as Ansari and Murphey (2016) give it, on the
//! discrete Koopman model (SPEC 6, option).
//!
//! Each tick: roll out the nominal control `u1` (what is left of earlier actions, 0 elsewhere);
//! adjoint `rho`; at each tick of the horizon the optimal action
//! `u2* = (Lambda + R^T)^-1 (Lambda u1 + B^T rho alpha_d)`, `Lambda = B^T rho rho^T B`,
//! `alpha_d = lambda J0`; pick the application time that minimises the mode-insertion gradient
//! `dJ/dlambda = rho^T B (u2* - u1)` (act only if it is negative); saturate; then halve the
//! duration from `max_duration` (at most `halvings` times) until the cost with the action falls
//! below `J0`. The action is written into the nominal plan; the first tick of the plan is applied.

use super::cost::sat;
use super::horizon::Horizon;
use super::state_space::StateSpace;
use crate::config::AutonomyConfig;
use crate::config::learning::NS;
use nalgebra::{Matrix2, Vector2};

#[derive(Debug, Clone)]
pub(crate) struct SacClassic {
    h: Horizon,
    r: [f64; 2],
    lambda: f64,
    max_ticks: usize,
    halvings: u32,
    /// Cost of the nominal plan and of the chosen one, last tick.
    pub(crate) last_cost_before: f64,
    pub(crate) last_cost: f64,
}

impl SacClassic {
    /// The plan after this tick's action (the next tick's control first).
    pub(crate) fn plan(&self) -> &[[f64; 2]] {
        &self.h.plan
    }

    pub(crate) fn new(cfg: &AutonomyConfig, tick_seconds: f64) -> Self {
        Self {
            h: Horizon::new(cfg),
            r: cfg.r,
            lambda: cfg.classic_lambda,
            max_ticks: ((cfg.classic_max_duration / tick_seconds).round() as usize).max(1),
            halvings: cfg.classic_halvings,
            last_cost_before: 0.0,
            last_cost: 0.0,
        }
    }

    pub(crate) fn reset(&mut self) {
        self.h.reset();
    }

    /// Cost of `plan` from the last rollout's `z_0`, with the control term.
    fn cost(&self, ss: &StateSpace, plan: &[[f64; 2]]) -> f64 {
        let n = plan.len();
        let mut z = self.h.z[0];
        let mut j = 0.0;
        for (k, u) in plan[..n - 1].iter().enumerate() {
            j += self.h.stage(&z, &self.h.q)
                + 0.5 * (self.r[0] * u[0] * u[0] + self.r[1] * u[1] * u[1]);
            z = self.h.next_of_plan(ss, k, &z, u);
        }
        j + self.h.stage(&z, &self.h.qt)
    }

    pub(crate) fn control(&mut self, ss: &StateSpace, x: &[f64; NS]) -> [f64; 2] {
        let n = self.h.len();
        self.h.rollout(ss, x);
        let j0 = self.cost(ss, &self.h.plan);
        self.last_cost_before = j0;
        self.last_cost = j0;
        self.h.adjoint(ss);
        let alpha = self.lambda * j0;
        let r = Matrix2::from_diagonal(&Vector2::new(self.r[0], self.r[1]));
        let mut best: Option<(usize, f64, [f64; 2])> = None;
        for k in 0..n {
            let g: Vector2<f64> = self.h.b[k].transpose() * self.h.rho[k];
            let u1 = Vector2::new(self.h.plan[k][0], self.h.plan[k][1]);
            let lam = g * g.transpose();
            let Some(inv) = (lam + r.transpose()).try_inverse() else {
                continue;
            };
            let u2 = inv * (lam * u1 + g * alpha);
            let grad = g.dot(&(u2 - u1));
            if grad.is_finite() && best.is_none_or(|(_, b, _)| grad < b) {
                best = Some((k, grad, sat([u2[0], u2[1]])));
            }
        }
        if let Some((tau, _, ua)) = best.filter(|b| b.1 < 0.0) {
            let mut ticks = self.max_ticks;
            for _ in 0..=self.halvings {
                let start = tau.saturating_sub(ticks / 2);
                let end = (start + ticks).min(n);
                self.h.trial.copy_from_slice(&self.h.plan);
                for u in &mut self.h.trial[start..end] {
                    *u = ua;
                }
                let j = self.cost(ss, &self.h.trial);
                if j.is_finite() && j < j0 {
                    std::mem::swap(&mut self.h.plan, &mut self.h.trial);
                    self.last_cost = j;
                    break;
                }
                if ticks == 1 {
                    break;
                }
                ticks = ticks.div_ceil(2);
            }
        }
        self.h.pop_front()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::autonomy::sac::tests::lander_like;
    use crate::config::Basis;

    #[test]
    fn classic_sac_lowers_the_cost_and_fires_the_main_engine_when_falling() {
        let ss = StateSpace::from_koopman(&lander_like(Basis::Nonlinear));
        let mut sac = SacClassic::new(&AutonomyConfig::default(), 0.02);
        let mut fired = false;
        for _ in 0..3 {
            let u = sac.control(&ss, &[0.0, 3.0, 0.0, 0.0, -3.0, 0.0]);
            assert!(sac.last_cost <= sac.last_cost_before);
            assert!(u.iter().all(|v| v.is_finite() && v.abs() <= 1.0));
            fired |= u[0] > 0.0;
        }
        assert!(fired);
    }
}
