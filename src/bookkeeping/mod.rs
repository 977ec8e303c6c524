//! Bookkeeping: outcomes, the trial counter and the run's logs.

pub(crate) mod files;
pub(crate) mod lines;
pub mod log;
pub mod outbox;
pub(crate) mod outcome;
pub mod run_folder;
pub mod trial;
pub mod writer;
