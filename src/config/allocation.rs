//! SPEC 7: the allocation rule, Maxwell's Demon Algorithm, and the other ways of sharing control
//! that `mbsc compare` sets beside it.

use super::Checker;
use serde::{Deserialize, Serialize};

/// How the human's and the autonomy's controls combine into the applied control.
#[derive(
    clap::ValueEnum, strum::IntoStaticStr, strum::EnumString, strum::VariantArray, strum::Display,
)]
#[strum(serialize_all = "kebab-case")]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum AllocationRule {
    /// MDA as the authors' code, which ran the study, has it, and SPEC 7's default: each axis
    /// passes `u_h,i` if `sign(u_h,i) == sign(u_a,i)`, else that axis alone gets 0.
    #[default]
    PerAxis,
    /// MDA as the paper's Algorithm 1 prints it: `u = u_h` if `<u_h, u_a> >= 0`, else `u = 0`.
    /// Kept for comparison; every output made with it says so ([`AllocationRule::notice`]).
    InnerProduct,
    /// Linear policy blending with a fixed share: `u = alpha u_a + (1 - alpha) u_h`,
    /// `alpha = allocation.blend_alpha`.
    Blend,
    /// Confidence-based blending after Dragan and Srinivasa 2013 (*A policy-blending formalism
    /// for shared control*): the same blend with `alpha = clamp(1 - d / D, 0, 1)`, where `d` is
    /// the lander's distance to the goal and `D = allocation.confidence_distance`; their paper's
    /// confidence is the distance to the goal too (the autonomy is surer of what to do, and
    /// takes more of the control, the nearer the goal).
    ConfidenceBlend,
    /// Reddy, Dragan and Levine 2018 (*Shared autonomy via deep reinforcement learning*),
    /// adapted to a continuous action: among candidate controls (a grid of
    /// `allocation.arbitration_levels` values per axis, the human's and the autonomy's own),
    /// those whose cost over the planner's horizon, predicted by the Koopman model, is at most
    /// `best + margin (worst - best)` (`margin = allocation.arbitration_margin`, their
    /// `alpha`); of those, the one closest to the human's.
    Arbitration,
    /// The autonomy alone, `u = u_a`: a bound.
    AutonomyOnly,
    /// The human alone, `u = u_h`, with the autonomy computed but unused: a bound.
    HumanOnly,
}

impl super::Named for AllocationRule {}

impl AllocationRule {
    /// What an output made with this rule must say about it: nothing for the default, a
    /// warning for the paper's printed rule (SPEC 7: reports that use it say so), and for the
    /// rules that are not MDA, that they are not.
    pub fn notice(self) -> Option<&'static str> {
        match self {
            AllocationRule::PerAxis => None,
            AllocationRule::InnerProduct => Some(
                "MDA rule: inner-product (the paper's printed Algorithm 1, not the default per-axis rule of the authors' code)",
            ),
            AllocationRule::Blend => Some("allocation: linear policy blending, not MDA"),
            AllocationRule::ConfidenceBlend => {
                Some("allocation: confidence-based blending (Dragan and Srinivasa 2013), not MDA")
            }
            AllocationRule::Arbitration => {
                Some("allocation: arbitration after Reddy et al. 2018, not MDA")
            }
            AllocationRule::AutonomyOnly => Some("allocation: the autonomy alone, not MDA"),
            AllocationRule::HumanOnly => {
                Some("allocation: the human alone (the autonomy unused), not MDA")
            }
        }
    }

    /// The name on screen.
    pub fn display(self) -> &'static str {
        match self {
            AllocationRule::PerAxis => "MDA, per axis",
            AllocationRule::InnerProduct => "MDA, inner product (printed)",
            AllocationRule::Blend => "linear blending",
            AllocationRule::ConfidenceBlend => "confidence blending",
            AllocationRule::Arbitration => "arbitration (Reddy)",
            AllocationRule::AutonomyOnly => "autonomy alone",
            AllocationRule::HumanOnly => "human alone",
        }
    }

    /// Whether the rule is one of MDA's (the autonomy never adds input of its own).
    pub fn is_mda(self) -> bool {
        matches!(self, AllocationRule::PerAxis | AllocationRule::InnerProduct)
    }
}

/// SPEC 7: how the controls combine.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AllocationConfig {
    /// `per_axis` (MDA as the authors' code has it, SPEC 7's default), `inner_product` (the
    /// paper's printed Algorithm 1), or, for comparison, `blend`, `confidence_blend`,
    /// `arbitration`, `autonomy_only`, `human_only`.
    pub rule: AllocationRule,
    /// `blend`: the autonomy's fixed share alpha, in [0, 1] (0.5: an even blend).
    pub blend_alpha: f64,
    /// `confidence_blend`: the distance to the goal (m) at and beyond which the autonomy's
    /// confidence, and its share, is 0 (10 m: a little beyond the start, about 7 m above).
    pub confidence_distance: f64,
    /// `arbitration`: how much more predicted cost than the best candidate's a candidate may
    /// have and still be chosen, as a share of the spread between the best and the worst
    /// candidate's, in [0, 1] (0.2, chosen, not tuned: 0 is the autonomy's best alone, 1 the
    /// human's always).
    pub arbitration_margin: f64,
    /// `arbitration`: values per axis of the candidate grid, evenly from -1 to 1 (5: -1, -0.5,
    /// 0, 0.5, 1).
    pub arbitration_levels: usize,
}

impl Default for AllocationConfig {
    fn default() -> Self {
        Self {
            rule: AllocationRule::PerAxis,
            blend_alpha: 0.5,
            confidence_distance: 10.0,
            arbitration_margin: 0.2,
            arbitration_levels: 5,
        }
    }
}

impl AllocationConfig {
    /// Range checks of the `allocation` section.
    pub(super) fn validate(&self, c: &mut Checker) {
        c.within("allocation.blend_alpha", self.blend_alpha, 0.0, 1.0);
        c.positive("allocation.confidence_distance", self.confidence_distance);
        c.within(
            "allocation.arbitration_margin",
            self.arbitration_margin,
            0.0,
            1.0,
        );
        c.check(
            "allocation.arbitration_levels",
            (2..=21).contains(&self.arbitration_levels),
            "must be 2 to 21",
            self.arbitration_levels,
        );
    }
}
