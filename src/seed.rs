//! Seeds: one run seed gives every trial its own reproducible stream.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// SplitMix64's finaliser: a well-mixed 64-bit value from any input.
pub(crate) fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of trial `index` of a run seeded with `run_seed`.
pub(crate) fn trial_seed(run_seed: u64, index: u32) -> u64 {
    mix64(mix64(run_seed) ^ u64::from(index).wrapping_mul(0xD1B5_4A32_D192_ED03))
}

/// The game's seed when none is given (`mbsc play --seed`, the page's `seed=`): a participant's
/// trials are the same in the lab and online.
pub(crate) const GAME_SEED: u64 = 0;

/// Whose session a run seed is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Session<'a> {
    /// A person in the game: participant `id`, and for free play which start of that
    /// participant's it is (`None`: the protocol, whose introduction and conditions share one
    /// seed). A participant's protocol trials are the same in every run of the game with that
    /// seed.
    Person {
        id: &'a str,
        free_play_start: Option<u32>,
    },
    /// Simulated participant `q` of a study: the introduction's and the conditions' trials
    /// draw from it.
    Simulated(usize),
}

/// The run seed of a session, from the game's `--seed` or the study's seed (one definition
/// for both: every session's trials draw from it).
pub(crate) fn session_seed(seed: u64, session: Session<'_>) -> u64 {
    match session {
        Session::Person {
            id,
            free_play_start,
        } => {
            // FNV-1a of the ID.
            let h = id.bytes().fold(0xcbf2_9ce4_8422_2325_u64, |h, b| {
                (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
            });
            let start = free_play_start.map_or(0, |k| mix64(u64::from(k) + 1));
            mix64(mix64(seed) ^ h ^ start)
        }
        Session::Simulated(q) => mix64(trial_seed(seed, q as u32) ^ 0x5345_5353),
    }
}

/// The study seed of `mbsc power`'s replicate `r` of `--seed seed`.
pub(crate) fn power_replicate_seed(seed: u64, r: u32) -> u64 {
    mix64(mix64(seed) ^ mix64(u64::from(r) + 1))
}

/// The study seed of `mbsc calibrate`'s replicate `r` of `--seed seed`: a stream apart from
/// the seeds of `mbsc study` (the seed itself) and `mbsc power` ([`power_replicate_seed`]).
pub(crate) fn calibration_seed(seed: u64, r: u32) -> u64 {
    mix64(mix64(seed ^ CALIBRATION_STREAM) ^ mix64(u64::from(r) + 1))
}

/// The study seed of `mbsc calibrate --recover`'s replicate `r` of `size` pilots under
/// `--seed seed`: a stream apart from the study, power and calibration seeds.
pub(crate) fn recovery_seed(seed: u64, size: usize, r: u32) -> u64 {
    mix64(mix64(seed ^ RECOVERY_STREAM) ^ mix64(((size as u64) << 32) + u64::from(r) + 1))
}

/// The run seed of `mbsc compare`'s peer pilot `name` (`noisy`, `laggy`) under `--seed seed`.
pub(crate) fn peer_seed(seed: u64, name: &str) -> u64 {
    name.bytes()
        .fold(mix64(seed ^ PEER_STREAM), |h, b| mix64(h ^ u64::from(b)))
}

/// A sub-stream of `seed` for a named purpose (so that, say, a pilot's noise and the world's
/// dispersion never share draws).
pub(crate) fn stream(seed: u64, purpose: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(mix64(seed ^ mix64(purpose)))
}

/// Every stream purpose of the program, in one place, so that no two draw the same numbers.
/// The world's dispersion (terrain, start, engine dispersion), per trial.
pub(crate) const WORLD_STREAM: u64 = 1;
/// The scripted pilots' own draws, per trial (XORed with the pilot's stream below).
pub(crate) const PILOT_STREAM: u64 = 2;
/// The Online condition's naive start model (XORed with the basis size).
pub(crate) const ONLINE_STREAM: u64 = 3;
/// `noisy`'s replacements, `laggy`'s repeats and the human-like pilot's noise and lapses.
pub(crate) const NOISY_STREAM: u64 = 0x4e4f_4953;
pub(crate) const LAGGY_STREAM: u64 = 0x4c41_4759;
pub(crate) const HUMAN_STREAM: u64 = 0x4855_4d41;
/// A population's draw of participant parameters, and a participant's own pilot stream.
pub(crate) const POPULATION_STREAM: u64 = 0x504f_5055;
pub(crate) const PARTICIPANT_STREAM: u64 = 0x5041_5254;
/// `mbsc calibrate`'s replicate study seeds (apart from `mbsc study` and `mbsc power`'s).
pub(crate) const CALIBRATION_STREAM: u64 = 0x4341_4c42;
/// `mbsc compare`'s peer pilots' run seeds.
pub(crate) const PEER_STREAM: u64 = 0x5045_4552;
/// The bootstrap over a lab's pilots (`mbsc calibrate --pilots`): its resamples of the pilots,
/// drawn from a fixed seed so that the same pilots give the same targets.
pub(crate) const PILOT_BOOTSTRAP_STREAM: u64 = 0x424f_4f54;
/// The bootstrap of one pilot's trait fit: its resamples of the pilot's User Only trials.
pub(crate) const PILOT_FIT_STREAM: u64 = 0x5452_4149;
/// The bootstrap of the population fitted to the pilots: its resamples of the pilots' fits,
/// the populations `mbsc power --population` flies.
pub(crate) const POPULATION_DRAW_STREAM: u64 = 0x4452_4157;
/// The study of a population fitted to pilots flown beside them (`calibration.md`).
pub(crate) const BESIDE_STREAM: u64 = 0x4245_5349;
/// A recovery's simulated pilots (`mbsc calibrate --recover`): the seed of each of its studies.
pub(crate) const RECOVERY_STREAM: u64 = 0x5245_434f;
/// `mbsc power --population`'s resamples of the population draws, for the interval of the
/// sample size.
pub(crate) const POWER_DRAW_STREAM: u64 = 0x4e38_3030;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stream_purposes_are_distinct() {
        let mut all = [
            WORLD_STREAM,
            PILOT_STREAM,
            ONLINE_STREAM,
            NOISY_STREAM,
            LAGGY_STREAM,
            HUMAN_STREAM,
            POPULATION_STREAM,
            PARTICIPANT_STREAM,
            CALIBRATION_STREAM,
            PEER_STREAM,
            PILOT_BOOTSTRAP_STREAM,
            PILOT_FIT_STREAM,
            POPULATION_DRAW_STREAM,
            BESIDE_STREAM,
            RECOVERY_STREAM,
            POWER_DRAW_STREAM,
        ];
        all.sort_unstable();
        assert!(all.windows(2).all(|w| w[0] != w[1]));
    }

    #[test]
    fn the_commands_run_seeds_of_one_seed_are_distinct() {
        // For a few `--seed`s: every simulated participant's session of `mbsc study` (and of
        // each replicate study of `power` and `calibrate`), the replicates' study seeds
        // themselves, and `compare`'s peers: no two share a seed.
        for seed in [0, 1, 42, u64::MAX] {
            let mut all = Vec::new();
            let studies: Vec<u64> = std::iter::once(seed)
                .chain((0..20).map(|r| power_replicate_seed(seed, r)))
                .chain((0..20).map(|r| calibration_seed(seed, r)))
                .collect();
            all.extend(&studies);
            for s in &studies {
                all.extend((0..64).map(|q| session_seed(*s, Session::Simulated(q))));
            }
            all.extend(["noisy", "laggy", "human"].map(|p| peer_seed(seed, p)));
            let n = all.len();
            all.sort_unstable();
            all.dedup();
            assert_eq!(all.len(), n, "seed {seed}");
        }
    }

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
