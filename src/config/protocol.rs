//! SPEC 8: the conditions, the variants and the study protocol.
use crate::error::{Error, Result};

use super::learning::Basis;
use serde::{Deserialize, Serialize};

/// Who helps the pilot, and with which model.
#[derive(
    clap::ValueEnum, strum::IntoStaticStr, strum::EnumString, strum::VariantArray, strum::Display,
)]
#[strum(serialize_all = "kebab-case")]
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default, PartialOrd, Ord,
)]
pub enum Condition {
    /// The pilot alone.
    #[default]
    UserOnly,
    /// MDA with a model fitted on this participant's own data-collection trials.
    Individual,
    /// MDA with a model fitted on three other novices' trials.
    General,
    /// MDA with a model fitted on an expert's trials.
    Expert,
    /// MDA with a model learned live from a naive start.
    Online,
}

impl super::Named for Condition {}

impl Condition {
    /// The name shown to people.
    pub fn label(self) -> &'static str {
        match self {
            Condition::UserOnly => "User Only",
            Condition::Individual => "Individual Koopman",
            Condition::General => "General Koopman",
            Condition::Expert => "Expert Koopman",
            Condition::Online => "Online Koopman",
        }
    }
}

/// SPEC 8's variants: which basis and which planner.
#[derive(
    clap::ValueEnum, strum::IntoStaticStr, strum::EnumString, strum::VariantArray, strum::Display,
)]
#[strum(serialize_all = "kebab-case")]
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default, PartialOrd, Ord,
)]
#[serde(rename_all = "snake_case")]
pub enum Variant {
    /// 25 functions + SAC (with the LQR hand-over near the goal).
    #[default]
    Nonlinear,
    /// 9 functions + LQR.
    Linear,
}

impl super::Named for Variant {}

impl Variant {
    pub fn basis(self) -> Basis {
        match self {
            Variant::Nonlinear => Basis::Nonlinear,
            Variant::Linear => Basis::Linear,
        }
    }

    pub fn label(self) -> &'static str {
        match self {
            Variant::Nonlinear => "nonlinear (SAC)",
            Variant::Linear => "linear (LQR)",
        }
    }
}

/// The protocol's numbers (the paper's by default); the `protocol` section of a scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ProtocolConfig {
    pub training_successes_in_a_row: u32,
    /// Training ends after this many minutes of wall time at the scene's `ticks_per_second`.
    pub training_minutes: f64,
    pub data_collection_trials: u32,
    /// The counterbalanced conditions, in the Latin square's column order.
    pub conditions: Vec<Condition>,
    pub trials_per_condition: u32,
    pub online_trials: u32,
    /// How many other novices' data-collection trials make the General model.
    pub general_novices: usize,
}

impl Default for ProtocolConfig {
    fn default() -> Self {
        Self {
            training_successes_in_a_row: 3,
            training_minutes: 15.0,
            data_collection_trials: 10,
            conditions: vec![
                Condition::UserOnly,
                Condition::Individual,
                Condition::General,
                Condition::Expert,
            ],
            trials_per_condition: 10,
            online_trials: 15,
            general_novices: 3,
        }
    }
}

impl ProtocolConfig {
    /// Checks the numbers; the message names the field.
    pub fn validate(&self) -> Result<()> {
        if !self.training_minutes.is_finite() || self.training_minutes < 0.0 {
            return Err(Error::config(format!(
                "field `protocol.training_minutes` must be a finite number >= 0 (got {})",
                self.training_minutes
            )));
        }
        if self.data_collection_trials == 0 {
            return Err(Error::config(
                "field `protocol.data_collection_trials` must be at least 1 (the Individual model needs data)",
            ));
        }
        if self.conditions.is_empty() || self.conditions.contains(&Condition::Online) {
            return Err(Error::config(
                "field `protocol.conditions` must list the offline conditions (Online always runs last)",
            ));
        }
        for (field, v, lo, hi) in [
            (
                "training_successes_in_a_row",
                self.training_successes_in_a_row,
                1,
                100,
            ),
            (
                "data_collection_trials",
                self.data_collection_trials,
                1,
                1000,
            ),
            ("trials_per_condition", self.trials_per_condition, 1, 1000),
            ("online_trials", self.online_trials, 1, 1000),
        ] {
            if !(lo..=hi).contains(&v) {
                return Err(Error::config(format!(
                    "field `protocol.{field}` must be in {lo}..={hi} (got {v})"
                )));
            }
        }
        if self.general_novices > 100 {
            return Err(Error::config(format!(
                "field `protocol.general_novices` must be at most 100 (got {})",
                self.general_novices
            )));
        }
        if self.general_novices == 0 {
            return Err(Error::config(
                "field `protocol.general_novices` must be at least 1 (General Koopman is fitted on other novices' data)",
            ));
        }
        let mut c = self.conditions.clone();
        c.sort();
        c.dedup();
        if c.len() != self.conditions.len() {
            return Err(Error::config(
                "field `protocol.conditions` lists a condition twice",
            ));
        }
        Ok(())
    }
}
