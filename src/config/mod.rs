//! The scene: every constant of `SPEC.md` as one RON-loadable value, the floor every other
//! module stands on.
//!
//! One file per SPEC section, each with its sub-configs and their range checks: [`world`]
//! (section 1), [`timing`] (2), [`trial`] (3), [`input`] (4), [`learning`] (5), [`autonomy`]
//! (6), [`allocation`] (7), [`protocol`] (8), and [`pilots`] for the simulated people.
//! `SceneConfig::default()` holds the study's values; `scenes/study.ron` spells them out and
//! `scenes/realtime.ron` is the 50-ticks-per-second preset. Every field has a default, so a
//! scene file needs to name only what it changes; an unknown field or a value out of range is
//! refused with a message that names the field.

pub mod allocation;
pub mod autonomy;
mod checker;
pub mod display;
pub mod input;
pub mod learning;
mod names;
pub mod online;
pub mod pilots;
pub mod population;
pub mod protocol;
pub mod timing;
pub mod trial;
pub mod world;

pub use allocation::{AllocationConfig, AllocationRule};
pub use autonomy::{AutonomyConfig, LineSearchCost, PlannerKind};
pub(crate) use checker::Checker;
pub use display::DisplayConfig;
pub use input::{Hand, InputConfig};
pub use learning::{Basis, LearningConfig, OnlineStart};
pub use names::{Named, log_name};
pub use online::OnlineConfig;
pub use pilots::{HumanParams, PilotsConfig};
pub use population::{OperatorParams, PopulationConfig};
pub use protocol::{Condition, ProtocolConfig, Variant};
pub use timing::TimingConfig;
pub use trial::{SuccessConfig, TrialConfig};
pub use world::{
    EngineConfig, GoalConfig, LanderConfig, LegModel, PhysicsConfig, StartConfig, StartNoise,
    WorldConfig,
};

use crate::error::Error;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Everything the world, the lander, the trial rules, the timing and the input mapping need.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct SceneConfig {
    pub world: WorldConfig,
    pub lander: LanderConfig,
    pub engines: EngineConfig,
    pub physics: PhysicsConfig,
    pub start: StartConfig,
    pub goal: GoalConfig,
    pub success: SuccessConfig,
    pub trial: TrialConfig,
    pub timing: TimingConfig,
    pub input: InputConfig,
    /// SPEC 6: the planners.
    pub autonomy: AutonomyConfig,
    /// SPEC 7: the allocation rule.
    pub allocation: AllocationConfig,
    /// SPEC 5: learning.
    pub learning: LearningConfig,
    /// SPEC 8: the study protocol.
    pub protocol: ProtocolConfig,
    /// The simulated participants of `mbsc study`.
    pub population: PopulationConfig,
    /// The scripted `human`, `noisy` and `laggy` pilots.
    pub pilots: PilotsConfig,
    /// What the participant's HUD shows (left out of records while it holds the defaults).
    #[serde(skip_serializing_if = "DisplayConfig::is_default")]
    pub display: DisplayConfig,
    /// The Online learner's choices (left out of records while it holds the defaults).
    #[serde(skip_serializing_if = "OnlineConfig::is_default")]
    pub online: OnlineConfig,
}

impl SceneConfig {
    /// BLAKE3 of the scene as records write it (pretty RON): the scene's content name.
    pub fn content_hash(&self) -> String {
        let text =
            ron::ser::to_string_pretty(self, ron::ser::PrettyConfig::default().struct_names(false))
                .unwrap_or_default();
        content_hash(text.as_bytes())
    }

    /// The real-time preset: 50 control ticks per second of wall time.
    pub fn realtime() -> Self {
        Self {
            timing: TimingConfig {
                ticks_per_second: 50.0,
            },
            ..Self::default()
        }
    }

    /// Parse RON text; `origin` names the source in messages, and every error names the
    /// field (`physics.dt: expected a float ...`), type errors included.
    pub fn from_ron_str(text: &str, origin: &str) -> crate::error::Result<Self> {
        let mut de = ron::de::Deserializer::from_str(text).map_err(|e| Error::parse(origin, e))?;
        let cfg: SceneConfig = match serde_path_to_error::deserialize(&mut de) {
            Ok(c) => c,
            Err(e) => {
                let path = e.path().to_string();
                let at = de.span_error(e.into_inner());
                let field = if path == "." || path.is_empty() {
                    String::new()
                } else {
                    format!("field `{path}`: ")
                };
                return Err(Error::Parse {
                    origin: origin.to_string(),
                    at: Some((at.span.start.line, at.span.start.col)),
                    message: format!("{field}{}", at.code),
                });
            }
        };
        de.end()
            .map_err(|e| Error::parse(origin, de.span_error(e)))?;
        cfg.validate().map_err(|e| e.context(origin))?;
        Ok(cfg)
    }

    /// The scene file named on the command line, or the study's defaults.
    pub fn load_or_default(path: Option<&Path>) -> crate::error::Result<Self> {
        path.map_or_else(|| Ok(Self::default()), Self::load)
    }

    /// Load and validate a scene file.
    pub fn load(path: &Path) -> crate::error::Result<Self> {
        let text = std::fs::read_to_string(path).map_err(Error::io("read scene file", path))?;
        Self::from_ron_str(&text, &path.display().to_string())
    }

    /// The scene as RON text (what `scenes/study.ron` holds).
    pub fn to_ron_string(&self) -> String {
        ron::ser::to_string_pretty(self, ron::ser::PrettyConfig::default().struct_names(false))
            .expect("a scene always serialises")
    }

    /// Check every value against its range, section by section; the error names the field.
    pub fn validate(&self) -> crate::error::Result<()> {
        let mut c = Checker::default();
        self.world.validate(&mut c);
        self.lander.validate(&mut c);
        self.engines.validate(&mut c);
        self.physics.validate(&mut c);
        self.start.validate(&mut c, self.world.width);
        self.goal.validate(&mut c, self.world.width);
        self.success.validate(&mut c);
        self.trial.validate(&mut c);
        self.timing.validate(&mut c);
        self.input.validate(&mut c);
        self.display.validate(&mut c);
        self.autonomy.validate(&mut c);
        self.allocation.validate(&mut c);
        self.online.validate(&mut c);
        if let Err(e) = self.protocol.validate() {
            c.fail(e.to_string());
        }
        self.learning.validate(&mut c);
        self.pilots.validate(&mut c);
        self.population.validate(&mut c);
        c.finish()
    }

    /// Pixels to metres.
    pub fn px(&self, v: f64) -> f64 {
        v / self.world.scale
    }
}

impl SceneConfig {
    /// What every output made with this scene says of it: an allocation rule other than the
    /// authors' per-axis MDA, an Online learner other than the authors' (empty for the
    /// defaults).
    pub fn notices(&self) -> Vec<String> {
        let rule = self.allocation.rule.notice().map(str::to_string);
        rule.into_iter().chain(self.online.notices()).collect()
    }
}

/// BLAKE3 of `bytes`, in hex: how records name the model files and scenes they used, so
/// that they identify them by content and not by a machine's paths.
pub fn content_hash(bytes: &[u8]) -> String {
    blake3::hash(bytes).to_hex().to_string()
}

/// Shoelace area of a polygon (positive when counter-clockwise).
pub fn polygon_area(v: &[(f64, f64)]) -> f64 {
    let n = v.len();
    (0..n)
        .map(|i| {
            let (a, b) = (v[i], v[(i + 1) % n]);
            a.0 * b.1 - b.0 * a.1
        })
        .sum::<f64>()
        / 2.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::ValueEnum;

    /// clap's `ValueEnum` and strum's `serialize_all` name each variant by the same rule, so
    /// the command line takes what the logs write; and each name reads back.
    fn names_agree<T: Named + ValueEnum + std::fmt::Debug + PartialEq>() {
        for &v in T::VARIANTS {
            let clap_name = v.to_possible_value().expect("no variant is skipped");
            assert_eq!(clap_name.get_name(), v.as_str(), "{v:?}");
            assert_eq!(T::parse(v.as_str()), Some(v));
        }
    }

    #[test]
    fn the_command_line_and_the_logs_name_every_variant_alike() {
        names_agree::<Condition>();
        names_agree::<Variant>();
        names_agree::<AllocationRule>();
        names_agree::<PlannerKind>();
        names_agree::<Basis>();
        assert_eq!(Condition::UserOnly.as_str(), "user-only");
        assert_eq!(PlannerKind::SacClassic.as_str(), "sac-classic");
        assert_eq!(AllocationRule::ConfidenceBlend.as_str(), "confidence-blend");
    }

    #[test]
    fn default_round_trips_through_ron() {
        let cfg = SceneConfig::default();
        let text = cfg.to_ron_string();
        assert_eq!(SceneConfig::from_ron_str(&text, "mem").unwrap(), cfg);
    }

    #[test]
    fn unknown_field_is_named() {
        let err = SceneConfig::from_ron_str("(engines: (main_powr: 13.0))", "x.ron").unwrap_err();
        assert!(err.to_string().contains("main_powr"), "{err}");
    }

    #[test]
    fn out_of_range_is_named() {
        let err = SceneConfig::from_ron_str("(physics: (dt: -0.5))", "x.ron").unwrap_err();
        assert!(err.to_string().contains("physics.dt"), "{err}");
        let err = SceneConfig::from_ron_str("(input: (dead_zone: 2.0))", "x.ron").unwrap_err();
        assert!(err.to_string().contains("input.dead_zone"), "{err}");
    }

    #[test]
    fn partial_file_keeps_defaults() {
        let cfg = SceneConfig::from_ron_str("(timing: (ticks_per_second: 50.0))", "x").unwrap();
        assert_eq!(cfg, SceneConfig::realtime());
    }

    #[test]
    fn hull_area_matches_box2d() {
        // 867 px^2 (a 34x10 box plus a 34..28 x 17 trapezoid).
        assert!((polygon_area(&LanderConfig::default().hull_vertices_px) - 867.0).abs() < 1e-9);
    }

    #[test]
    fn a_hull_box2d_could_not_build_is_refused_naming_the_field() {
        use world::hull_problem;
        assert_eq!(
            hull_problem(&LanderConfig::default().hull_vertices_px),
            None
        );
        let concave = [
            (-14.0, 17.0),
            (-17.0, 0.0),
            (-17.0, -10.0),
            (0.0, 5.0),
            (17.0, -10.0),
            (17.0, 0.0),
            (14.0, 17.0),
        ];
        let clockwise: Vec<(f64, f64)> = LanderConfig::default()
            .hull_vertices_px
            .into_iter()
            .rev()
            .collect();
        let nine: Vec<(f64, f64)> = (0..9)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 9.0;
                (10.0 * a.cos(), 10.0 * a.sin())
            })
            .collect();
        // A pentagram: turns left at every vertex but winds twice.
        let star: Vec<(f64, f64)> = (0..5)
            .map(|k| {
                let a = k as f64 * 2.0 * std::f64::consts::TAU / 5.0;
                (10.0 * a.cos(), 10.0 * a.sin())
            })
            .collect();
        let cases: Vec<(Vec<(f64, f64)>, &str)> = vec![
            (concave.to_vec(), "not convex"),
            (clockwise, "not convex"),
            (
                vec![(0.0, 0.0), (10.0, 0.0), (20.0, 0.0), (10.0, 10.0)],
                "in a line",
            ),
            (
                vec![(0.0, 0.0), (10.0, 0.0), (10.0, 0.0), (0.0, 10.0)],
                "repeats a vertex",
            ),
            (vec![(0.0, 0.0), (10.0, 0.0), (20.0, 0.0)], "in a line"),
            (vec![(0.0, 0.0), (10.0, 0.0)], "has 2 vertices"),
            (nine, "has 9 vertices"),
            (star, "crosses itself"),
        ];
        for (v, says) in cases {
            let lander = LanderConfig {
                hull_vertices_px: v.clone(),
                ..LanderConfig::default()
            };
            let cfg = SceneConfig {
                lander,
                ..SceneConfig::default()
            };
            let e = cfg.validate().expect_err(&format!("{v:?} was accepted"));
            assert!(
                e.to_string().contains("lander.hull_vertices_px")
                    && e.to_string().contains(says)
                    && !e.to_string().contains('\n'),
                "{v:?}: {e}"
            );
        }
    }
}
