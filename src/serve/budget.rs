//! How much one participant may upload: the protocol's own counts, times the study file's
//! margin (`limits`). Past the bound the server refuses the upload (trials: 422; bytes: 413)
//! and the status page names the participant: a page that loops, or a client that is not the
//! page, cannot fill the disk.

use super::study::UploadLimits;
use crate::config::ProtocolConfig;

/// The shortest trial the bound counts on in training (which ends on time, not on a count):
/// a lander released at the scene's start height takes longer than this to reach the ground.
pub const MIN_TRIAL_SECONDS: f64 = 1.0;
/// The longest line of `steps.csv` a tick writes (its 23 numbers at their longest, measured
/// rows are about a third of it).
pub const STEP_LINE_BYTES: u64 = 400;
/// The longest line of `trials.csv` or `started.csv` (measured rows are about a third of it).
pub const TRIAL_LINE_BYTES: u64 = 1024;
/// The files a participant writes once (`participant.ron` and three models) are at most this
/// each (a 25-observable model is about 60 kB).
pub const FILE_BYTES: u64 = 256 * 1024;
/// The files a participant may write once (`experiment::participant_folder::FILES`) and the models each
/// session's restart may write again.
const FILES: u64 = 8;

/// One participant's bound.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Budget {
    /// Trials started (every attempt, counted or not).
    pub trials: u64,
    /// Bytes written into the participant's folder.
    pub bytes: u64,
}

impl Budget {
    /// The bound for a protocol flown at `ticks_per_second`: the introduction and both
    /// variants' sessions once, training at its longest of short trials, `flight_minutes` of
    /// ticks, all times `margin`.
    pub fn of(p: &ProtocolConfig, ticks_per_second: f64, l: &UploadLimits) -> Self {
        let training = (p.training_minutes * 60.0 / MIN_TRIAL_SECONDS).ceil() as u64;
        let session = u64::from(p.trials_per_condition) * p.conditions.len() as u64
            + u64::from(p.online_trials);
        let once = training + u64::from(p.data_collection_trials) + 2 * session;
        let trials = (l.margin * once as f64).ceil() as u64;
        let ticks = (l.flight_minutes * 60.0 * ticks_per_second).ceil() as u64;
        let bytes = (l.margin
            * (ticks * STEP_LINE_BYTES + once * 2 * TRIAL_LINE_BYTES + FILES * FILE_BYTES) as f64)
            .ceil() as u64;
        Self { trials, bytes }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bound_grows_with_the_protocol_and_the_margin() {
        let p = ProtocolConfig::default();
        let l = UploadLimits::default();
        let b = Budget::of(&p, 50.0, &l);
        // 15 minutes of 1 s trials, 10 recorded, two sessions of 4 x 10 + 15: 1,020, times 3.
        assert_eq!(b.trials, 3 * (900 + 10 + 2 * 55));
        let twice = Budget::of(
            &p,
            50.0,
            &UploadLimits {
                margin: 6.0,
                ..l.clone()
            },
        );
        assert_eq!(twice.trials, 2 * b.trials);
        assert!(twice.bytes > b.bytes);
        // An hour at 50 Hz of the longest lines, times 3: about 0.2 GB at the most.
        assert!(
            b.bytes > 3 * 180_000 * STEP_LINE_BYTES && b.bytes < 300_000_000,
            "{}",
            b.bytes
        );
    }
}
