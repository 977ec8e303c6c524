//! `sac`: the study's Sequential Action Control (SPEC 6), a receding-horizon gradient step.
//!
//! Keep a plan `U` of N ticks (initially 0). Each tick: roll the model forward under `U`;
//! adjoint backward `rho_{N-1} = Q_T (x_{N-1} - xd)`, `rho_{k-1} = Q (x_k - xd) + A^T rho_k`;
//! direction `u*_k = -R^-1 B(x_k)^T rho_k`; backtrack `U' = sat(U + base^k u*)` for
//! `k = 1..=steps` and keep the first whose (state-only) cost does not exceed the old one, else
//! keep `U`; apply `U'_0`, shift the plan left and append 0. The cost compared is the authors'
//! code's by default ([`LineSearchCost`]).

use super::cost::sat;
use super::horizon::Horizon;
use super::state_space::StateSpace;
use crate::config::AutonomyConfig;
use crate::config::LineSearchCost;
use crate::config::learning::NS;
use nalgebra::Vector2;

#[derive(Debug, Clone)]
pub(crate) struct Sac {
    h: Horizon,
    dir: Vec<[f64; 2]>,
    r_inv: [f64; 2],
    base: f64,
    steps: u32,
    cost_kind: LineSearchCost,
    /// Planned cost of the plan that was applied, last tick (for tests and the overlay).
    pub(crate) last_cost: f64,
    /// Planned cost before the update, last tick.
    pub(crate) last_cost_before: f64,
}

impl Sac {
    pub(crate) fn new(cfg: &AutonomyConfig) -> Self {
        let h = Horizon::new(cfg);
        Self {
            dir: vec![[0.0; 2]; h.len()],
            h,
            r_inv: cfg.r.map(|r| 1.0 / r),
            base: cfg.backtrack_base,
            steps: cfg.backtrack_steps,
            cost_kind: cfg.line_search_cost,
            last_cost: 0.0,
            last_cost_before: 0.0,
        }
    }

    /// Forget the plan (a new trial).
    pub(crate) fn reset(&mut self) {
        self.h.reset();
    }

    pub(crate) fn plan(&self) -> &[[f64; 2]] {
        &self.h.plan
    }

    /// State-only line-search cost of `plan` from the last rollout's `z_0`.
    fn cost(&self, ss: &StateSpace, plan: &[[f64; 2]]) -> f64 {
        let n = plan.len();
        let mut z = self.h.z[0];
        let mut j = 0.0;
        for (k, u) in plan[..n - 1].iter().enumerate() {
            j += self.h.stage(&z, &self.h.q);
            z = self.h.next_of_plan(ss, k, &z, u);
        }
        self.h.finish_cost(self.cost_kind, j, &z)
    }

    /// The control for state `x`; the plan advances one tick.
    pub(crate) fn control(&mut self, ss: &StateSpace, x: &[f64; NS]) -> [f64; 2] {
        let n = self.h.len();
        // (1) Rollout under the plan, keeping each B(x_k).
        self.h.rollout(ss, x);
        let j_old = self.h.rollout_cost(self.cost_kind);
        // (2) Adjoint and (3) the descent direction at each tick.
        self.h.adjoint(ss);
        for k in 0..n {
            let g: Vector2<f64> = self.h.b[k].transpose() * self.h.rho[k];
            self.dir[k] = [-self.r_inv[0] * g[0], -self.r_inv[1] * g[1]];
        }
        // (4) Backtracking.
        self.last_cost_before = j_old;
        self.last_cost = j_old;
        let mut step = 1.0;
        for _ in 0..self.steps {
            step *= self.base;
            for k in 0..n {
                let (u, d) = (self.h.plan[k], self.dir[k]);
                self.h.trial[k] = sat([u[0] + step * d[0], u[1] + step * d[1]]);
            }
            let j = self.cost(ss, &self.h.trial);
            if j.is_finite() && j <= j_old {
                std::mem::swap(&mut self.h.plan, &mut self.h.trial);
                self.last_cost = j;
                break;
            }
        }
        // (5) Apply the first action; shift the plan.
        self.h.pop_front()
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::autonomy::state_space::Vec7;
    use crate::config::Basis;
    use crate::learning::koopman::Koopman;
    use nalgebra::DMatrix;

    /// A lander-like known model: x' = x + dt v, v' = v + dt (thrust), gravity in the constant.
    pub(crate) fn lander_like(basis: Basis) -> Koopman {
        let dt = 0.02;
        let n = basis.len();
        let mut m = DMatrix::<f64>::zeros(n, n); // M = K^T: row i predicts psi_i.
        for i in 0..6 {
            m[(i, i)] = 1.0;
        }
        for i in 0..3 {
            m[(i, i + 3)] = dt;
        }
        m[(6, 6)] = 1.0;
        m[(4, 6)] = -10.0 * dt; // gravity
        m[(4, 7)] = 0.5; // main engine: up
        m[(5, 8)] = -0.3; // side engine: turns
        m[(3, 2)] = -10.0 * dt; // a tilt accelerates sideways
        Koopman::with_k(basis, m.transpose())
    }

    #[test]
    fn sac_lowers_the_planned_cost_on_a_known_model() {
        for basis in [Basis::Linear, Basis::Nonlinear] {
            let ss = StateSpace::from_koopman(&lander_like(basis));
            let mut sac = Sac::new(&AutonomyConfig::default());
            let x = [1.0, 3.0, 0.1, 0.0, -2.0, 0.0];
            let u = sac.control(&ss, &x);
            assert!(
                sac.last_cost < sac.last_cost_before,
                "{basis}: {} !< {}",
                sac.last_cost,
                sac.last_cost_before
            );
            // Falling fast: the planner fires the main engine.
            assert!(u[0] > 0.0, "{basis}: {u:?}");
            assert!(u.iter().all(|v| v.abs() <= 1.0));
        }
    }

    #[test]
    fn the_line_search_costs_are_the_codes_and_the_adjoints() {
        let ss = StateSpace::from_koopman(&lander_like(Basis::Nonlinear));
        let cfg = AutonomyConfig::default();
        let x = [1.0, 3.0, 0.1, 0.5, -2.0, 0.1];
        // 1/2 e^T W e by hand (x_d = 0, so e is the state part of z).
        let quad = |z: &Vec7, w: &[f64; 6]| (0..6).map(|i| 0.5 * w[i] * z[i] * z[i]).sum::<f64>();
        for kind in [LineSearchCost::Code, LineSearchCost::Adjoint] {
            let mut sac = Sac::new(&AutonomyConfig {
                line_search_cost: kind,
                ..cfg.clone()
            });
            sac.h.plan = (0..10).map(|k| [0.1 * k as f64 - 0.3, 0.2]).collect();
            sac.h.rollout(&ss, &x);
            let z = &sac.h.z;
            let want = match kind {
                // All ten states with Q, the last with Q_T and no 1/2.
                LineSearchCost::Code => {
                    z.iter().map(|z| quad(z, &cfg.q)).sum::<f64>()
                        + 2.0 * quad(&z[9], &cfg.q_terminal)
                }
                // The first nine with Q, the last with 1/2 Q_T.
                LineSearchCost::Adjoint => {
                    z[..9].iter().map(|z| quad(z, &cfg.q)).sum::<f64>()
                        + quad(&z[9], &cfg.q_terminal)
                }
            };
            let of_rollout = sac.h.rollout_cost(kind);
            let of_plan = sac.cost(&ss, &sac.h.plan.clone());
            assert!(
                (of_rollout - want).abs() <= 1e-12 * want,
                "{kind:?}: {of_rollout} vs {want}"
            );
            assert!(
                (of_plan - want).abs() <= 1e-12 * want,
                "{kind:?}: {of_plan} vs {want}"
            );
        }
        assert_eq!(
            AutonomyConfig::default().line_search_cost,
            LineSearchCost::Code
        );
    }

    #[test]
    fn the_constants_weight_enters_the_cost_and_the_plan() {
        // A model whose constant row leaks the main engine into the constant (as a naive or
        // young online model's does): weighing the constant, as the authors' online node does,
        // changes the cost and the control.
        let mut m = lander_like(Basis::Nonlinear);
        m.k[(2, 6)] = 0.4; // M = K^T: the constant's row takes the main engine
        let ss = StateSpace::from_koopman(&m);
        let x = [1.0, 3.0, 0.1, 0.0, -2.0, 0.0];
        let plain = AutonomyConfig::default();
        let node = crate::config::online::OnlineWeights::authors_online_node().applied_to(&plain);
        assert_eq!(node.sac_weights().0, [3.0, 10.0, 15.0, 2.0, 1.0, 1.0, 1.0]);
        assert_eq!(plain.sac_weights().1[6], 0.0);
        let mut a = Sac::new(&plain);
        let mut b = Sac::new(&node);
        let ua = a.control(&ss, &x);
        let ub = b.control(&ss, &x);
        assert_ne!(ua, ub);
        // With the constant at 1 and its desired value 0, its weight alone adds to the cost.
        let only_constant = AutonomyConfig {
            q: [0.0; 6],
            q_terminal: [0.0; 6],
            q_constant: 1.0,
            ..plain.clone()
        };
        let mut c = Sac::new(&only_constant);
        c.control(
            &StateSpace::from_koopman(&lander_like(Basis::Nonlinear)),
            &x,
        );
        assert!(c.last_cost_before > 0.0, "{}", c.last_cost_before);
    }

    #[test]
    fn sac_never_returns_nan() {
        let mut bad = lander_like(Basis::Nonlinear);
        bad.k[(3, 4)] = f64::NAN;
        let ss = StateSpace::from_koopman(&bad);
        let mut sac = Sac::new(&AutonomyConfig::default());
        let u = sac.control(&ss, &[1.0, 3.0, 0.1, 0.0, -2.0, 0.0]);
        assert!(u.iter().all(|v| v.is_finite()));
        let huge = StateSpace::from_koopman(&Koopman::with_k(
            Basis::Nonlinear,
            DMatrix::from_element(25, 25, 1e300),
        ));
        let u = sac.control(&huge, &[1e10, -1e10, 3.0, 1e9, 1e9, 1e9]);
        assert!(u.iter().all(|v| v.is_finite()), "{u:?}");
    }
}
