//! The pilots by name, as `mbsc simulate --pilot` and `mbsc play --pilot` take them: a typed
//! roster, its names derived from the variants.
use crate::error::{Error, Result};

use super::impaired::{Human, Laggy, Noisy};
use super::pilot::{Expert, Flip, Idle, Pilot};
use crate::config::{Named, SceneConfig};
use std::fmt;
use std::str::FromStr;

/// The scripted pilots: `expert` (to the goal), `idle` (no input), `flip` (upside down),
/// `drift` (flies out to the left), `hover` (holds 3 m above the goal), `climb` (holds 20 m above
/// the goal, out of the top of the view, as a novice's long burn leaves it), `human` (the expert
/// with a reaction delay and motor noise), `noisy` and `laggy` (that human, corrupted; see
/// [`super::impaired`]).
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    PartialOrd,
    Ord,
    strum::IntoStaticStr,
    strum::EnumString,
    strum::VariantArray,
    strum::Display,
)]
#[strum(serialize_all = "kebab-case")]
pub enum ScriptedPilot {
    Expert,
    Idle,
    Flip,
    Drift,
    Hover,
    Climb,
    Human,
    Noisy,
    Laggy,
}

impl Named for ScriptedPilot {}

/// What names a population pilot: `participant-` and an index.
pub const PARTICIPANT_PILOT_PREFIX: &str = "participant-";

/// Who flies instead of the pad and keys: `--pilot` parsed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PilotChoice {
    /// A scripted pilot.
    Scripted(ScriptedPilot),
    /// `autonomy`: the condition's planner flying by itself (`mbsc simulate` only), a baseline.
    Autonomy,
    /// `participant-K`: simulated participant K of the scene's population.
    Participant(usize),
}

impl PilotChoice {
    /// The name `autonomy` goes by.
    pub const AUTONOMY: &'static str = "autonomy";
}

impl FromStr for PilotChoice {
    type Err = Error;

    fn from_str(name: &str) -> Result<Self> {
        if let Some(p) = ScriptedPilot::parse(name) {
            return Ok(Self::Scripted(p));
        }
        if name == Self::AUTONOMY {
            return Ok(Self::Autonomy);
        }
        if let Some(k) = name
            .strip_prefix(PARTICIPANT_PILOT_PREFIX)
            .and_then(|k| k.parse().ok())
        {
            return Ok(Self::Participant(k));
        }
        Err(Error::config(format!(
            "unknown pilot `{name}`; choose one of: {}, {}, {PARTICIPANT_PILOT_PREFIX}K (K = 0, 1, ...)",
            ScriptedPilot::names(),
            Self::AUTONOMY
        )))
    }
}

impl fmt::Display for PilotChoice {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Scripted(p) => f.write_str(p.as_str()),
            Self::Autonomy => f.write_str(Self::AUTONOMY),
            Self::Participant(k) => write!(f, "{PARTICIPANT_PILOT_PREFIX}{k}"),
        }
    }
}

/// Build a scripted pilot.
pub fn scripted_pilot(which: ScriptedPilot, cfg: &SceneConfig) -> Box<dyn Pilot> {
    let human = || Box::new(Human::new(cfg, cfg.pilots.human));
    match which {
        ScriptedPilot::Expert => Box::new(Expert::new(cfg)),
        ScriptedPilot::Idle => Box::new(Idle),
        ScriptedPilot::Flip => Box::new(Flip),
        ScriptedPilot::Drift => Box::new(Expert::with_target(cfg, "drift", [-40.0, 3.0])),
        ScriptedPilot::Hover => Box::new(Expert::with_target(cfg, "hover", [0.0, 3.0])),
        ScriptedPilot::Climb => Box::new(Expert::with_target(cfg, "climb", [0.0, 20.0])),
        ScriptedPilot::Human => human(),
        ScriptedPilot::Noisy => Box::new(Noisy::new(human(), cfg.pilots.noisy_probability)),
        ScriptedPilot::Laggy => Box::new(Laggy::new(human(), cfg.pilots.laggy_probability)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use strum::VariantArray;

    #[test]
    fn unknown_pilot_is_refused_with_the_list() {
        let err = "ace".parse::<PilotChoice>().unwrap_err();
        assert!(err.to_string().contains("expert"), "{err}");
        assert!(err.to_string().contains("participant-K"), "{err}");
    }

    #[test]
    fn every_pilot_name_reads_back_and_names_its_pilot() {
        let cfg = SceneConfig::default();
        for &p in ScriptedPilot::VARIANTS {
            let choice: PilotChoice = p.as_str().parse().unwrap();
            assert_eq!(choice, PilotChoice::Scripted(p));
            assert_eq!(choice.to_string(), p.as_str());
            assert_eq!(scripted_pilot(p, &cfg).name(), p.as_str());
        }
        assert_eq!(
            "autonomy".parse::<PilotChoice>().ok(),
            Some(PilotChoice::Autonomy)
        );
        assert_eq!(
            "participant-7".parse::<PilotChoice>().ok(),
            Some(PilotChoice::Participant(7))
        );
        assert!("participant-x".parse::<PilotChoice>().is_err());
    }
}
