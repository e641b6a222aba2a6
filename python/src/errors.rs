//! havsim's errors as Python exceptions, with the messages the CLI prints.
//!
//! `HavsimError` (a `ValueError`) is the base; `SignalError` and `ModelError` say which stage
//! refused. The hint that the CLI turns into a flag name becomes the Python argument to change:
//! the exception's `hint` attribute and a note shown under the traceback.

use havsim::{Hint, JobError};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

pyo3::create_exception!(
    havsim,
    HavsimError,
    PyValueError,
    "An error from havsim: bad input or settings. The message is the CLI's; `hint` names the argument to change (or is None)."
);
pyo3::create_exception!(
    havsim,
    SignalError,
    HavsimError,
    "The signal was refused: sample rate, units, non-finite values, shape, too short."
);
pyo3::create_exception!(
    havsim,
    ModelError,
    HavsimError,
    "A model or glove file, a glove name or a site was refused."
);

/// The Python argument a hint names, as the CLI's `output::flag_for` names a flag.
fn argument_for(hint: Hint) -> Option<&'static str> {
    use havsim::signal::Hint as Reader;
    Some(match hint {
        Hint::Settle => "settle=",
        Hint::Glove => "gloves= (glove= for simulate)",
        Hint::Tool => "the tools: (name, a_hv in m/s², hours)",
        Hint::SweepStart | Hint::SweepEnd | Hint::SweepPoints => "freqs=",
        Hint::Reader(Reader::Units) => "units=",
        Hint::Reader(Reader::SampleRate) => "fs=",
        Hint::Reader(Reader::AxisFactor) => "axis_factor=",
        _ => return None,
    })
}

/// The message of `e` and its causes, as the CLI's `main` joins them (causes already quoted
/// are left out).
fn chain_text(e: &(dyn std::error::Error + 'static)) -> String {
    let mut msg = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        let t = c.to_string();
        if !msg.contains(&t) {
            msg = format!("{msg}: {t}");
        }
        cause = c.source();
    }
    msg
}

/// A job's error as the exception of its stage, with its hint.
pub fn job_error(e: JobError) -> PyErr {
    let msg = chain_text(&e);
    let err = match &e {
        JobError::Signal(_) | JobError::NothingToEvaluate { .. } | JobError::TooShort { .. } => {
            SignalError::new_err(msg)
        }
        JobError::Model(_) => ModelError::new_err(msg),
        _ => HavsimError::new_err(msg),
    };
    with_hint(err, e.hint())
}

/// Any error the library's stages return, through [`JobError`] (which wraps them all).
pub fn job_err(e: impl Into<JobError>) -> PyErr {
    job_error(e.into())
}

/// Sets `hint` on the exception and, where Python has `add_note` (3.11+), shows it.
fn with_hint(err: PyErr, hint: Option<Hint>) -> PyErr {
    let arg = hint.and_then(argument_for);
    Python::attach(|py| {
        let v = err.value(py);
        // an attribute that cannot be set only loses the hint, never the error
        let _ = v.setattr("hint", arg);
        if let Some(a) = arg
            && v.hasattr("add_note").unwrap_or(false)
        {
            let _ = v.call_method1("add_note", (format!("hint: {a}"),));
        }
    });
    err
}
