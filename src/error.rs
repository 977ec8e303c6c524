//! The library's error: what went wrong, by kind, each with the one-line message the command
//! line prints before it exits with 2, and the kind the server maps to an HTTP status
//! (`serve::Refusal::from`). Every fallible function of the library returns it; only the
//! command line's edge (`src/cli`) turns it into text. There is no catch-all: each message is
//! given its kind where it is made.

use std::path::{Path, PathBuf};

/// An error of the library's fallible API.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A run folder holds people's sessions: simulation never writes beside a person's data.
    #[error(
        "{} holds people's sessions ({people}); `mbsc {command}` writes simulated participants only into a folder of its own, never beside a person's data: choose a new --out",
        folder.display()
    )]
    PeopleData {
        folder: PathBuf,
        people: String,
        command: &'static str,
    },
    /// A run folder holds entries its command does not write.
    #[error(
        "{} holds {entries} that `mbsc {command}` did not write; it writes only into a new or empty folder or one of its own runs: choose a new --out",
        folder.display()
    )]
    ForeignFolder {
        folder: PathBuf,
        entries: String,
        command: &'static str,
    },
    /// A run folder holds another run: its parameters file differs from this run's.
    #[error(
        "{} holds {what}, and recorded data is never overwritten: resume it with the same ones, or choose a new --out (first difference: {difference})",
        folder.display()
    )]
    OtherRun {
        folder: PathBuf,
        what: String,
        difference: String,
    },
    /// An item of the run is on disk already, and `--resume` was not given.
    #[error(
        "{} already exists; recorded data is never overwritten (finish a stopped {noun} with --resume, or choose a new --out)",
        path.display()
    )]
    Exists { path: PathBuf, noun: &'static str },
    /// `--resume` of a folder its command did not begin.
    #[error(
        "{} has no {parameters}, so `mbsc {command}` did not begin it, and --resume will not add to it",
        folder.display()
    )]
    NotBegun {
        folder: PathBuf,
        parameters: &'static str,
        command: &'static str,
    },
    /// `--wait` gave up: no other shard wrote a result within `--wait-timeout`.
    #[error(
        "gave up waiting after {seconds:.0} s without a new result: {missing} did not appear (its shard stopped, or is slower than --wait-timeout); run that shard again, or {finish}"
    )]
    WaitGaveUp {
        seconds: f64,
        missing: String,
        finish: &'static str,
    },
    /// A file or folder that cannot be read, written, created or removed.
    #[error("cannot {doing} {}: {source}", path.display())]
    Io {
        /// What was being done: `read`, `create`, `write`, `remove`, ...
        doing: &'static str,
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// Text that does not parse: a file (or a named source such as "the study's scene") and,
    /// where the parser knows it, the line and column.
    #[error("{origin}{}: {message}", at.map(|(l, c)| format!(":{l}:{c}")).unwrap_or_default())]
    Parse {
        origin: String,
        at: Option<(usize, usize)>,
        message: String,
    },
    /// A bad configuration: an option, a scene, a study or spec file whose value is out of
    /// its range or contradicts another.
    #[error("{0}")]
    Config(String),
    /// Data refused: a record, an upload or a folder that is not what it claims to be, or
    /// that would overwrite or mix a person's data.
    #[error("{0}")]
    Refused(String),
    /// A run that stopped: a thread pool, a plot, the optimiser or the server's runtime that
    /// could not go on, a session that did not finish, the game ended by a signal.
    #[error("{0}")]
    Stopped(String),
}

impl Error {
    /// `fs::read(path).map_err(Error::io("read", path))`: an I/O error with what was being
    /// done and the path.
    pub fn io(doing: &'static str, path: impl AsRef<Path>) -> impl FnOnce(std::io::Error) -> Error {
        let path = path.as_ref().to_path_buf();
        move |source| Error::Io {
            doing,
            path,
            source,
        }
    }

    /// Text from `origin` that does not parse (no position known).
    pub fn parse(origin: impl std::fmt::Display, message: impl std::fmt::Display) -> Error {
        Error::Parse {
            origin: origin.to_string(),
            at: None,
            message: message.to_string(),
        }
    }

    /// A file (by path) whose contents do not parse: `.map_err(Error::in_file(path))`.
    pub fn in_file<E: std::fmt::Display>(path: impl AsRef<Path>) -> impl FnOnce(E) -> Error {
        let origin = path.as_ref().display().to_string();
        move |e| Error::parse(origin, e)
    }

    /// A bad configuration, option or value.
    pub fn config(message: impl Into<String>) -> Error {
        Error::Config(message.into())
    }

    /// Data refused.
    pub fn refused(message: impl Into<String>) -> Error {
        Error::Refused(message.into())
    }

    /// A run that stopped.
    pub fn stopped(message: impl std::fmt::Display) -> Error {
        Error::Stopped(message.to_string())
    }

    /// The same error with `context` before its message (`"{context}: {message}"`): a parse,
    /// configuration, refusal or stop keeps its kind; any other kind, whose message is made
    /// of its fields, becomes a `Stopped` with the whole message.
    pub fn context(self, context: impl std::fmt::Display) -> Error {
        match self {
            Error::Parse {
                origin,
                at,
                message,
            } => Error::Parse {
                origin: format!("{context}: {origin}"),
                at,
                message,
            },
            Error::Config(m) => Error::Config(format!("{context}: {m}")),
            Error::Refused(m) => Error::Refused(format!("{context}: {m}")),
            Error::Stopped(m) => Error::Stopped(format!("{context}: {m}")),
            other => Error::Stopped(format!("{context}: {other}")),
        }
    }
}

/// The library's result.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// The command line's edge speaks in messages: an error becomes the line it prints.
impl From<Error> for String {
    fn from(e: Error) -> Self {
        e.to_string()
    }
}
