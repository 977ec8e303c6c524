//! Scripted pilots: plain functions from the goal-relative state to a command `[u1, u2]`.
//!
//! They fly headless runs and tests. The `expert` inverts the SPEC's engine map: it knows the
//! main engine's thrust per tick and the side engines' threshold, as a practised pilot does.

use crate::config::SceneConfig;
use crate::physics::lander_body;

/// A pilot: something that turns the observed state into stick positions.
pub trait Pilot: Send + Sync {
    /// The name the command line uses.
    fn name(&self) -> &str;
    /// Called at the start of every trial with that trial's seed.
    fn reset(&mut self, _trial_seed: u64) {}
    /// `[u1 (main), u2 (side)]`, each in [-1, 1], for goal-relative state `x`.
    fn command(&mut self, x: &[f64; 6]) -> [f64; 2];
}

/// What a pilot with a reaction delay sees: each tick's state goes in, the one `delay` ticks old
/// comes out (the oldest seen, early in a trial).
#[derive(Debug, Clone, Default)]
pub struct Delayed {
    seen: std::collections::VecDeque<[f64; 6]>,
}

impl Delayed {
    /// Records `x` and returns the state `delay` ticks before it.
    pub fn see(&mut self, x: &[f64; 6], delay: usize) -> [f64; 6] {
        self.seen.push_back(*x);
        while self.seen.len() > delay + 1 {
            self.seen.pop_front();
        }
        self.seen.front().copied().unwrap_or(*x)
    }

    /// Forgets what was seen (a new trial).
    pub fn clear(&mut self) {
        self.seen.clear();
    }
}

/// Gains of the expert's cascaded PD controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExpertGains {
    /// Horizontal: desired speed `-kp_x * ex`, limited to `vx_max`; acceleration `kv_x * dv`.
    pub kp_x: f64,
    pub vx_max: f64,
    pub kv_x: f64,
    /// Largest tilt the expert commands (rad).
    pub tilt_max: f64,
    /// Attitude: desired rate `kp_a * (a_target - a)`, limited to `w_max`; stick `kw * dw`.
    pub kp_a: f64,
    pub w_max: f64,
    pub kw: f64,
    /// Vertical: desired speed `-kp_y * ey` within `[-vy_down, vy_up]`; acceleration `kv_y * dv`.
    pub kp_y: f64,
    pub vy_down: f64,
    pub vy_up: f64,
    pub kv_y: f64,
}

impl Default for ExpertGains {
    fn default() -> Self {
        Self {
            kp_x: 0.6,
            vx_max: 2.0,
            kv_x: 1.2,
            tilt_max: 0.35,
            kp_a: 4.0,
            w_max: 1.2,
            kw: 5.0,
            kp_y: 0.9,
            vy_down: 2.0,
            vy_up: 2.0,
            kv_y: 2.5,
        }
    }
}

/// A scripted pilot that flies to `target` (goal-relative, metres) and hovers there.
#[derive(Debug, Clone)]
pub struct Expert {
    name: String,
    pub target: [f64; 2],
    pub gains: ExpertGains,
    /// Upward acceleration of the main engine at full power, m/s^2.
    main_accel: f64,
    /// Magnitude of gravity, m/s^2.
    gravity: f64,
}

impl Expert {
    pub fn new(cfg: &SceneConfig) -> Self {
        Self::with_target(cfg, "expert", [0.0, 0.0])
    }

    pub fn with_target(cfg: &SceneConfig, name: &str, target: [f64; 2]) -> Self {
        let impulse = cfg.engines.main_power * cfg.px(cfg.engines.main_offset_px);
        Self {
            name: name.to_string(),
            target,
            gains: ExpertGains::default(),
            main_accel: impulse / lander_body::lander_mass(cfg) / cfg.physics.dt,
            gravity: -cfg.world.gravity,
        }
    }
}

impl Pilot for Expert {
    fn name(&self) -> &str {
        &self.name
    }

    fn command(&mut self, x: &[f64; 6]) -> [f64; 2] {
        let g = &self.gains;
        let (ex, ey) = (x[0] - self.target[0], x[1] - self.target[1]);
        let (a, vx, vy, w) = (x[2], x[3], x[4], x[5]);
        // Horizontal: the main engine pushes along the hull's up axis (-sin a, cos a), so a
        // positive tilt accelerates to the left.
        let vx_t = (-g.kp_x * ex).clamp(-g.vx_max, g.vx_max);
        let ax = g.kv_x * (vx_t - vx);
        let a_t = (-ax / self.gravity).clamp(-g.tilt_max, g.tilt_max);
        // Attitude: u2 > 0 turns clockwise (negative angular acceleration).
        let w_t = (g.kp_a * (a_t - a)).clamp(-g.w_max, g.w_max);
        let u2 = (g.kw * (w - w_t)).clamp(-1.0, 1.0);
        // Vertical: thrust needed for the wanted vertical acceleration, through the engine map
        // power = (u1 + 1) / 2 in [0.5, 1], off for u1 <= 0.
        let vy_t = (-g.kp_y * ey).clamp(-g.vy_down, g.vy_up);
        let ay = g.kv_y * (vy_t - vy);
        let power = (self.gravity + ay) / (self.main_accel * a.cos().max(0.3));
        let u1 = if power >= 0.5 {
            (2.0 * power - 1.0).clamp(1e-3, 1.0)
        } else if power >= 0.25 {
            1e-3
        } else {
            -1.0
        };
        [u1, u2]
    }
}

/// Gives no input: the lander falls.
#[derive(Debug, Clone, Default)]
pub struct Idle;

impl Pilot for Idle {
    fn name(&self) -> &str {
        "idle"
    }
    fn command(&mut self, _x: &[f64; 6]) -> [f64; 2] {
        [0.0, 0.0]
    }
}

/// Turns the lander upside down with the side engines and holds it there: the hull hits the
/// ground first. While it is still more upright than tilted it brakes its fall with the main
/// engine, so the turn completes before the ground comes.
#[derive(Debug, Clone, Default)]
pub struct Flip;

impl Pilot for Flip {
    fn name(&self) -> &str {
        "flip"
    }
    fn command(&mut self, x: &[f64; 6]) -> [f64; 2] {
        let w_t = (3.0 * (std::f64::consts::PI - x[2])).clamp(-2.0, 2.0);
        let main = if x[2].cos() > 0.3 && x[4] < 0.5 {
            0.6
        } else {
            -1.0
        };
        [main, (5.0 * (x[5] - w_t)).clamp(-1.0, 1.0)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expert_commands_are_in_range_and_sensible() {
        let cfg = SceneConfig::default();
        let mut e = Expert::new(&cfg);
        // Far above the goal and falling fast: full main engine.
        let u = e.command(&[0.0, 5.0, 0.0, 0.0, -6.0, 0.0]);
        assert!(u[0] > 0.9, "{u:?}");
        // Right of the goal, at rest, upright: turn left (counter-clockwise, u2 < 0).
        let u = e.command(&[4.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        assert!(u[1] < -0.5, "{u:?}");
        // Rising fast: main engine off.
        let u = e.command(&[0.0, 0.0, 0.0, 0.0, 4.0, 0.0]);
        assert!(u[0] <= 0.0, "{u:?}");
        for s in [
            [1e3, -1e3, 3.0, 50.0, -50.0, 9.0],
            [-1e3, 1e3, -3.0, -50.0, 50.0, -9.0],
        ] {
            let u = e.command(&s);
            assert!(u.iter().all(|v| v.is_finite() && v.abs() <= 1.0));
        }
    }
}
