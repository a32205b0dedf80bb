//! `config=`: a path to a TOML file, or a dict (any mapping) shaped like
//! one.

use std::path::PathBuf;

use ema_io::load::ConfigSource;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyMapping, PyString, PyTuple};

/// What a dict configuration is called in messages.
pub const DICT_LABEL: &str = "config dict";

/// The deepest nesting of tables and lists a dict may have (a configuration
/// file has three levels: `[monitor.olm] u_th`).
pub const MAX_DEPTH: usize = 8;

/// A configuration given by a caller, with the TOML text of a dict (for
/// its error messages).
pub struct Config {
    /// The source.
    pub source: Option<ConfigSource>,
    /// The TOML text, when the configuration was a dict.
    pub dict_toml: Option<String>,
}

impl Config {
    /// No configuration: the reference actuator.
    pub fn none() -> Self {
        Self {
            source: None,
            dict_toml: None,
        }
    }
}

/// `config=`: `None`, a path (`str` or `os.PathLike`) or a mapping.
pub fn extract(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Config> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(Config::none());
    };
    if obj.is_instance_of::<PyDict>() || obj.cast::<PyMapping>().is_ok() {
        let text = toml_text(obj, "--config", DICT_LABEL)?;
        return Ok(Config {
            source: Some(ConfigSource::Text {
                label: PathBuf::from(DICT_LABEL),
                text: text.clone(),
            }),
            dict_toml: Some(text),
        });
    }
    if obj.is_instance_of::<PyString>() || obj.hasattr("__fspath__")? {
        return match obj.extract::<PathBuf>() {
            Ok(path) => Ok(Config {
                source: Some(ConfigSource::File(path)),
                dict_toml: None,
            }),
            Err(e) => Err(crate::errors::value(format!("--config: not a path: {e}"))),
        };
    }
    Err(crate::errors::value(format!(
        "--config: expected a path to a TOML file or a dict shaped like one, found {}",
        type_name(obj)
    )))
}

/// The TOML text of the mapping `obj` (named `label` in errors of the
/// argument `flag`).
pub fn toml_text(obj: &Bound<'_, PyAny>, flag: &str, label: &str) -> PyResult<String> {
    let table = table_of(obj, &Where { flag, label }, "", 0)?;
    toml::to_string(&table)
        .map_err(|e| crate::errors::value(format!("{flag}: {label}: not a TOML table: {e}")))
}

struct Where<'a> {
    flag: &'a str,
    label: &'a str,
}

impl Where<'_> {
    fn error(&self, path: &str, why: impl std::fmt::Display) -> PyErr {
        if path.is_empty() {
            crate::errors::value(format!("{}: {}: {why}", self.flag, self.label))
        } else {
            crate::errors::value(format!(
                "{}: {}: key `{}`: {why}",
                self.flag,
                self.label,
                short(path)
            ))
        }
    }
}

/// A key path cut to its first components, for a message.
fn short(path: &str) -> String {
    const MAX: usize = 120;
    if path.len() <= MAX {
        return path.to_string();
    }
    let mut end = MAX;
    while !path.is_char_boundary(end) {
        end -= 1;
    }
    format!("{}...", &path[..end])
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map_or_else(|_| "?".to_string(), |n| format!("a `{n}`"))
}

fn table_of(
    obj: &Bound<'_, PyAny>,
    at: &Where<'_>,
    path: &str,
    depth: usize,
) -> PyResult<toml::Table> {
    if depth >= MAX_DEPTH {
        return Err(at.error(
            path,
            format!("nested deeper than {MAX_DEPTH} levels (a configuration has 3)"),
        ));
    }
    // A snapshot of the items: a value that changes the dict as it is read
    // cannot break the iteration.
    let items: Vec<(Bound<'_, PyAny>, Bound<'_, PyAny>)> = match obj.cast::<PyDict>() {
        Ok(d) => d.items().extract()?,
        Err(_) => obj
            .cast::<PyMapping>()
            .map_err(|_| at.error(path, format!("expected a dict, found {}", type_name(obj))))?
            .items()?
            .extract()?,
    };
    let mut table = toml::Table::new();
    for (k, v) in items {
        let Ok(key) = k.extract::<String>() else {
            return Err(at.error(
                path,
                format!("a key is {}, not a string of UTF-8 text", type_name(&k)),
            ));
        };
        let here = if path.is_empty() {
            key.clone()
        } else {
            format!("{path}.{key}")
        };
        table.insert(key, value_of(&v, at, &here, depth + 1)?);
    }
    Ok(table)
}

fn value_of(
    v: &Bound<'_, PyAny>,
    at: &Where<'_>,
    path: &str,
    depth: usize,
) -> PyResult<toml::Value> {
    // bool before int (a Python bool is an int), NumPy's bool too.
    if v.is_instance_of::<PyBool>()
        || v.get_type()
            .name()
            .is_ok_and(|n| n == "bool" || n == "bool_")
    {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    // An int, or anything that is one (`__index__`: NumPy's integers).
    if v.is_instance_of::<PyInt>() || v.hasattr("__index__")? {
        if let Ok(i) = v.extract::<i64>() {
            return Ok(toml::Value::Integer(i));
        }
        // An int beyond TOML's (signed 64-bit) integers; an object whose
        // `__index__` refuses (a NumPy array) falls through.
        if v.is_instance_of::<PyInt>() || v.call_method0("__index__").is_ok() {
            return Err(at.error(
                path,
                "the integer is beyond TOML's integers (signed 64-bit)",
            ));
        }
    }
    if v.is_instance_of::<PyString>() {
        return match v.extract::<String>() {
            Ok(s) => Ok(toml::Value::String(s)),
            Err(_) => Err(at.error(path, "the string is not UTF-8 text")),
        };
    }
    if v.is_instance_of::<PyDict>() || v.cast::<PyMapping>().is_ok() {
        return Ok(toml::Value::Table(table_of(v, at, path, depth)?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        if depth >= MAX_DEPTH {
            return Err(at.error(
                path,
                format!("nested deeper than {MAX_DEPTH} levels (a configuration has 3)"),
            ));
        }
        let items: Vec<Bound<'_, PyAny>> = v.extract()?;
        let items = items
            .iter()
            .enumerate()
            .map(|(i, x)| value_of(x, at, &format!("{path}[{i}]"), depth + 1))
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(toml::Value::Array(items));
    }
    // A NumPy float and the like.
    if v.hasattr("__float__")? {
        return match v.extract::<f64>() {
            Ok(x) => Ok(toml::Value::Float(x)),
            Err(e) => Err(at.error(path, format!("not a number: {e}"))),
        };
    }
    Err(at.error(
        path,
        format!(
            "{} is not a TOML value (a bool, int, float, str, list or dict)",
            type_name(v)
        ),
    ))
}
