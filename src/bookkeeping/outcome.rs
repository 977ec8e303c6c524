//! How a trial ends (SPEC section 3), as a plain function of the observed state and contacts.

use crate::config::SceneConfig;
use crate::state::Contacts;
use crate::state::Outcome;

/// Is the goal-relative state `x` a success (SPEC 3)?
pub(crate) fn is_success(cfg: &SceneConfig, x: &[f64; 6]) -> bool {
    let s = &cfg.success;
    x[0].hypot(x[1]) < s.max_distance
        && x[3].abs() < s.max_vx
        && x[4].abs() < s.max_vy
        && x[5].abs() < s.max_angular_velocity
        && x[2].abs() < s.max_tilt
}

/// The outcome of the tick that produced state `x` (goal-relative) and `contacts`, if the trial
/// ends there. `ticks` counts the recorded ticks of the trial including this one. Order: crash,
/// leg contact, out of bounds, success, timeout.
pub(crate) fn judge(
    cfg: &SceneConfig,
    x: &[f64; 6],
    contacts: Contacts,
    ticks: u32,
) -> Option<Outcome> {
    let px = x[0] + cfg.goal.position.0;
    if contacts.hull {
        Some(Outcome::Crash)
    } else if contacts.leg && cfg.trial.leg_contact_ends_trial {
        Some(Outcome::LegContact)
    } else if px <= 0.0 || px >= cfg.world.width {
        Some(Outcome::OutOfBounds)
    } else if is_success(cfg, x) {
        Some(Outcome::Success)
    } else if cfg.trial.timeout_ticks.is_some_and(|t| ticks >= t) {
        Some(Outcome::Timeout)
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Named;
    use strum::VariantArray;

    fn contacts(hull: bool, leg: bool) -> Contacts {
        Contacts { hull, leg }
    }

    #[test]
    fn rules() {
        let mut cfg = SceneConfig::default();
        let none = Contacts::default();
        assert_eq!(judge(&cfg, &[0.0; 6], none, 1), Some(Outcome::Success));
        assert_eq!(judge(&cfg, &[0.0, 0.0, 0.0, 1.2, 0.0, 0.0], none, 1), None);
        assert_eq!(
            judge(&cfg, &[0.0, 0.0, 0.3, 0.0, 0.0, 0.0], none, 1),
            None,
            "not upright"
        );
        assert_eq!(judge(&cfg, &[0.95, 0.0, 0.0, 0.0, 0.0, 0.0], none, 1), None);
        assert_eq!(
            judge(&cfg, &[-10.0, 3.0, 0.0, 0.0, 0.0, 0.0], none, 1),
            Some(Outcome::OutOfBounds)
        );
        assert_eq!(
            judge(&cfg, &[10.0, 3.0, 0.0, 0.0, 0.0, 0.0], none, 1),
            Some(Outcome::OutOfBounds)
        );
        let far = [3.0, 3.0, 0.0, 0.0, 0.0, 0.0];
        assert_eq!(
            judge(&cfg, &far, contacts(true, true), 1),
            Some(Outcome::Crash)
        );
        assert_eq!(
            judge(&cfg, &far, contacts(false, true), 1),
            Some(Outcome::LegContact)
        );
        cfg.trial.leg_contact_ends_trial = false;
        assert_eq!(judge(&cfg, &far, contacts(false, true), 1), None);
        cfg.trial.timeout_ticks = Some(5);
        assert_eq!(judge(&cfg, &far, none, 4), None);
        assert_eq!(judge(&cfg, &far, none, 5), Some(Outcome::Timeout));
        for &o in Outcome::VARIANTS {
            assert_eq!(Outcome::parse(o.as_str()), Some(o));
        }
    }
}
