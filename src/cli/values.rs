//! Typed values of single arguments: `--phase` (a protocol phase, or free play, as
//! `trials.csv` names it) and `--peers` (scripted pilots, or none).
use crate::error::{Error, Result};

use crate::config::Named;
use crate::input::roster::ScriptedPilot;
use crate::state::Phase;

/// A `--phase` value: a protocol phase, or free play.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct PhaseChoice(pub(crate) Option<Phase>);

/// The names `--phase` takes.
pub(crate) const PHASE_NAMES: &str = "training, data-collection, block1 .. block4, online, free";

/// Parses `--phase` (`data` is taken for `data-collection`, as `trials.csv` writes it).
pub(crate) fn parse_phase(s: &str) -> Result<PhaseChoice> {
    match s {
        "free" => Ok(PhaseChoice(None)),
        "data-collection" => Ok(PhaseChoice(Some(Phase::DataCollection))),
        other => Phase::from_label(other)
            .filter(|p| *p != Phase::Finished)
            .map(|p| PhaseChoice(Some(p)))
            .ok_or_else(|| {
                Error::config(format!("`{other}` is not a phase (one of {PHASE_NAMES})"))
            }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phases_are_parsed_by_their_names() {
        assert_eq!(
            parse_phase("data-collection").ok(),
            Some(PhaseChoice(Some(Phase::DataCollection)))
        );
        assert_eq!(
            parse_phase("data").ok(),
            Some(PhaseChoice(Some(Phase::DataCollection)))
        );
        assert_eq!(
            parse_phase("block3").ok(),
            Some(PhaseChoice(Some(Phase::Block(2))))
        );
        assert_eq!(parse_phase("free").ok(), Some(PhaseChoice(None)));
        let e = parse_phase("warmup").unwrap_err();
        assert!(
            e.to_string().contains("`warmup` is not a phase")
                && e.to_string().contains("data-collection"),
            "{e}"
        );
        assert!(parse_phase("finished").is_err());
    }
}

/// One name of `mbsc compare --peers`: a scripted pilot, or `none` (no peers).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum PeerChoice {
    None,
    Pilot(ScriptedPilot),
}

impl std::str::FromStr for PeerChoice {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self> {
        if s == "none" {
            return Ok(PeerChoice::None);
        }
        ScriptedPilot::parse(s)
            .map(PeerChoice::Pilot)
            .ok_or_else(|| {
                Error::config(format!(
                    "unknown pilot `{s}`; choose scripted pilots of: {}, or none",
                    ScriptedPilot::names()
                ))
            })
    }
}
