//! What the server answers a request it does not carry out.

/// A refusal: the HTTP status and the one line that says why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Refusal {
    pub status: u16,
    pub why: String,
}

impl Refusal {
    pub fn new(status: u16, why: impl Into<String>) -> Self {
        Self {
            status,
            why: why.into(),
        }
    }
}

/// A failed read or write of the server's own: 500, naming what.
pub(super) fn io(what: &str, e: impl std::fmt::Display) -> Refusal {
    Refusal::new(500, format!("{what}: {e}"))
}
