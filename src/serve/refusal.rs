//! What the server answers a request it does not carry out: a [`Refusal`] is axum's
//! `IntoResponse` (its status, a JSON `error` and the ending it means), and the server's one
//! layer of refusals (`serve::refusals`) logs it and adds the study's link for its ending.

use super::study::Ending;
use axum::Json;
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};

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

impl Refusal {
    /// The response, with `link` (the study's link for its ending) in the body.
    pub(super) fn with_link(&self, link: Option<&str>) -> Response {
        let mut body = serde_json::json!({ "error": self.why });
        if let Some(e) = self.ending {
            body["ending"] = serde_json::to_value(e).expect("an ending serialises");
            body["link"] = serde_json::to_value(link).expect("a link serialises");
        }
        let status = StatusCode::from_u16(self.status).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR);
        (status, Json(body)).into_response()
    }
}

impl IntoResponse for Refusal {
    fn into_response(self) -> Response {
        let mut res = self.with_link(None);
        res.extensions_mut().insert(self);
        res
    }
}

/// The one place an error of the library becomes an HTTP status: what the request brought
/// (bad input, text that does not parse, data refused) is the client's (400); a folder that
/// would mix or overwrite recorded data is a conflict (409); the rest is the server's (500).
impl From<crate::error::Error> for Refusal {
    fn from(e: crate::error::Error) -> Self {
        use crate::error::Error as E;
        let status = match &e {
            E::Config(_) | E::Parse { .. } | E::Refused(_) => 400,
            E::PeopleData { .. }
            | E::ForeignFolder { .. }
            | E::OtherRun { .. }
            | E::Exists { .. }
            | E::NotBegun { .. } => 409,
            E::Io { .. } | E::Stopped(_) | E::WaitGaveUp { .. } => 500,
        };
        Refusal::new(status, e.to_string())
    }
}
