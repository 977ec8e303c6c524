//! The study: the protocol as a state machine, simulated participants, and the headless runner
//! that replays the paper's protocol with them (`mbsc study`: [`runner`], its spec and its run
//! folder's kind), whose sessions fly as landers of a batch ([`batch`]). `compare`, `power` and
//! `calibrate` fly their studies with it.

pub mod batch;
pub mod completeness;
pub mod follower;
pub(crate) mod intro;
pub mod participant;
pub mod protocol;
pub(crate) mod runner;
pub(crate) mod spec;
