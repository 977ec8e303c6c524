//! What both SAC planners keep and do over their horizon of N ticks: the plan, the rolled-out
//! lifted states and input matrices, the adjoint, the state cost, and applying the plan's first
//! action.

use super::state_space::{Mat72, StateSpace, Vec7, lift};
use crate::config::AutonomyConfig;
use crate::config::LineSearchCost;
use crate::config::learning::NS;

#[derive(Debug, Clone)]
pub(crate) struct Horizon {
    /// The plan: one control per tick, the first applied next.
    pub(crate) plan: Vec<[f64; 2]>,
    /// A candidate plan (line searches).
    pub(crate) trial: Vec<[f64; 2]>,
    /// Lifted states `z_0..z_{N-1}` of the last rollout, and `B(z_k)`.
    pub(crate) z: Vec<Vec7>,
    pub(crate) b: Vec<Mat72>,
    /// `A z_0` of the last rollout: every candidate plan's first step starts from it.
    az0: Vec7,
    /// The adjoint `rho_0..rho_{N-1}`.
    pub(crate) rho: Vec<Vec7>,
    pub(crate) q: Vec7,
    pub(crate) qt: Vec7,
    pub(crate) xd: Vec7,
}

impl Horizon {
    pub(crate) fn new(cfg: &AutonomyConfig) -> Self {
        let n = cfg.horizon.max(1);
        // The weights on `psi_x`, the constant entry's last (0 unless the scene sets it).
        let (q, qt) = cfg.sac_weights();
        Self {
            plan: vec![[0.0; 2]; n],
            trial: vec![[0.0; 2]; n],
            z: vec![Vec7::zeros(); n],
            b: vec![Mat72::zeros(); n],
            az0: Vec7::zeros(),
            rho: vec![Vec7::zeros(); n],
            q: Vec7::from(q),
            qt: Vec7::from(qt),
            xd: Vec7::from_fn(|i, _| if i < NS { cfg.x_desired[i] } else { 0.0 }),
        }
    }

    pub(crate) fn len(&self) -> usize {
        self.plan.len()
    }

    /// Forget the plan (a new trial).
    pub(crate) fn reset(&mut self) {
        self.plan.iter_mut().for_each(|u| *u = [0.0; 2]);
    }

    /// `1/2 (z - xd)^T W (z - xd)`.
    #[inline]
    pub(crate) fn stage(&self, z: &Vec7, w: &Vec7) -> f64 {
        let e = z - self.xd;
        0.5 * e.component_mul(&e).dot(w)
    }

    /// Rolls the model from state `x` under the plan, keeping every `z_k` and `B(z_k)`;
    /// returns `z_0`.
    pub(crate) fn rollout(&mut self, ss: &StateSpace, x: &[f64; NS]) -> Vec7 {
        let n = self.len();
        self.z[0] = lift(x);
        self.az0 = ss.a * self.z[0];
        for k in 0..n {
            let b = ss.b(&self.z[k]);
            self.b[k] = b;
            // The state after the last tick is not kept.
            if k + 1 < n {
                let az = if k == 0 { self.az0 } else { ss.a * self.z[k] };
                self.z[k + 1] = StateSpace::next(&az, &b, &self.plan[k]);
            }
        }
        self.z[0]
    }

    /// The lifted state after `z`, the `k`-th state of a candidate plan from the last rollout's
    /// `z_0`, under `u`: [`StateSpace::step`], whose first step reuses the rollout's `A z_0` and
    /// `B(z_0)` (the same numbers).
    #[inline]
    pub(crate) fn next_of_plan(&self, ss: &StateSpace, k: usize, z: &Vec7, u: &[f64; 2]) -> Vec7 {
        if k == 0 {
            StateSpace::next(&self.az0, &self.b[0], u)
        } else {
            ss.step(z, u).0
        }
    }

    /// The line-search cost (SPEC 6 step 4) of the last rollout.
    pub(crate) fn rollout_cost(&self, kind: LineSearchCost) -> f64 {
        let n = self.len();
        let running: f64 = self.z[..n - 1].iter().map(|z| self.stage(z, &self.q)).sum();
        self.finish_cost(kind, running, &self.z[n - 1])
    }

    /// A rollout's line-search cost from `running`, the sum of `1/2 e^T Q e` over
    /// `z_0..z_{N-2}`, and the last state `z_{N-1}`: the authors' code weighs the last state
    /// with `Q` too and adds `e^T Q_T e` without the 1/2; the adjoint's cost adds
    /// `1/2 e^T Q_T e`.
    #[inline]
    pub(crate) fn finish_cost(&self, kind: LineSearchCost, running: f64, last: &Vec7) -> f64 {
        match kind {
            LineSearchCost::Code => {
                running + self.stage(last, &self.q) + 2.0 * self.stage(last, &self.qt)
            }
            LineSearchCost::Adjoint => running + self.stage(last, &self.qt),
        }
    }

    /// The adjoint of the last rollout: `rho_{N-1} = Q_T (z_{N-1} - xd)`,
    /// `rho_{k-1} = Q (z_k - xd) + A^T rho_k`.
    pub(crate) fn adjoint(&mut self, ss: &StateSpace) {
        let n = self.len();
        self.rho[n - 1] = (self.z[n - 1] - self.xd).component_mul(&self.qt);
        for k in (1..n).rev() {
            self.rho[k - 1] = (self.z[k] - self.xd).component_mul(&self.q) + ss.at * self.rho[k];
        }
    }

    /// Takes the plan's first action, shifts the plan left and appends 0. A non-finite action
    /// drops the whole plan and gives 0.
    pub(crate) fn pop_front(&mut self) -> [f64; 2] {
        let n = self.len();
        let u = self.plan[0];
        self.plan.rotate_left(1);
        self.plan[n - 1] = [0.0; 2];
        if u.iter().all(|v| v.is_finite()) {
            u
        } else {
            self.reset();
            [0.0; 2]
        }
    }
}
