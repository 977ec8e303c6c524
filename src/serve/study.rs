//! The study file `mbsc serve --study FILE` reads (RON): the keys, the scene, the consent
//! text, the device check's limits, the cap on participants and on each one's uploads, and the
//! recruitment platform's link for each way a participant's visit ends (docs/online.md).
use crate::error::{Error, Result};

use crate::config::Variant;
use crate::experiment::web_record::DeviceReport;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A study as `mbsc serve --study FILE` reads it (RON).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyConfig {
    /// Given in the participants' link (`study=`): every page's request carries it.
    pub study_key: String,
    /// The experimenter's: the status page and the report.
    pub experimenter_key: String,
    /// How many participants may take part. Those who declined, whose device was refused, or
    /// whom the experimenter marked returned do not count; past the cap a new ID is told the
    /// study is full (and given `links.study_full`).
    pub max_participants: u32,
    /// The information sheet and consent form, plain text or Markdown (by the file's ending,
    /// `.md`), shown before anything is recorded; relative to the study file. Without it the
    /// page asks for no consent (the server says so as it starts).
    #[serde(default)]
    pub consent: Option<PathBuf>,
    /// Where the page sends a participant at each end of their visit.
    #[serde(default)]
    pub links: Links,
    /// What the device check before consent asks of the participant's browser.
    #[serde(default)]
    pub device: DeviceLimits,
    /// The bound on each participant's uploads.
    #[serde(default)]
    pub limits: UploadLimits,
    /// The scene the pages fly (default: the study's).
    #[serde(default)]
    pub scene: Option<PathBuf>,
    /// The variant when the link names none.
    #[serde(default = "default_variant")]
    pub variant: Variant,
    /// Whether the link may name a scripted pilot (`pilot=expert`): for tests, never for a study.
    #[serde(default)]
    pub test_options: bool,
}

fn default_variant() -> Variant {
    Variant::Nonlinear
}

/// The recruitment platform's links, one per outcome (Prolific: a completion code each).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Links {
    /// The protocol is done and every trial reached the server (Prolific's completion link).
    #[serde(default)]
    pub completed: Option<String>,
    /// The participant did not agree to take part (`NO_CONSENT`).
    #[serde(default)]
    pub no_consent: Option<String>,
    /// The device check refused the browser (`INCOMPATIBLE_DEVICE`).
    #[serde(default)]
    pub incompatible_device: Option<String>,
    /// `max_participants` have taken part already.
    #[serde(default)]
    pub study_full: Option<String>,
}

/// How a participant's visit can end, each with its link.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Ending {
    Completed,
    NoConsent,
    IncompatibleDevice,
    StudyFull,
}

impl Links {
    /// The link for `ending`, if the study file gives one.
    pub fn of(&self, ending: Ending) -> Option<&str> {
        match ending {
            Ending::Completed => self.completed.as_deref(),
            Ending::NoConsent => self.no_consent.as_deref(),
            Ending::IncompatibleDevice => self.incompatible_device.as_deref(),
            Ending::StudyFull => self.study_full.as_deref(),
        }
    }
}

/// The device check's limits (jsPsych's browser-check and Gorilla's requirements do the same).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DeviceLimits {
    /// The smallest window, in CSS pixels: the game's panels and world fit from 1024 x 640.
    pub min_width: u32,
    pub min_height: u32,
    /// The slowest frame rate the page accepts, measured over `measure_seconds`: below 30 the
    /// game's 50 Hz physics runs several ticks a frame and the lander is seen in jumps.
    pub min_fps: f64,
    pub measure_seconds: f64,
}

impl DeviceLimits {
    /// Why `d` falls short of the limits, each reason in plain words (none: it passes).
    pub fn shortfalls(&self, d: &DeviceReport) -> Vec<String> {
        let mut why = Vec::new();
        if !d.webgl2 {
            why.push("this browser cannot draw the game (it has no WebGL2): please use a recent Chrome, Edge or Firefox on a computer".to_string());
        }
        if d.touch_only {
            why.push(
                "the study needs a keyboard or a gamepad: it cannot be done on a phone or a tablet"
                    .to_string(),
            );
        }
        if d.window_width < self.min_width || d.window_height < self.min_height {
            why.push(format!(
                "the browser window is {} x {} pixels, smaller than the study's {} x {} (make the window larger, or use a larger screen)",
                d.window_width, d.window_height, self.min_width, self.min_height
            ));
        }
        if d.fps < self.min_fps {
            why.push(format!(
                "the browser draws {:.0} frames a second here, fewer than the study's {:.0} (close other programs and tabs, or use another computer)",
                d.fps, self.min_fps
            ));
        }
        why
    }
}

impl Default for DeviceLimits {
    fn default() -> Self {
        Self {
            min_width: 1024,
            min_height: 640,
            min_fps: 30.0,
            measure_seconds: 2.0,
        }
    }
}

/// How much one participant may upload: the protocol's own counts times `margin`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct UploadLimits {
    /// The bound over what the protocol records when flown once (restarts and free play fit).
    pub margin: f64,
    /// The longest flight, in minutes, a participant's protocol takes (the scenes have no
    /// trial time-out, so the ticks are bounded by time).
    pub flight_minutes: f64,
}

impl Default for UploadLimits {
    fn default() -> Self {
        Self {
            margin: 3.0,
            flight_minutes: 60.0,
        }
    }
}

/// The shortest key accepted.
pub const MIN_KEY: usize = 16;

/// Whether `u` is a link a page may send a participant to.
fn is_link(u: &str) -> bool {
    u.starts_with("https://") || u.starts_with("http://")
}

impl StudyConfig {
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(Error::io("read study file", path))?;
        let mut c: Self = ron::from_str(&text).map_err(Error::in_file(path))?;
        let at = |m: String| Error::config(format!("{}: {m}", path.display()));
        for (name, k) in [
            ("study_key", &c.study_key),
            ("experimenter_key", &c.experimenter_key),
        ] {
            if k.len() < MIN_KEY
                || !k
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
            {
                return Err(at(format!(
                    "{name} must be at least {MIN_KEY} letters, digits, - or _ (make one with `openssl rand -hex 16`)"
                )));
            }
        }
        if c.study_key == c.experimenter_key {
            return Err(at(
                "the study key and the experimenter's key must differ".into()
            ));
        }
        if c.max_participants == 0 {
            return Err(at("max_participants must be at least 1".into()));
        }
        for (name, link) in [
            ("completed", &c.links.completed),
            ("no_consent", &c.links.no_consent),
            ("incompatible_device", &c.links.incompatible_device),
            ("study_full", &c.links.study_full),
        ] {
            if let Some(u) = link
                && !is_link(u)
            {
                return Err(at(format!(
                    "links.{name} must be an http(s) link, not `{u}`"
                )));
            }
        }
        let d = &c.device;
        let ok =
            |v: f64, low: f64, open: bool| v.is_finite() && if open { v > low } else { v >= low };
        if d.min_width == 0
            || d.min_height == 0
            || !ok(d.min_fps, 0.0, false)
            || !ok(d.measure_seconds, 0.0, true)
        {
            return Err(at(format!(
                "device: min_width and min_height must be at least 1, min_fps at least 0 and measure_seconds above 0 (got {d:?})"
            )));
        }
        let l = &c.limits;
        if !ok(l.margin, 1.0, false) || !ok(l.flight_minutes, 0.0, true) {
            return Err(at(format!(
                "limits: margin must be at least 1 and flight_minutes above 0 (got {l:?})"
            )));
        }
        let base = path.parent().unwrap_or(Path::new("."));
        if let Some(p) = &c.consent {
            let full = base.join(p);
            if !full.is_file() {
                return Err(at(format!("consent: no file {}", full.display())));
            }
            c.consent = Some(full);
        }
        Ok(c)
    }
}

/// The information sheet as the page shows it, and the hash the participant's answer names.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConsentText {
    pub text: String,
    /// `markdown` or `plain`.
    pub format: String,
    /// BLAKE3 of the text's bytes.
    pub hash: String,
}

impl ConsentText {
    pub fn read(path: &Path) -> Result<Self> {
        let text =
            std::fs::read_to_string(path).map_err(Error::io("read the consent text", path))?;
        if text.trim().is_empty() {
            return Err(Error::refused(format!(
                "the consent text {} is empty",
                path.display()
            )));
        }
        let markdown = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("md") || e.eq_ignore_ascii_case("markdown"));
        Ok(Self {
            hash: blake3::hash(text.as_bytes()).to_hex().to_string(),
            text,
            format: if markdown { "markdown" } else { "plain" }.into(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(body: &str) -> Result<StudyConfig> {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("study.ron");
        std::fs::write(&p, body).unwrap();
        StudyConfig::load(&p)
    }

    const KEYS: &str = "study_key: \"s0123456789abcdef\", experimenter_key: \"e0123456789abcdef\"";

    #[test]
    fn a_study_file_names_its_cap_and_its_links_are_links() {
        let e = load(&format!("({KEYS})")).unwrap_err();
        assert!(e.to_string().contains("max_participants"), "{e}");
        let e = load(&format!("({KEYS}, max_participants: 0)")).unwrap_err();
        assert!(e.to_string().contains("at least 1"), "{e}");
        let e = load(&format!(
            "({KEYS}, max_participants: 4, links: (no_consent: Some(\"ftp://x\")))"
        ))
        .unwrap_err();
        assert!(e.to_string().contains("links.no_consent"), "{e}");
        let e = load(&format!(
            "({KEYS}, max_participants: 4, consent: Some(\"nowhere.md\"))"
        ))
        .unwrap_err();
        assert!(e.to_string().contains("consent: no file"), "{e}");
        let c = load(&format!(
            "({KEYS}, max_participants: 4, device: (min_fps: 50.0))"
        ))
        .unwrap();
        assert_eq!(
            (c.device.min_width, c.device.min_height, c.device.min_fps),
            (1024, 640, 50.0)
        );
        assert_eq!(c.limits, UploadLimits::default());
    }

    #[test]
    fn the_study_file_in_the_docs_loads() {
        let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/online.md"))
            .unwrap();
        let start = doc
            .find("    (\n        study_key")
            .expect("the docs' study file");
        let end = start + doc[start..].find("\n    )\n").unwrap() + 6;
        let ron: String = doc[start..end]
            .lines()
            .map(|l| l.strip_prefix("    ").unwrap_or(l))
            .collect::<Vec<_>>()
            .join("\n");
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("consent.md"), "# About\n\nText.\n").unwrap();
        let ron = ron.replace("Some(\"scenes/realtime.ron\")", "None");
        std::fs::write(dir.path().join("study.ron"), &ron).unwrap();
        let c = StudyConfig::load(&dir.path().join("study.ron"))
            .unwrap_or_else(|e| panic!("{e}\n{ron}"));
        assert_eq!(
            (c.max_participants, c.links.of(Ending::StudyFull).is_some()),
            (48, true)
        );
    }
}
