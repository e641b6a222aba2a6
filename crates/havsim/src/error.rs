//! Errors of havsim's jobs: each wraps the stage that failed, with its own clear message.

use thiserror::Error;

/// Why a job failed.
#[derive(Debug, Error)]
pub enum JobError {
    /// A model or glove file is bad.
    #[error(transparent)]
    Model(#[from] havsim_model::ModelError),
    /// A signal file is bad, or a synthetic profile's parameters are.
    #[error(transparent)]
    Signal(#[from] havsim_signal::SignalError),
    /// The simulator refused (e.g. a sample rate below 2.5 kHz).
    #[error(transparent)]
    Sim(#[from] havsim_sim::SimError),
    /// An ISO computation refused its input (e.g. a zero duration).
    #[error(transparent)]
    Iso(#[from] havsim_iso::IsoError),
    /// A scenario file is bad.
    #[error("{file}{}: {message}", line.map(|l| format!(":{l}")).unwrap_or_default())]
    Scenario {
        /// The scenario file.
        file: String,
        /// 1-based line, when known.
        line: Option<usize>,
        /// What is wrong and what to do.
        message: String,
    },
    /// Anything else the user asked for that cannot be done.
    #[error("{0}")]
    Invalid(String),
    /// Writing a result failed.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
}

impl JobError {
    /// The reader option that fixes a signal error, for the front end to name as its flag or
    /// key ([`havsim_signal::SignalError::hint`]); `None` for other errors.
    pub fn hint(&self) -> Option<havsim_signal::Hint> {
        match self {
            JobError::Signal(e) => e.hint(),
            _ => None,
        }
    }
}
