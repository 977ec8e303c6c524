//! The scripted pilots by name, as `mbsc simulate --pilot` and `mbsc play --pilot` take them.

use super::impaired::{Human, Laggy, Noisy};
use super::pilot::{Expert, Flip, Idle, Pilot};
use crate::config::SceneConfig;

/// The scripted pilots' names.
pub const SCRIPTED_PILOTS: [&str; 9] = [
    "expert", "idle", "flip", "drift", "hover", "climb", "human", "noisy", "laggy",
];

/// Build a scripted pilot by name: `expert` (to the goal), `idle` (no input), `flip` (upside
/// down), `drift` (flies out to the left), `hover` (holds 3 m above the goal), `climb` (holds
/// 20 m above the goal, out of the top of the view, as a novice's long burn leaves it), `human` (the
/// expert with a reaction delay and motor noise), `noisy` and `laggy` (that human, corrupted; see
/// [`super::impaired`]).
pub fn scripted_pilot(name: &str, cfg: &SceneConfig) -> Result<Box<dyn Pilot>, String> {
    Ok(match name {
        "expert" => Box::new(Expert::new(cfg)),
        "idle" => Box::new(Idle),
        "flip" => Box::new(Flip),
        "drift" => Box::new(Expert::with_target(cfg, "drift", [-40.0, 3.0])),
        "hover" => Box::new(Expert::with_target(cfg, "hover", [0.0, 3.0])),
        "climb" => Box::new(Expert::with_target(cfg, "climb", [0.0, 20.0])),
        "human" => Box::new(Human::new(cfg, cfg.pilots.human)),
        "noisy" => Box::new(Noisy::new(
            Box::new(Human::new(cfg, cfg.pilots.human)),
            cfg.pilots.noisy_probability,
        )),
        "laggy" => Box::new(Laggy::new(
            Box::new(Human::new(cfg, cfg.pilots.human)),
            cfg.pilots.laggy_probability,
        )),
        other => {
            return Err(format!(
                "unknown pilot `{other}`; choose one of: {}",
                SCRIPTED_PILOTS.join(", ")
            ));
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_pilot_is_refused_with_the_list() {
        let err = scripted_pilot("ace", &SceneConfig::default())
            .err()
            .unwrap();
        assert!(err.contains("expert"));
    }
}
