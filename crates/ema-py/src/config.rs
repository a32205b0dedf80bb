//! `config=`: a path to a TOML file, or a dict shaped like one.

use std::path::PathBuf;

use ema_io::load::ConfigSource;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// What a dict configuration is called in messages.
pub const DICT_LABEL: &str = "config dict";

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

/// `config=`: `None`, a path (`str` or `os.PathLike`) or a dict.
pub fn extract(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Config> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(Config::none());
    };
    if let Ok(dict) = obj.cast::<PyDict>() {
        let table = table_of(dict, "")?;
        let text = toml::to_string(&table).map_err(|e| {
            crate::errors::value(format!("--config: {DICT_LABEL}: not a TOML table: {e}"))
        })?;
        return Ok(Config {
            source: Some(ConfigSource::Text {
                label: PathBuf::from(DICT_LABEL),
                text: text.clone(),
            }),
            dict_toml: Some(text),
        });
    }
    match obj.extract::<PathBuf>() {
        Ok(path) => Ok(Config {
            source: Some(ConfigSource::File(path)),
            dict_toml: None,
        }),
        Err(_) => Err(crate::errors::value(format!(
            "--config: expected a path to a TOML file or a dict shaped like one, found {}",
            type_name(obj)
        ))),
    }
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map_or_else(|_| "?".to_string(), |n| format!("a `{n}`"))
}

fn table_of(dict: &Bound<'_, PyDict>, at: &str) -> PyResult<toml::Table> {
    let mut table = toml::Table::new();
    for (k, v) in dict.iter() {
        let Ok(key) = k.extract::<String>() else {
            return Err(crate::errors::value(format!(
                "--config: {DICT_LABEL}: a key{} is {}, not a string",
                if at.is_empty() {
                    String::new()
                } else {
                    format!(" of `{at}`")
                },
                type_name(&k)
            )));
        };
        let path = if at.is_empty() {
            key.clone()
        } else {
            format!("{at}.{key}")
        };
        table.insert(key, value_of(&v, &path)?);
    }
    Ok(table)
}

fn value_of(v: &Bound<'_, PyAny>, path: &str) -> PyResult<toml::Value> {
    // bool before int: a Python bool is an int.
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return match v.extract::<i64>() {
            Ok(i) => Ok(toml::Value::Integer(i)),
            Err(_) => Err(crate::errors::value(format!(
                "--config: {DICT_LABEL}: key `{path}`: the integer does not fit in 64 bits"
            ))),
        };
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        return Ok(toml::Value::Table(table_of(d, path)?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items = v
            .try_iter()?
            .enumerate()
            .map(|(i, x)| value_of(&x?, &format!("{path}[{i}]")))
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(toml::Value::Array(items));
    }
    // A NumPy scalar and the like: a float if it is one.
    if let Ok(x) = v.extract::<f64>() {
        return Ok(toml::Value::Float(x));
    }
    Err(crate::errors::value(format!(
        "--config: {DICT_LABEL}: key `{path}`: {} is not a TOML value (a bool, int, float, str, \
         list or dict)",
        type_name(v)
    )))
}
