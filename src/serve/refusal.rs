//! What the server answers a request it does not carry out.

use super::study::Ending;

/// A refusal: the HTTP status, the one line that says why, and the end of the visit it means
/// for the participant, if it is one (the page then gives the platform's link for it).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Refusal {
    pub status: u16,
    pub why: String,
    pub ending: Option<Ending>,
}

impl Refusal {
    pub fn new(status: u16, why: impl Into<String>) -> Self {
        Self {
            status,
            why: why.into(),
            ending: None,
        }
    }

    /// The same refusal, ending the participant's visit so.
    pub fn ending(self, ending: Ending) -> Self {
        Self {
            ending: Some(ending),
            ..self
        }
    }
}

/// A failed read or write of the server's own: 500, naming what.
pub(super) fn io(what: &str, e: impl std::fmt::Display) -> Refusal {
    Refusal::new(500, format!("{what}: {e}"))
}
