//! Impaired pilots: the corruptions of a good pilot that shared-autonomy studies use to stand
//! in for people, and a human-like base pilot with a reaction delay and motor noise.
//!
//! - `noisy`: with probability 0.3 a tick's input is replaced by a uniform random one.
//! - `laggy`: with probability 0.8 the previous tick's input is repeated.
//!
//! Both wrap [`Human`], the expert seen through a human's reaction delay and motor noise (see
//! [`HumanParams`]); the plain expert under either corruption still lands almost every trial,
//! which would make the corruption meaningless for a shared-control comparison.

use super::pilot::{Expert, Pilot};
use crate::config::SceneConfig;
use crate::seed;
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use std::collections::VecDeque;

/// Stream purposes, so that each impairment draws its own numbers.
const NOISY_STREAM: u64 = 0x4e4f_4953;
const LAGGY_STREAM: u64 = 0x4c41_4759;
const HUMAN_STREAM: u64 = 0x4855_4d41;

/// A human's reaction delay and motor noise on top of the expert.
///
/// The defaults are the smallest of a scan (delay 0, 3, 5, 6, 7, 8, 9, 10, 12 ticks; noise 0,
/// 0.1, 0.2, 0.3) at which neither `noisy` nor `laggy` lands more than half of 100 User Only
/// trials (`mbsc simulate --pilot noisy|laggy --trials 100 --seed 3`): the plain expert lands
/// 100 and 82; with 9 ticks of delay `noisy` still lands 57-58; with 10 ticks (0.2 s, a typical
/// human reaction time) and noise 0.1 it lands 16 and `laggy` 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HumanParams {
    /// The pilot acts on the state this many ticks old (one tick = 1/50 s of simulated time).
    pub delay_ticks: usize,
    /// Standard deviation of Gaussian noise added to each stick axis (then clipped to [-1, 1]).
    pub motor_noise: f64,
}

impl Default for HumanParams {
    fn default() -> Self {
        Self {
            delay_ticks: 10,
            motor_noise: 0.1,
        }
    }
}

/// The expert through a reaction delay and motor noise.
pub struct Human {
    expert: Expert,
    pub params: HumanParams,
    seen: VecDeque<[f64; 6]>,
    noise: Normal<f64>,
    rng: ChaCha8Rng,
    name: String,
}

impl Human {
    pub fn new(cfg: &SceneConfig, params: HumanParams) -> Self {
        Self {
            expert: Expert::new(cfg),
            params,
            seen: VecDeque::new(),
            noise: Normal::new(0.0, params.motor_noise.max(0.0))
                .expect("a finite standard deviation"),
            rng: seed::stream(0, HUMAN_STREAM),
            name: "human".into(),
        }
    }
}

impl Pilot for Human {
    fn name(&self) -> &str {
        &self.name
    }
    fn reset(&mut self, trial_seed: u64) {
        self.expert.reset(trial_seed);
        self.seen.clear();
        self.rng = seed::stream(trial_seed, seed::PILOT_STREAM ^ HUMAN_STREAM);
    }
    fn command(&mut self, x: &[f64; 6]) -> [f64; 2] {
        self.seen.push_back(*x);
        while self.seen.len() > self.params.delay_ticks + 1 {
            self.seen.pop_front();
        }
        let old = self.seen.front().copied().unwrap_or(*x);
        let u = self.expert.command(&old);
        [0, 1].map(|i| (u[i] + self.noise.sample(&mut self.rng)).clamp(-1.0, 1.0))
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
            rng: seed::stream(0, NOISY_STREAM),
        }
    }
}

impl Pilot for Noisy {
    fn name(&self) -> &str {
        "noisy"
    }
    fn reset(&mut self, trial_seed: u64) {
        self.inner.reset(trial_seed);
        self.rng = seed::stream(trial_seed, seed::PILOT_STREAM ^ NOISY_STREAM);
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
            rng: seed::stream(0, LAGGY_STREAM),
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
        self.rng = seed::stream(trial_seed, seed::PILOT_STREAM ^ LAGGY_STREAM);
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

/// Probability that `noisy` replaces a tick's input.
pub const NOISY_P: f64 = 0.3;
/// Probability that `laggy` repeats the previous input.
pub const LAGGY_P: f64 = 0.8;

#[cfg(test)]
mod tests {
    use super::*;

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
