//! SPEC 5 and 8's Online learner, as a choice of what it learns: the authors' online node
//! (`online_model_based_shared_control.cpp` and its script) by default, and where mbsc's
//! learner and theirs differ, each difference by name (`docs/fidelity.md`, "The Online
//! condition beside the authors' online node").

use serde::{Deserialize, Serialize};

/// Which control a learned sample pairs with the transition it made.
#[derive(
    clap::ValueEnum, strum::IntoStaticStr, strum::EnumString, strum::VariantArray, strum::Display,
)]
#[strum(serialize_all = "kebab-case")]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
pub enum SampleInput {
    /// The human's raw stick, as the authors' script sends it (before MDA), on the ticks MDA
    /// admitted: the authors' learner, and the default.
    #[default]
    Raw,
    /// The control that reached the lander (after MDA), on the ticks MDA admitted.
    Applied,
    /// The control that reached the lander, on every flying tick, admitted or not.
    AppliedEveryTick,
}

impl super::Named for SampleInput {}

impl SampleInput {
    /// What every output made with a learner other than the authors' says.
    pub fn notice(self) -> Option<&'static str> {
        match self {
            SampleInput::Raw => None,
            SampleInput::Applied => Some(
                "the Online learner pairs each admitted tick with the applied control (online.sample_input: Applied), not the raw input of the authors' learner",
            ),
            SampleInput::AppliedEveryTick => Some(
                "the Online learner learns every flying tick with the applied control (online.sample_input: AppliedEveryTick), not the admitted ticks' raw input of the authors' learner",
            ),
        }
    }
}

/// Which tick's MDA verdict lets a sample `(x_t, u_t) -> x_t+1` be learned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum GateTick {
    /// Tick t, whose input made the transition (mbsc's default).
    #[default]
    Made,
    /// Tick t+1, the later message's `update` flag (the authors' node).
    Next,
}

/// The pseudo-inverse tolerance of the online fit while `G` is rank-deficient.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum PinvTolerance {
    /// mbsc's: singular values below 1e-12 of the largest count as zero
    /// ([`super::learning::PINV_RELATIVE_TOLERANCE`]).
    #[default]
    Mbsc,
    /// Armadillo's default, the authors' (`arma::pinv`): below `max(m, n) * eps` of the
    /// largest (25 x 2.2e-16 = 5.6e-15 for the nonlinear model's 25 functions).
    Armadillo,
}

impl PinvTolerance {
    /// The relative tolerance for a square `G` of `n` functions.
    pub fn relative(self, n: usize) -> f64 {
        match self {
            PinvTolerance::Mbsc => super::learning::PINV_RELATIVE_TOLERANCE,
            PinvTolerance::Armadillo => n as f64 * f64::EPSILON,
        }
    }
}

/// The Online condition's own planner weights, in place of the `autonomy` section's. The
/// authors' online node has its own (`online_model_based_shared_control.cpp:76-119`, see
/// [`OnlineWeights::authors_online_node`]); mbsc flies Online with the offline weights unless a
/// scene sets these.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OnlineWeights {
    /// SAC's running weights Q on `psi_x = (x, y, theta, xdot, ydot, thetadot, 1)`, the
    /// constant's last.
    pub q: [f64; 7],
    /// SAC's terminal weights Q_T, the constant's last.
    pub q_terminal: [f64; 7],
    /// SAC's input weights R.
    pub r: [f64; 2],
    /// LQR's weights on `psi_x`, the constant's last, and its input weights.
    pub lqr_q: [f64; 7],
    pub lqr_r: [f64; 2],
}

impl OnlineWeights {
    /// The authors' online node: `Q = diag(3, 10, 15, 2, 1, 1)` and 1 on the constant
    /// (`Qdiag = ones(_nX)`, `cpp:76-83`), `Qf = I` on all seven (`cpp:85-92`), `R = I`
    /// (`cpp:94-97`); LQR `Q = I` on the six states and 0 on the constant, `R = I`
    /// (`cpp:107-119`).
    pub fn authors_online_node() -> Self {
        Self {
            q: [3.0, 10.0, 15.0, 2.0, 1.0, 1.0, 1.0],
            q_terminal: [1.0; 7],
            r: [1.0, 1.0],
            lqr_q: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.0],
            lqr_r: [1.0, 1.0],
        }
    }

    /// The `autonomy` section with these weights in place of its own.
    pub fn applied_to(&self, a: &super::AutonomyConfig) -> super::AutonomyConfig {
        let six = |w: &[f64; 7]| std::array::from_fn(|i| w[i]);
        super::AutonomyConfig {
            q: six(&self.q),
            q_constant: self.q[6],
            q_terminal: six(&self.q_terminal),
            q_terminal_constant: self.q_terminal[6],
            r: self.r,
            lqr_q: self.lqr_q,
            lqr_r: self.lqr_r,
            ..a.clone()
        }
    }

    fn validate(&self, c: &mut super::Checker) {
        c.state_weights("online.planner_weights.q", &self.q);
        c.state_weights("online.planner_weights.q_terminal", &self.q_terminal);
        c.state_weights("online.planner_weights.lqr_q", &self.lqr_q);
        c.input_weights("online.planner_weights.r", &self.r);
        c.input_weights("online.planner_weights.lqr_r", &self.lqr_r);
    }
}

/// The `online` section: the Online learner's choices.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct OnlineConfig {
    /// Which control a sample pairs with its transition (`Raw`, the authors').
    pub sample_input: SampleInput,
    /// Which tick's MDA verdict gates a sample (`Made`; the authors' node: `Next`).
    pub gate: GateTick,
    /// After a reset jump, skip the transition that follows it too, as the authors' node does
    /// when it re-initialises (`false`; the authors' node: `true`).
    pub reset_skips_next: bool,
    /// The pseudo-inverse tolerance while `G` is rank-deficient (`Mbsc`; the authors':
    /// `Armadillo`).
    pub pinv_tolerance: PinvTolerance,
    /// The Online condition's own planner weights (`None`: the `autonomy` section's, as the
    /// offline conditions fly; the authors' online node:
    /// [`OnlineWeights::authors_online_node`]). Written into a record only when set.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub planner_weights: Option<OnlineWeights>,
}

impl OnlineConfig {
    /// Whether it holds the defaults (a scene record leaves the section out then, so the
    /// records and hashes of scenes from before the section are unchanged).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// What every output made with these choices says: the learner's notice, then one line
    /// naming the section's other choices that differ from the defaults (empty for the
    /// defaults).
    pub fn notices(&self) -> Vec<String> {
        let mut out: Vec<String> = self
            .sample_input
            .notice()
            .into_iter()
            .map(String::from)
            .collect();
        let mut other = Vec::new();
        if self.gate != GateTick::default() {
            other.push(format!("online.gate: {:?}", self.gate));
        }
        if self.reset_skips_next {
            other.push("online.reset_skips_next: true".to_string());
        }
        if self.pinv_tolerance != PinvTolerance::default() {
            other.push(format!("online.pinv_tolerance: {:?}", self.pinv_tolerance));
        }
        if let Some(w) = &self.planner_weights {
            let whose = if *w == OnlineWeights::authors_online_node() {
                " (the authors' online node's)"
            } else {
                ""
            };
            other.push(format!("online.planner_weights{whose}"));
        }
        if !other.is_empty() {
            out.push(format!(
                "the Online condition is not mbsc's default: {}",
                other.join(", ")
            ));
        }
        out
    }

    /// Range checks of the `online` section.
    pub(super) fn validate(&self, c: &mut super::Checker) {
        if let Some(w) = &self.planner_weights {
            w.validate(c);
        }
    }

    /// The autonomy settings the Online condition plans with: the scene's `autonomy` section,
    /// with `planner_weights` in place of its weights when set.
    pub fn autonomy(&self, a: &super::AutonomyConfig) -> super::AutonomyConfig {
        match &self.planner_weights {
            Some(w) => w.applied_to(a),
            None => a.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learning::koopman::pinv_with;
    use nalgebra::DMatrix;

    #[test]
    fn the_online_condition_plans_with_its_own_weights_only_when_set() {
        let a = crate::config::AutonomyConfig::default();
        assert_eq!(OnlineConfig::default().autonomy(&a), a);
        let node = OnlineConfig {
            planner_weights: Some(OnlineWeights::authors_online_node()),
            ..OnlineConfig::default()
        };
        let b = node.autonomy(&a);
        assert_eq!(
            b.sac_weights(),
            ([3.0, 10.0, 15.0, 2.0, 1.0, 1.0, 1.0], [1.0; 7])
        );
        assert_eq!(b.lqr_q, [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.0]);
        assert_eq!(
            (b.horizon, b.handover_radius),
            (a.horizon, a.handover_radius)
        );
        // A bad weight is refused, naming it.
        let mut bad = crate::config::SceneConfig::default();
        let mut w = OnlineWeights::authors_online_node();
        w.lqr_r = [0.0, 1.0];
        bad.online.planner_weights = Some(w);
        let e = bad.validate().unwrap_err().to_string();
        assert!(e.contains("online.planner_weights.lqr_r"), "{e}");
        assert!(
            node.notices()[0].contains("the authors' online node's"),
            "{:?}",
            node.notices()
        );
    }

    #[test]
    fn armadillos_tolerance_keeps_a_singular_value_that_mbscs_drops() {
        assert_eq!(PinvTolerance::Armadillo.relative(25), 25.0 * f64::EPSILON);
        assert_eq!(PinvTolerance::Mbsc.relative(25), 1e-12);
        let g = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![1.0, 1e-13]));
        let mbsc = pinv_with(&g, PinvTolerance::Mbsc.relative(2));
        let arma = pinv_with(&g, PinvTolerance::Armadillo.relative(2));
        assert_eq!((mbsc[(0, 0)], mbsc[(1, 1)]), (1.0, 0.0));
        assert!((arma[(1, 1)] - 1e13).abs() < 1e3, "{}", arma[(1, 1)]);
    }
}
