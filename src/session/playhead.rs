//! `mbsc replay` as plain values: a run folder's recorded trials, and the playhead that pause,
//! step and seek move. The window (`view::replay`) draws what the playhead points at.
use crate::error::{Error, Result};

pub use crate::bookkeeping::run_folder::RecordedTrial;
use crate::bookkeeping::run_folder::read_run_folder;
use std::path::Path;

/// The trials of a run folder that have steps, in trial order, and the reader's notes (a cut
/// last line left out, a trial recovered after a crash: see `bookkeeping::run_folder`). A
/// trial whose steps are not all there is refused, naming it: replay shows only whole trials.
pub fn load_run(dir: &Path) -> Result<(Vec<RecordedTrial>, Vec<String>)> {
    for f in ["trials.csv", "steps.csv"] {
        if !dir.join(f).is_file() {
            return Err(Error::config(format!(
                "{} has no {f}: replay reads a run folder (one `mbsc simulate --out`, a game session, or a participant's intro/, nonlinear/ or linear/)",
                dir.display()
            )));
        }
    }
    let run = read_run_folder(dir)?;
    if let Some(d) = run.damage.first() {
        return Err(Error::config(format!(
            "{d}; the run is cut short or damaged, and replay shows only whole trials"
        )));
    }
    let out: Vec<RecordedTrial> = run
        .trials
        .into_iter()
        .filter(|t| !t.steps.is_empty())
        .collect();
    if out.is_empty() {
        return Err(Error::config(format!(
            "{} holds no recorded trial",
            dir.display()
        )));
    }
    Ok((out, run.notes))
}

/// Which of `trials` has trial number `n` (`None`: the first).
pub fn find_trial(trials: &[RecordedTrial], n: Option<u32>) -> Result<usize> {
    let Some(n) = n else { return Ok(0) };
    trials.iter().position(|t| t.row.trial == n).ok_or_else(|| {
        let (a, b) = (trials[0].row.trial, trials[trials.len() - 1].row.trial);
        Error::config(format!(
            "no trial {n} in this run (it holds trials {a} to {b})"
        ))
    })
}

/// The slowest and fastest replay speeds.
pub const SPEEDS: (f64, f64) = (0.125, 16.0);

/// Where replay is in a trial of `len` ticks: `tick` (fractional: between two recorded ticks),
/// the speed (1 = the pace it was flown at), and whether it is paused.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Playhead {
    pub tick: f64,
    pub len: usize,
    pub speed: f64,
    pub paused: bool,
}

impl Playhead {
    pub fn new(len: usize, speed: f64) -> Self {
        Self {
            tick: 0.0,
            len,
            speed: speed.clamp(SPEEDS.0, SPEEDS.1),
            paused: false,
        }
    }

    fn last(&self) -> f64 {
        self.len.saturating_sub(1) as f64
    }

    /// `seconds` of wall time at `ticks_per_second`; stops (paused) at the trial's last tick.
    pub fn advance(&mut self, seconds: f64, ticks_per_second: f64) {
        if self.paused {
            return;
        }
        self.tick = (self.tick + seconds * ticks_per_second * self.speed).min(self.last());
        if self.tick >= self.last() {
            self.paused = true;
        }
    }

    /// One recorded tick forward or back (pauses).
    pub fn step(&mut self, ticks: i64) {
        self.paused = true;
        self.tick = (self.tick.round() + ticks as f64).clamp(0.0, self.last());
    }

    /// Jump by `ticks` (either way), staying in the trial.
    pub fn seek(&mut self, ticks: f64) {
        self.tick = (self.tick + ticks).clamp(0.0, self.last());
    }

    /// Halve or double the speed.
    pub fn faster(&mut self, up: bool) {
        let f = if up { 2.0 } else { 0.5 };
        self.speed = (self.speed * f).clamp(SPEEDS.0, SPEEDS.1);
    }

    /// The two recorded ticks the playhead is between, and how far along (0..1).
    pub fn between(&self) -> (usize, usize, f64) {
        let t = self.tick.clamp(0.0, self.last());
        let a = t.floor() as usize;
        let b = (a + 1).min(self.len.saturating_sub(1));
        (a, b, t - a as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_playhead_plays_pauses_steps_and_seeks() {
        let mut p = Playhead::new(50, 1.0);
        p.advance(0.5, 10.0);
        assert_eq!(p.tick, 5.0);
        assert_eq!(p.between(), (5, 6, 0.0));
        p.advance(0.05, 10.0);
        let (a, b, f) = p.between();
        assert_eq!((a, b), (5, 6));
        assert!((f - 0.5).abs() < 1e-9);
        p.step(1);
        assert!(p.paused);
        assert_eq!(p.tick, 7.0);
        p.advance(10.0, 10.0);
        assert_eq!(p.tick, 7.0, "paused: nothing moves");
        p.step(-100);
        assert_eq!(p.tick, 0.0);
        p.seek(1000.0);
        assert_eq!(p.tick, 49.0);
        assert_eq!(p.between(), (49, 49, 0.0));
        p.paused = false;
        p.faster(true);
        assert_eq!(p.speed, 2.0);
        for _ in 0..20 {
            p.faster(true);
        }
        assert_eq!(p.speed, SPEEDS.1);
        // Playing to the end stops there.
        let mut p = Playhead::new(10, 1.0);
        p.advance(100.0, 10.0);
        assert_eq!(p.tick, 9.0);
        assert!(p.paused);
    }

    #[test]
    fn a_run_folder_is_read_and_a_missing_trial_is_named() {
        let tmp = tempfile::tempdir().unwrap();
        let e = load_run(tmp.path()).unwrap_err();
        assert!(e.to_string().contains("has no trials.csv"), "{e}");
        crate::bookkeeping::writer::RunWriter::create(&tmp.path().join("r")).unwrap();
        let e = load_run(&tmp.path().join("r")).unwrap_err();
        assert!(e.to_string().contains("no recorded trial"), "{e}");
    }
}
