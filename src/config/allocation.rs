//! SPEC 7: the allocation rule, Maxwell's Demon Algorithm.

use serde::{Deserialize, Serialize};

/// Which agreement test.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum MdaRule {
    /// The authors' code, which ran the study, and SPEC 7's default: each axis passes `u_h,i`
    /// if `sign(u_h,i) == sign(u_a,i)`, else that axis alone gets 0.
    #[default]
    PerAxis,
    /// The paper's Algorithm 1 as printed: `u = u_h` if `<u_h, u_a> >= 0`, else `u = 0`. Kept
    /// for comparison; every output made with it says so ([`MdaRule::notice`]).
    InnerProduct,
}

super::named!(MdaRule { PerAxis => "per-axis", InnerProduct => "inner-product" });

impl MdaRule {
    /// What an output made with this rule must say about it: nothing for the default, a
    /// warning for the paper's printed rule (SPEC 7: reports that use it say so).
    pub fn notice(self) -> Option<&'static str> {
        match self {
            MdaRule::PerAxis => None,
            MdaRule::InnerProduct => Some(
                "MDA rule: inner-product (the paper's printed Algorithm 1, not the default per-axis rule of the authors' code)",
            ),
        }
    }
}

/// SPEC 7: how MDA decides.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct AllocationConfig {
    /// `per-axis` (the authors' code, SPEC 7's default) or `inner-product` (the paper's printed
    /// Algorithm 1, for comparison).
    pub rule: MdaRule,
}
