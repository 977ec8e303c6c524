//! The experimental conditions of SPEC section 8.

use bevy::prelude::Resource;
use serde::{Deserialize, Serialize};
use std::fmt;

/// Who helps the pilot, and with which model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default, PartialOrd, Ord)]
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

impl Condition {
    pub const ALL: [Condition; 5] =
        [Condition::UserOnly, Condition::Individual, Condition::General, Condition::Expert, Condition::Online];

    /// The name used on the command line and in the logs.
    pub fn as_str(self) -> &'static str {
        match self {
            Condition::UserOnly => "user-only",
            Condition::Individual => "individual",
            Condition::General => "general",
            Condition::Expert => "expert",
            Condition::Online => "online",
        }
    }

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

    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.as_str() == s)
    }
}

impl fmt::Display for Condition {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The condition the current trial runs under.
#[derive(Resource, Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ActiveCondition(pub Condition);
