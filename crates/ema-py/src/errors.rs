//! Errors as Python sees them: the message the command line prints, as a
//! `ValueError`, or a `FileNotFoundError` / `OSError` when a file is the
//! cause.

use std::error::Error;

use ema_campaign::single::RequestError;
use ema_io::load::SetupError;
use pyo3::PyErr;
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyValueError};

/// The exception of an error whose message is `message` and whose chain
/// of causes is `cause`.
fn exception(message: String, cause: Option<&(dyn Error + 'static)>) -> PyErr {
    let mut next = cause;
    while let Some(e) = next {
        // A run stopped by Ctrl-C (in this thread's call or another's: an
        // interrupt stops every run of the process).
        if let Some(ema_sim::SimError::Interrupted) = e.downcast_ref::<ema_sim::SimError>() {
            return interrupted();
        }
        next = e.source();
    }
    let mut next = cause;
    while let Some(e) = next {
        if let Some(io) = e.downcast_ref::<std::io::Error>() {
            return if io.kind() == std::io::ErrorKind::NotFound {
                PyFileNotFoundError::new_err(message)
            } else if io.kind() == std::io::ErrorKind::InvalidInput {
                // A path that is no path (an empty `out=`): the argument's
                // error, not the file system's.
                PyValueError::new_err(message)
            } else {
                PyOSError::new_err(message)
            };
        }
        next = e.source();
    }
    PyValueError::new_err(message)
}

/// A run stopped by an interrupt: `KeyboardInterrupt`.
pub fn interrupted() -> PyErr {
    pyo3::exceptions::PyKeyboardInterrupt::new_err(
        "interrupted (Ctrl-C stops every ema run under way in the process)",
    )
}

/// `e` and its causes, as the command line prints them: joined by `: `.
pub fn chain(e: &(dyn Error + 'static)) -> String {
    let mut s = e.to_string();
    let mut next = e.source();
    while let Some(c) = next {
        s.push_str(": ");
        s.push_str(&c.to_string());
        next = c.source();
    }
    s
}

/// An error of one of the libraries, without a flag.
pub fn plain(e: &(dyn Error + 'static)) -> PyErr {
    exception(chain(e), Some(e))
}

/// A bad argument: `ValueError(message)`.
pub fn value(message: impl Into<String>) -> PyErr {
    PyValueError::new_err(message.into())
}

/// A request's error, as the command line prints it: the flag, then why.
/// Where the configuration was a dict (`dict_toml` its TOML text), a
/// parse error names the key instead of a line of that text.
pub fn request(e: RequestError, dict_toml: Option<&str>) -> PyErr {
    let cause: &(dyn Error + 'static) = e.cause.as_ref();
    let message = match (dict_toml, cause.downcast_ref::<SetupError>()) {
        (Some(text), Some(SetupError::Parse { path, cause: toml })) => {
            let key = toml.position.and_then(|(line, _)| key_of_line(text, line));
            let why = match key {
                Some(key) if !toml.message.starts_with("key `") => {
                    format!("key `{key}`: {}", toml.message)
                }
                _ => toml.message.clone(),
            };
            format!("{}: {}: {why}", e.flag, path.display())
        }
        _ => format!("{}: {}", e.flag, chain(cause)),
    };
    exception(message, Some(cause))
}

/// The key that line `line` (from 1) of the TOML text `text` (as
/// `toml::to_string` writes a table: `[a.b]` and `[[a.b]]` headers, `key =
/// value` lines, a key quoted where it must be) sets or opens: `a.b.key`,
/// or `a.b` for a header.
pub fn key_of_line(text: &str, line: usize) -> Option<String> {
    let mut table = String::new();
    for (i, l) in text.lines().enumerate() {
        let l = l.trim();
        let header = l
            .strip_prefix("[[")
            .and_then(|h| h.strip_suffix("]]"))
            .or_else(|| l.strip_prefix('[').and_then(|h| h.strip_suffix(']')));
        if let Some(h) = header {
            table = h.trim().to_string();
            if i + 1 == line {
                return Some(table);
            }
            continue;
        }
        if i + 1 == line {
            let key = leading_key(l)?;
            return Some(if table.is_empty() {
                key
            } else {
                format!("{table}.{key}")
            });
        }
    }
    None
}

/// The key a `key = value` line starts with, as TOML writes it (a quoted
/// key in its quotes, escapes and all).
fn leading_key(l: &str) -> Option<String> {
    if l.starts_with('"') {
        let mut escaped = false;
        for (i, c) in l.char_indices().skip(1) {
            match (escaped, c) {
                (true, _) => escaped = false,
                (false, '\\') => escaped = true,
                (false, '"') => return Some(l[..=i].to_string()),
                _ => {}
            }
        }
        None
    } else if let Some(rest) = l.strip_prefix('\'') {
        rest.split('\'').next().map(|k| format!("'{k}'"))
    } else {
        l.split('=').next().map(|k| k.trim().to_string())
    }
}
