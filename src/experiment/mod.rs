//! The experiment layer: what every command that flies many sessions into one folder shares
//! (`mbsc study`, `compare`, `power`, `calibrate`), defined once.
//!
//! - [`command_folder`]: a command's run folder of one kind, opened by claiming its parameters file (every
//!   shard and resume of a run agree on it, whatever the timing), the work of this shard that
//!   is not done yet, results written whole, and summaries any shard may publish.
//! - [`shard`]: `--shard I/M`, parsed and checked once.
//! - [`pool`]: the worker pool.
//! - [`wait`]: `--wait` for other shards, which says what it waits for and gives up in time.
//! - [`participant_folder`]: a participant's folder, every path of it named once
//!   ([`ParticipantFolder`]), and the names a page's uploads may use.
//! - [`participant_record`]: `participant.ron`, the one record of a participant that the
//!   study runner and the game write, and the completeness check and the report read.
//! - [`web_record`]: what a participant's visit to the study's web page adds to that record.
//!
//! It sits below the study and the game's recording (which use it) and above bookkeeping.

mod claim;
pub(crate) mod command_folder;
pub mod participant_folder;
pub(crate) mod participant_record;
pub(crate) mod pool;
pub(crate) mod shard;
pub(crate) mod wait;
pub mod web_record;

pub(crate) use command_folder::{RunFolder, RunTarget};
pub use participant_folder::ParticipantFolder;
pub(crate) use participant_record::{ParticipantKind, ParticipantRecord};
pub(crate) use pool::parallel;
pub(crate) use shard::Shard;
pub(crate) use wait::Wait;
