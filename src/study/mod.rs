//! The study: the protocol as a state machine, simulated participants, and the headless runner
//! that replays the paper's protocol with them (`mbsc study`), and the comparison of allocation rules on them (`mbsc compare`).
//! Both fly their sessions as landers of a batch ([`batch`]).

pub mod batch;
pub(crate) mod compare;
pub mod completeness;
pub mod follower;
pub mod participant;
pub mod protocol;
pub(crate) mod runner;
pub(crate) mod spec;
