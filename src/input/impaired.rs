//! Impaired pilots: the corruptions of a good pilot that shared-autonomy studies use to stand
//! in for people, and a human-like base pilot with a reaction delay and motor noise.
//!
//! - `noisy`: with probability 0.3 a tick's input is replaced by a uniform random one.
//! - `laggy`: with probability 0.8 the previous tick's input is repeated.
//!
//! Both wrap [`Human`], the expert seen through a human's reaction delay and motor noise (see
//! [`HumanParams`]); the plain expert under either corruption still lands almost every trial,
//! which would make the corruption meaningless for a shared-control comparison. The same
//! [`Human`], with gain errors, lapses and practice, is the participant of the noisy-expert
//! population (`scenes/noisy-population.ron`).

use crate::config::pilots::HumanParams;

use super::pilot::{Delayed, Expert, Pilot};
use crate::config::SceneConfig;
use crate::seed;
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// The expert through a [`HumanParams`] human.
#[derive(Clone)]
pub struct Human {
    expert: Expert,
    pub params: HumanParams,
    /// Trials flown so far (practice).
    pub trials_flown: u32,
    seen: Delayed,
    rng: ChaCha8Rng,
    stream: u64,
    name: String,
    noise: f64,
    lapse: f64,
}

impl Human {
    /// The `human` pilot.
    pub fn new(cfg: &SceneConfig, params: HumanParams) -> Self {
        Self::named(cfg, params, "human", seed::HUMAN_STREAM)
    }

    /// A human called `name` drawing from its own random stream `stream`.
    pub fn named(cfg: &SceneConfig, params: HumanParams, name: &str, stream: u64) -> Self {
        let mut expert = Expert::new(cfg);
        let g = &mut expert.gains;
        for k in [
            &mut g.kp_x,
            &mut g.kv_x,
            &mut g.kp_a,
            &mut g.kw,
            &mut g.kp_y,
            &mut g.kv_y,
        ] {
            *k *= params.gain;
        }
        Self {
            expert,
            params,
            trials_flown: 0,
            seen: Delayed::default(),
            rng: seed::stream(0, stream),
            stream,
            name: name.to_string(),
            noise: params.motor_noise,
            lapse: params.lapse,
        }
    }

    /// Motor noise and lapse rate now, after `trials_flown` trials of practice.
    pub fn current(&self) -> (f64, f64) {
        (self.noise, self.lapse)
    }
}

impl Pilot for Human {
    fn name(&self) -> &str {
        &self.name
    }
    fn reset(&mut self, trial_seed: u64) {
        let keep = (1.0 - self.params.learning_rate)
            .clamp(0.0, 1.0)
            .powi(self.trials_flown as i32);
        self.noise = self.params.motor_noise * keep;
        self.lapse = self.params.lapse * keep;
        self.trials_flown += 1;
        self.expert.reset(trial_seed);
        self.seen.clear();
        self.rng = seed::stream(trial_seed, seed::PILOT_STREAM ^ self.stream);
    }
    fn command(&mut self, x: &[f64; 6]) -> [f64; 2] {
        let old = self.seen.see(x, self.params.delay_ticks);
        let u = self.expert.command(&old);
        let noise = Normal::new(0.0, self.noise.max(0.0)).expect("a finite standard deviation");
        let u = [0, 1].map(|i| (u[i] + noise.sample(&mut self.rng)).clamp(-1.0, 1.0));
        // No draw at all without lapses, so the stream of a lapse-free human is its noise alone.
        if self.lapse > 0.0 && self.rng.random_range(0.0..1.0) < self.lapse {
            [
                self.rng.random_range(-1.0..=1.0),
                self.rng.random_range(-1.0..=1.0),
            ]
        } else {
            u
        }
    }
}

/// With probability `p` a tick's input is replaced by a uniform random one in [-1, 1]^2.
pub struct Noisy {
    inner: Box<dyn Pilot>,
    pub p: f64,
    rng: ChaCha8Rng,
}

impl Noisy {
    pub fn new(inner: Box<dyn Pilot>, p: f64) -> Self {
        Self {
            inner,
            p,
            rng: seed::stream(0, seed::NOISY_STREAM),
        }
    }
}

impl Pilot for Noisy {
    fn name(&self) -> &str {
        "noisy"
    }
    fn reset(&mut self, trial_seed: u64) {
        self.inner.reset(trial_seed);
        self.rng = seed::stream(trial_seed, seed::PILOT_STREAM ^ seed::NOISY_STREAM);
    }
    fn command(&mut self, x: &[f64; 6]) -> [f64; 2] {
        let u = self.inner.command(x);
        if self.rng.random_range(0.0..1.0) < self.p {
            [
                self.rng.random_range(-1.0..=1.0),
                self.rng.random_range(-1.0..=1.0),
            ]
        } else {
            u
        }
    }
}

/// With probability `p` the previous tick's input is repeated.
pub struct Laggy {
    inner: Box<dyn Pilot>,
    pub p: f64,
    prev: Option<[f64; 2]>,
    rng: ChaCha8Rng,
}

impl Laggy {
    pub fn new(inner: Box<dyn Pilot>, p: f64) -> Self {
        Self {
            inner,
            p,
            prev: None,
            rng: seed::stream(0, seed::LAGGY_STREAM),
        }
    }
}

impl Pilot for Laggy {
    fn name(&self) -> &str {
        "laggy"
    }
    fn reset(&mut self, trial_seed: u64) {
        self.inner.reset(trial_seed);
        self.prev = None;
        self.rng = seed::stream(trial_seed, seed::PILOT_STREAM ^ seed::LAGGY_STREAM);
    }
    fn command(&mut self, x: &[f64; 6]) -> [f64; 2] {
        let fresh = self.inner.command(x);
        let u = match self.prev {
            Some(p) if self.rng.random_range(0.0..1.0) < self.p => p,
            _ => fresh,
        };
        self.prev = Some(u);
        u
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::pilots::{LAGGY_P, NOISY_P};

    #[test]
    fn laggy_repeats_and_noisy_replaces_at_their_rates() {
        let cfg = SceneConfig::default();
        let x = [1.0, 2.0, 0.0, 0.0, -1.0, 0.0];
        struct Count(f64);
        impl Pilot for Count {
            fn name(&self) -> &str {
                "count"
            }
            fn command(&mut self, _x: &[f64; 6]) -> [f64; 2] {
                self.0 += 1e-3;
                [self.0, -self.0]
            }
        }
        let mut l = Laggy::new(Box::new(Count(0.0)), LAGGY_P);
        l.reset(5);
        let mut prev = l.command(&x);
        let mut repeats = 0;
        for _ in 0..10_000 {
            let u = l.command(&x);
            repeats += usize::from(u == prev);
            prev = u;
        }
        assert!((repeats as f64 / 1e4 - 0.8).abs() < 0.02, "{repeats}");
        let mut n = Noisy::new(Box::new(Count(0.0)), NOISY_P);
        n.reset(5);
        let replaced = (0..10_000).filter(|_| {
            let u = n.command(&x);
            u[0] != -u[1]
        });
        let r = replaced.count() as f64 / 1e4;
        assert!((r - 0.3).abs() < 0.02, "{r}");
        let mut h = Human::new(&cfg, HumanParams::default());
        h.reset(1);
        assert!(h.command(&x).iter().all(|v| v.abs() <= 1.0));
    }
}
