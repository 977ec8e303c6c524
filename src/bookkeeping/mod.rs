//! Bookkeeping: outcomes, the trial counter and the run's logs.

pub mod files;
pub mod log;
pub mod outcome;
pub mod run_folder;
pub mod trial;
pub mod writer;
