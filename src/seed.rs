//! Seeds: one run seed gives every trial its own reproducible stream.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// SplitMix64's finaliser: a well-mixed 64-bit value from any input.
pub fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of trial `index` of a run seeded with `run_seed`.
pub fn trial_seed(run_seed: u64, index: u32) -> u64 {
    mix64(mix64(run_seed) ^ u64::from(index).wrapping_mul(0xD1B5_4A32_D192_ED03))
}

/// A sub-stream of `seed` for a named purpose (so that, say, a pilot's noise and the world's
/// dispersion never share draws).
pub fn stream(seed: u64, purpose: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(mix64(seed ^ mix64(purpose)))
}

/// Stream purposes.
pub const WORLD_STREAM: u64 = 1;
pub const PILOT_STREAM: u64 = 2;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trial_seeds_differ_and_repeat() {
        let a: Vec<u64> = (0..100).map(|i| trial_seed(1, i)).collect();
        let b: Vec<u64> = (0..100).map(|i| trial_seed(1, i)).collect();
        assert_eq!(a, b);
        let mut s = a.clone();
        s.sort_unstable();
        s.dedup();
        assert_eq!(s.len(), 100);
        assert_ne!(trial_seed(1, 0), trial_seed(2, 0));
    }
}
