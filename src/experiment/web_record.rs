//! What a participant's visit to the study's web page adds to their record: the Latin-square
//! row the study server assigned, the consent they gave (to which text, when), what the device
//! check measured, and the recruitment platform's IDs. The server keeps it in its own record
//! of the participant and hands it to the page, which writes it into `participant.ron` (field
//! `web`) with the rest of the record.
use crate::error::{Error, Result};

use serde::{Deserialize, Serialize};

/// A participant's answer to the information sheet.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Consent {
    /// `true`: "I agree"; `false`: "I do not agree".
    pub agreed: bool,
    /// When the server received the answer: seconds since 1970 (UTC).
    pub at: u64,
    /// BLAKE3 of the text shown (the study file's `consent`).
    pub text_hash: String,
}

/// What the page's device check measured (the check passes or refuses on the study file's
/// `device` limits).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DeviceReport {
    pub user_agent: String,
    /// The screen and the browser window's inner size, CSS pixels.
    pub screen_width: u32,
    pub screen_height: u32,
    pub window_width: u32,
    pub window_height: u32,
    /// `devicePixelRatio`.
    pub pixel_ratio: f64,
    /// Frames a second, measured with `requestAnimationFrame`.
    pub fps: f64,
    /// `WEBGL_debug_renderer_info`'s renderer, or the context's `RENDERER`; empty without WebGL2.
    pub webgl_renderer: String,
    pub webgl2: bool,
    /// Whether the primary pointer is coarse and nothing finer is there (a phone, a tablet).
    pub touch_only: bool,
    /// What the page saw of the input devices: `keyboard`, `gamepad`, or both.
    pub input: String,
}

/// The recruitment platform's IDs from the participant's link (Prolific's `STUDY_ID` and
/// `SESSION_ID`; `PROLIFIC_PID` is the participant's ID).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PlatformIds {
    #[serde(default)]
    pub study_id: Option<String>,
    #[serde(default)]
    pub session_id: Option<String>,
}

impl PlatformIds {
    /// Prolific's IDs are 24 hexadecimal characters; anything of up to 64 letters, digits, `-`
    /// and `_` is kept, anything else refused.
    pub fn check(&self) -> Result<()> {
        for (name, v) in [
            ("STUDY_ID", &self.study_id),
            ("SESSION_ID", &self.session_id),
        ] {
            if let Some(v) = v
                && (v.is_empty()
                    || v.len() > 64
                    || !v
                        .chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_'))
            {
                return Err(Error::refused(format!(
                    "{name} `{v}` is not an ID (1-64 letters, digits, - or _)"
                )));
            }
        }
        Ok(())
    }
}

/// A participant's visit to the web page, as `participant.ron` records it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WebRecord {
    /// The Latin-square row the study server assigned (the least used at arrival).
    pub row: usize,
    #[serde(default)]
    pub consent: Option<Consent>,
    #[serde(default)]
    pub device: Option<DeviceReport>,
    #[serde(default)]
    pub platform: PlatformIds,
}
