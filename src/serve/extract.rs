//! What a request carries, taken as axum extractors that reject with a [`Refusal`]: the study's
//! key or the experimenter's (`param=` or an `x-mbsc-PARAM` header, compared in constant
//! time), the query's parameters as a type ([`Params`], [`Visit`]), and a JSON body
//! ([`JsonBody`]).

use super::refusal::Refusal;
use super::{Shared, StudyServer};
use crate::config::Variant;
use axum::body::Bytes;
use axum::extract::{FromRequest, FromRequestParts, Query, Request};
use axum::http::request::Parts;
use serde::Deserialize;

/// A key in `param=` or the `x-mbsc-PARAM` header, checked against `expected`.
fn keyed<'a>(
    parts: &Parts,
    param: &str,
    expected: &'a str,
    whose: &str,
) -> Result<&'a str, Refusal> {
    #[derive(Deserialize)]
    struct Keys {
        study: Option<String>,
        key: Option<String>,
    }
    let q = Query::<Keys>::try_from_uri(&parts.uri)
        .map_err(|e| Refusal::new(400, format!("malformed query: {}", e.body_text())))?;
    let given = match param {
        "study" => q.0.study,
        _ => q.0.key,
    };
    let header = || {
        parts
            .headers
            .get(format!("x-mbsc-{param}"))
            .and_then(|v| v.to_str().ok())
    };
    let given = given.as_deref().or_else(header);
    match given {
        None => Err(Refusal::new(401, format!("no {whose} key (`{param}=`)"))),
        Some(k) if constant_time_eq(k.as_bytes(), expected.as_bytes()) => Ok(expected),
        Some(_) => Err(Refusal::new(403, format!("wrong {whose} key"))),
    }
}

/// A page's request: the study's key (`study=`).
pub(super) struct StudyKey;

impl FromRequestParts<Shared> for StudyKey {
    type Rejection = Refusal;

    async fn from_request_parts(parts: &mut Parts, app: &Shared) -> Result<Self, Refusal> {
        keyed(parts, "study", &app.cfg.study_key, "study").map(|_| StudyKey)
    }
}

/// The experimenter's request: their key (`key=`), kept for the status page's own links.
pub(super) struct ExperimenterKey(pub(super) String);

impl FromRequestParts<Shared> for ExperimenterKey {
    type Rejection = Refusal;

    async fn from_request_parts(parts: &mut Parts, app: &Shared) -> Result<Self, Refusal> {
        keyed(parts, "key", &app.cfg.experimenter_key, "experimenter's")
            .map(|k| ExperimenterKey(k.to_string()))
    }
}

/// The query's parameters as `T`, or a 400 naming what is wrong with them.
pub(super) struct Params<T>(pub(super) T);

impl<T: serde::de::DeserializeOwned, S: Send + Sync> FromRequestParts<S> for Params<T> {
    type Rejection = Refusal;

    async fn from_request_parts(parts: &mut Parts, _: &S) -> Result<Self, Refusal> {
        Query::<T>::try_from_uri(&parts.uri)
            .map(|Query(t)| Params(t))
            .map_err(|e| Refusal::new(400, format!("the query: {}", e.body_text())))
    }
}

/// A JSON body of type `T` (an empty body reads as `{}`), or a 400 (413 past the body
/// limit) naming what is wrong with it.
pub(super) struct JsonBody<T>(pub(super) T);

impl<T: serde::de::DeserializeOwned, S: Send + Sync> FromRequest<S> for JsonBody<T> {
    type Rejection = Refusal;

    async fn from_request(req: Request, state: &S) -> Result<Self, Refusal> {
        let body = Bytes::from_request(req, state)
            .await
            .map_err(|e| Refusal::new(e.status().as_u16(), e.body_text()))?;
        let body: &[u8] = if body.is_empty() { b"{}" } else { &body };
        serde_json::from_slice(body).map(JsonBody).map_err(|e| {
            Refusal::new(
                400,
                format!(
                    "the body ({}): {e}",
                    std::any::type_name::<T>()
                        .rsplit("::")
                        .next()
                        .unwrap_or("JSON")
                ),
            )
        })
    }
}

/// Whose page asks, and how (`participant=`, `token=`, `variant=`, `pilot=`).
#[derive(Deserialize)]
pub(super) struct Visit {
    pub(super) participant: String,
    #[serde(default)]
    pub(super) token: Option<String>,
    #[serde(default)]
    pub(super) variant: Option<String>,
    #[serde(default)]
    pub(super) pilot: Option<String>,
}

impl Visit {
    /// The page's token, if it has one (an empty one is none).
    pub(super) fn token(&self) -> Option<String> {
        self.token.clone().filter(|t| !t.is_empty())
    }

    /// The token an upload or the finish must carry.
    pub(super) fn needed_token(&self) -> Result<String, Refusal> {
        self.token
            .clone()
            .ok_or_else(|| Refusal::new(400, "`token=` is missing"))
    }

    /// The variant the link names, or the study's.
    pub(super) fn variant(&self, app: &StudyServer) -> Result<Variant, Refusal> {
        match self.variant.as_deref() {
            None | Some("") => Ok(app.cfg.variant),
            Some(v) => <Variant as crate::config::Named>::parse(v).ok_or_else(|| {
                Refusal::new(
                    400,
                    format!(
                        "variant `{v}`: one of {}",
                        <Variant as crate::config::Named>::names()
                    ),
                )
            }),
        }
    }
}

fn constant_time_eq(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}
