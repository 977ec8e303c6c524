//! mbsc: model-based shared control of a simulated lunar lander.
//!
//! The folders follow a control tick: [`input`] -> [`autonomy`] -> [`allocation`] ->
//! [`physics`] -> [`learning`] -> [`bookkeeping`], with [`condition`] (one plugin per
//! experimental condition) first and the protocol follower ([`study::follower`]) last;
//! [`schedule`] declares that order once and [`state`] holds what flows between the sets, as
//! components of each [`lander`] entity (every tick system runs over all landers). The
//! floor is [`config`] (one file per SPEC section), [`state`], [`lander`], [`schedule`], [`seed`]
//! and [`terminal`]; plain-Rust math sits above it, thin Bevy plugins above that, then the apps
//! ([`app`], [`study`], [`analysis`], [`session`], `view`) and [`cli`] on top. Imports only go
//! down (docs/architecture.md). In a browser (wasm32, feature `web`) the commands, the
//! analysis, the sweeps and the server are left out: the page is the game only.

#![cfg_attr(
    target_arch = "wasm32",
    allow(
        dead_code,
        unused_imports,
        reason = "the browser build leaves the commands out: what only they use is unused there"
    )
)]

pub(crate) mod allocation;
#[cfg(not(target_arch = "wasm32"))]
pub(crate) mod analysis;
pub mod app;
pub(crate) mod autonomy;
#[cfg(not(target_arch = "wasm32"))]
pub mod bench;
pub mod bookkeeping;
#[cfg(not(target_arch = "wasm32"))]
pub(crate) mod calibrate;
#[cfg(not(target_arch = "wasm32"))]
pub mod cli;
#[cfg(not(target_arch = "wasm32"))]
pub(crate) mod compare;
pub mod condition;
pub mod config;
mod error;
pub(crate) mod experiment;
pub mod input;
pub mod lander;
pub mod learning;
pub mod physics;
#[cfg(not(target_arch = "wasm32"))]
pub(crate) mod power;
pub(crate) mod schedule;
pub(crate) mod seed;
#[cfg(not(target_arch = "wasm32"))]
pub mod serve;
pub mod session;
pub mod state;
pub mod study;
pub(crate) mod terminal;
/// The window, and in a browser the page's entry points (`view::web`).
#[cfg(feature = "window")]
pub mod view;

pub use error::{Error, Result};
/// What a visit to the study's web page adds to a participant's record.
pub use experiment::web_record;

/// A shipped file (`assets/...`): under the working directory if it is there, else in the
/// source tree this binary was built from, so the commands work from any folder.
pub fn asset_path(relative: &str) -> std::path::PathBuf {
    let here = std::path::PathBuf::from(relative);
    let built = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(relative);
    if !here.exists() && built.exists() {
        built
    } else {
        here
    }
}
