//! Python bindings of `ema`: the extension module `ema._ema`, which the
//! package `ema` re-exports. Each function calls the library code the
//! command line calls (`ema_campaign::single` for `simulate`,
//! `ema_io::monitor_arrays` for `monitor`, `ema_report::paper` for
//! `reproduce`, `ema_report::montecarlo` for `montecarlo`), so both give
//! the same results and the same messages; the GIL is released while
//! they run.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use ema_campaign::cases::Case;
use ema_campaign::single::{self, ProfileSpec, Request, RequestError};
use ema_monitor::StandardLane;
use ema_report::mc_figures::McReportInfo;
use ema_report::mc_plan::{McPlan, McRequest, plan};
use ema_report::montecarlo::{self as mc, McError};
use ema_report::paper;
use ema_sim::Fidelity;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

mod config;
mod errors;
mod ptm;
mod table;

use table::Table;

fn fidelity_of(s: &str) -> PyResult<Fidelity> {
    match s {
        "switching" => Ok(Fidelity::Switching),
        "averaged" => Ok(Fidelity::Averaged),
        _ => Err(errors::value(format!(
            "--fidelity: expected `switching` or `averaged`, found `{s}`"
        ))),
    }
}

fn case_of(s: &str) -> PyResult<Case> {
    Case::ALL
        .into_iter()
        .find(|c| c.as_str() == s)
        .ok_or_else(|| {
            errors::value(format!(
                "--case: expected one of {}, found `{s}`",
                Case::ALL.map(Case::as_str).join(", ")
            ))
        })
}

/// A list of strings, or one string (as one item, or split at commas
/// where `split`).
fn strings(obj: Option<&Bound<'_, PyAny>>, what: &str) -> PyResult<Vec<String>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(Vec::new());
    };
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(vec![s.extract::<String>()?]);
    }
    obj.extract::<Vec<String>>()
        .map_err(|_| errors::value(format!("{what}: expected a string or a list of strings")))
}

/// The run of `ema.simulate`.
#[pyclass(module = "ema", name = "Run", frozen)]
struct Run {
    timeseries: Py<Table>,
    summary_json: String,
    warnings: Vec<String>,
}

#[pymethods]
impl Run {
    /// The time series (the columns of `timeseries.parquet`), an Arrow
    /// table: `pyarrow.table(run.timeseries)`, `polars.DataFrame(run.timeseries)`.
    #[getter]
    fn timeseries(&self, py: Python<'_>) -> Py<Table> {
        self.timeseries.clone_ref(py)
    }

    /// The run's `summary.json`, as a dict (a new one at each call).
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("json")?
            .call_method1("loads", (&self.summary_json,))
    }

    /// What `ema simulate` warns of (also issued as Python warnings).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.warnings.clone()
    }

    fn __repr__(&self) -> String {
        format!("ema.Run({} samples)", self.timeseries.get().num_rows())
    }
}

fn warn(py: Python<'_>, messages: &[String]) -> PyResult<()> {
    let category = py.get_type::<pyo3::exceptions::PyUserWarning>();
    for m in messages {
        let text = std::ffi::CString::new(m.replace('\0', " "))
            .map_err(|e| errors::value(e.to_string()))?;
        PyErr::warn(py, &category, &text, 2)?;
    }
    Ok(())
}

/// Simulates the actuator, as `ema simulate` does with the same arguments.
#[pyfunction]
#[pyo3(signature = (
    case="normal", faults=None, profile=None, duration=None, seed=0,
    fidelity="switching", config=None, dispersed=false, no_fail_safe=false
))]
#[allow(clippy::too_many_arguments)]
fn simulate(
    py: Python<'_>,
    case: &str,
    faults: Option<&Bound<'_, PyAny>>,
    profile: Option<&Bound<'_, PyAny>>,
    duration: Option<f64>,
    seed: u64,
    fidelity: &str,
    config: Option<&Bound<'_, PyAny>>,
    dispersed: bool,
    no_fail_safe: bool,
) -> PyResult<Run> {
    let profile = match profile.filter(|p| !p.is_none()) {
        None => ProfileSpec::Trainer,
        Some(p) => match p.cast::<PyString>() {
            Ok(s) => {
                ProfileSpec::parse(&s.extract::<String>()?).map_err(|e| errors::request(e, None))?
            }
            Err(_) => ProfileSpec::Csv(p.extract::<PathBuf>().map_err(|_| {
                errors::value(
                    "--profile: expected `trainer`, `manoeuvre:SEED` or a path to a CSV file",
                )
            })?),
        },
    };
    let c = config::extract(config)?;
    let request = Request {
        case: case_of(case)?,
        faults: strings(faults, "--fault")?,
        profile,
        duration_s: duration,
        seed,
        fidelity: fidelity_of(fidelity)?,
        config: c.source.clone(),
        dispersed,
        no_fail_safe,
    };
    let dict = c.dict_toml.as_deref();
    let prepared =
        single::prepare::<StandardLane<f64>>(&request).map_err(|e| errors::request(e, dict))?;
    warn(py, &prepared.warnings)?;
    let (result, summary) = py
        .detach(|| single::run(&prepared, &mut |_| {}))
        .map_err(|e| errors::request(e, dict))?;
    let batch = ema_io::output::to_record_batch(&result.record).map_err(|e| errors::plain(&e))?;
    let summary_json = serde_json::to_string(&summary).map_err(|e| errors::plain(&e))?;
    Ok(Run {
        timeseries: Py::new(py, Table::of(batch))?,
        summary_json,
        warnings: prepared.warnings.clone(),
    })
}

/// A one-dimensional float64 array of `obj` (no copy where it is one).
fn float_array<'py>(
    py: Python<'py>,
    obj: &Bound<'py, PyAny>,
    name: &str,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let np = py.import("numpy")?;
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", np.getattr("float64")?)?;
    let a = np
        .call_method("ascontiguousarray", (obj,), Some(&kwargs))
        .map_err(|e| errors::value(format!("`{name}`: not an array of numbers: {e}")))?;
    let a = a
        .cast_into::<PyArray1<f64>>()
        .map_err(|_| errors::value(format!("`{name}`: expected a one-dimensional array")))?;
    Ok(a)
}

/// Runs the PTMs on arrays, as `ema monitor` runs them on a log with these
/// columns; returns its output columns as NumPy arrays, by name.
#[pyfunction]
#[pyo3(signature = (time_s, theta_demand_rad, theta_feedback_rad, supply_voltage_v, config=None))]
fn monitor<'py>(
    py: Python<'py>,
    time_s: &Bound<'py, PyAny>,
    theta_demand_rad: &Bound<'py, PyAny>,
    theta_feedback_rad: &Bound<'py, PyAny>,
    supply_voltage_v: &Bound<'py, PyAny>,
    config: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let setup = ptm::setup(config, "olm", None)?;
    let arrays = [
        float_array(py, time_s, "time_s")?,
        float_array(py, theta_demand_rad, "theta_demand_rad")?,
        float_array(py, theta_feedback_rad, "theta_feedback_rad")?,
        float_array(py, supply_voltage_v, "supply_voltage_v")?,
    ];
    let views = [
        arrays[0].readonly(),
        arrays[1].readonly(),
        arrays[2].readonly(),
        arrays[3].readonly(),
    ];
    let s: Vec<&[f64]> = views
        .iter()
        .map(|v| v.as_slice().map_err(|e| errors::value(e.to_string())))
        .collect::<PyResult<_>>()?;
    let series = py
        .detach(|| ema_io::monitor_arrays::run_detectors(&setup, s[0], s[1], s[2], s[3]))
        .map_err(|e| errors::value(e.to_string()))?;
    let out = PyDict::new(py);
    out.set_item("time_s", PyArray1::from_slice(py, s[0]))?;
    for m in series {
        out.set_item(
            format!("{}_theta_rad", m.name),
            PyArray1::from_vec(py, m.theta_rad),
        )?;
        out.set_item(format!("{}_u", m.name), PyArray1::from_vec(py, m.u))?;
        out.set_item(format!("{}_count", m.name), PyArray1::from_vec(py, m.count))?;
        out.set_item(format!("{}_flag", m.name), PyArray1::from_vec(py, m.flag))?;
    }
    Ok(out)
}

/// The result of `ema.reproduce`: Table 2 (the object is itself that
/// table), the other reading's, the matrix, the files.
#[pyclass(module = "ema", name = "Reproduction", frozen)]
struct Reproduction {
    #[pyo3(get)]
    table2: Py<Table>,
    #[pyo3(get)]
    table2_other: Py<Table>,
    #[pyo3(get)]
    fault_matrix: Py<Table>,
    #[pyo3(get)]
    design_map: Option<Py<Table>>,
    #[pyo3(get)]
    out: PathBuf,
    #[pyo3(get)]
    report: PathBuf,
}

#[pymethods]
impl Reproduction {
    /// Table 2's Arrow C stream: `pyarrow.table(ema.reproduce())`.
    #[pyo3(signature = (requested_schema=None))]
    fn __arrow_c_stream__<'py>(
        &self,
        py: Python<'py>,
        requested_schema: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.table2
            .bind(py)
            .call_method1("__arrow_c_stream__", (requested_schema,))
    }

    fn __repr__(&self) -> String {
        format!("ema.Reproduction(out={:?})", self.out)
    }
}

fn read_table(path: &Path) -> PyResult<Table> {
    let t = if path.extension().is_some_and(|e| e == "parquet") {
        table::parquet_table(path)
    } else {
        table::csv_table(path)
    };
    t.map_err(|e| errors::plain(e.as_ref()))
}

/// Reruns the paper's campaign, as `ema reproduce` does, into `out`.
#[pyfunction]
#[pyo3(signature = (out=PathBuf::from("ema-report"), fidelity="switching", seed=0, config=None, design_map=false))]
fn reproduce(
    py: Python<'_>,
    out: PathBuf,
    fidelity: &str,
    seed: u64,
    config: Option<&Bound<'_, PyAny>>,
    design_map: bool,
) -> PyResult<Reproduction> {
    let c = config::extract(config)?;
    let dict = c.dict_toml.as_deref();
    let command_line = format!(
        "ema.reproduce(out={:?}, fidelity={fidelity:?}, seed={seed}, config={}, design_map={})",
        out.display().to_string(),
        c.source.as_ref().map_or("None".to_string(), |s| format!(
            "{:?}",
            s.path().display().to_string()
        )),
        if design_map { "True" } else { "False" }
    );
    let prepared = paper::prepare(&paper::Request {
        out: out.clone(),
        fidelity: fidelity_of(fidelity)?,
        seed,
        config: c.source.clone(),
        design_map: design_map.then(ema_campaign::family::FamilyGrid::standard),
        command_line,
    })
    .map_err(|e| errors::request(e, dict))?;
    let none = |_: usize, _: f64| {};
    let r = py
        .detach(|| {
            paper::run(
                prepared,
                &paper::Progress {
                    map: &none,
                    matrix: &none,
                    case: &|_, _, _| {},
                },
            )
        })
        .map_err(|e| errors::request(e, dict))?;
    let other = r
        .info
        .variants
        .first()
        .map(|v| ema_report::reproduce::OutLayout::table2_name(Some(v.name)))
        .ok_or_else(|| errors::value("the campaign has no second reading"))?;
    Ok(Reproduction {
        table2: Py::new(py, read_table(&r.outcome.table2_path)?)?,
        table2_other: Py::new(py, read_table(&out.join(other))?)?,
        fault_matrix: Py::new(
            py,
            read_table(&out.join(ema_report::reproduce::FAULT_MATRIX_CSV))?,
        )?,
        design_map: match design_map {
            true => Some(Py::new(
                py,
                read_table(&out.join(ema_report::reproduce::DESIGN_MAP_CSV))?,
            )?),
            false => None,
        },
        report: r.outcome.report_path.clone(),
        out,
    })
}

/// The result of `ema.montecarlo`: the per-run records and the summary.
#[pyclass(module = "ema", name = "MonteCarlo", frozen)]
struct MonteCarlo {
    #[pyo3(get)]
    runs: Py<Table>,
    #[pyo3(get)]
    summary: Py<Table>,
    #[pyo3(get)]
    roc: Py<Table>,
    #[pyo3(get)]
    out: PathBuf,
    #[pyo3(get)]
    ran: u64,
    #[pyo3(get)]
    notes: Vec<String>,
}

#[pymethods]
impl MonteCarlo {
    fn __repr__(&self) -> String {
        format!(
            "ema.MonteCarlo({} runs, {} run now; out={:?})",
            self.runs.get().num_rows(),
            self.ran,
            self.out
        )
    }
}

/// The build of this module (a hash of its file): a campaign's batches and
/// shards must come from one build.
fn build_id(py: Python<'_>) -> String {
    static ID: OnceLock<String> = OnceLock::new();
    ID.get_or_init(|| {
        let file = py
            .import("ema._ema")
            .and_then(|m| m.getattr("__file__"))
            .and_then(|f| f.extract::<PathBuf>())
            .ok();
        let bytes = file.and_then(|f| std::fs::read(f).ok()).unwrap_or_default();
        format!("{:016x}", mc::fnv1a64(&bytes))
    })
    .clone()
}

fn mc_error(e: McError) -> PyErr {
    let flag = match &e {
        McError::Run { .. } => Some("simulation"),
        McError::File(_) => Some("--out"),
        McError::Input(_) => Some("--merge"),
        _ => None,
    };
    match flag {
        Some(flag) => errors::request(RequestError::new(flag, e), None),
        None => errors::plain(&e),
    }
}

fn shard_of(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<(u64, u64)>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    let bad = || errors::value("--shard: expected (K, M) or \"K/M\", such as (3, 10)");
    let (k, m) = match obj.cast::<PyString>() {
        Ok(s) => {
            let s = s.extract::<String>()?;
            let (k, m) = s.split_once('/').ok_or_else(bad)?;
            (
                k.trim().parse::<u64>().map_err(|_| bad())?,
                m.trim().parse::<u64>().map_err(|_| bad())?,
            )
        }
        Err(_) => obj.extract::<(u64, u64)>().map_err(|_| bad())?,
    };
    if m == 0 || k == 0 || k > m {
        return Err(errors::value(format!(
            "--shard: expected 1 <= K <= M, found {k}/{m}"
        )));
    }
    Ok(Some((k, m)))
}

/// Runs a Monte Carlo campaign, as `ema montecarlo` does, into `out`; or
/// merges the output directories of its shards (`merge=`).
#[pyfunction]
#[pyo3(signature = (
    runs=None, seed=None, faults=None, fidelity=None, config=None,
    out=PathBuf::from("ema-montecarlo"), resume=false, shard=None, merge=None
))]
#[allow(clippy::too_many_arguments)]
fn montecarlo(
    py: Python<'_>,
    runs: Option<u64>,
    seed: Option<u64>,
    faults: Option<&Bound<'_, PyAny>>,
    fidelity: Option<&str>,
    config: Option<&Bound<'_, PyAny>>,
    out: PathBuf,
    resume: bool,
    shard: Option<&Bound<'_, PyAny>>,
    merge: Option<Vec<PathBuf>>,
) -> PyResult<MonteCarlo> {
    let shard = shard_of(shard)?;
    let outcome = if let Some(dirs) = merge {
        let given: Vec<&str> = [
            ("runs", runs.is_some()),
            ("seed", seed.is_some()),
            ("faults", faults.is_some_and(|f| !f.is_none())),
            ("fidelity", fidelity.is_some()),
            ("config", config.is_some_and(|c| !c.is_none())),
            ("resume", resume),
            ("shard", shard.is_some()),
        ]
        .into_iter()
        .filter(|(_, g)| *g)
        .map(|(n, _)| n)
        .collect();
        if !given.is_empty() {
            return Err(errors::value(format!(
                "--merge: cannot be used with {}= (a merge takes the shards' campaign)",
                given.join("=, ")
            )));
        }
        if dirs.is_empty() {
            return Err(errors::value("--merge: expected one or more directories"));
        }
        let (campaign, dispersion) = mc::shard_identity(&dirs)
            .map_or_else(|| (String::new(), String::new()), |id| mc::describe(&id));
        let info = McReportInfo {
            version: env!("CARGO_PKG_VERSION").to_string(),
            command_line: format!("ema.montecarlo(merge={dirs:?}, out={out:?})"),
            campaign: format!("{campaign}; merged from {} shards", dirs.len()),
            dispersion,
        };
        py.detach(|| mc::merge(&dirs, &out, &info))
            .map_err(mc_error)?
    } else {
        let faults = match faults.filter(|f| !f.is_none()) {
            None => None,
            Some(f) => Some(strings(Some(f), "--faults")?.join(",")),
        };
        let c = config::extract(config)?;
        let dict = c.dict_toml.as_deref();
        let request = McRequest {
            runs: runs.ok_or_else(|| errors::value("--runs: required (or merge=)"))?,
            seed: seed.unwrap_or(0),
            faults,
            fidelity: fidelity_of(fidelity.unwrap_or("averaged"))?,
            config: c.source.clone(),
            shard,
        };
        let command_line = format!(
            "ema.montecarlo(runs={}, seed={}, faults={:?}, fidelity={:?}, config={}, out={:?}, \
             resume={}, shard={:?})",
            request.runs,
            request.seed,
            request.faults,
            request.fidelity.as_str(),
            request
                .config
                .as_ref()
                .map_or("None".to_string(), |s| format!(
                    "{:?}",
                    s.path().display().to_string()
                )),
            out,
            if resume { "True" } else { "False" },
            shard
        );
        let McPlan {
            campaign,
            identity,
            info,
        } = plan(&request, &build_id(py), command_line).map_err(|e| errors::request(e, dict))?;
        let inputs: Vec<(&str, &Path)> = request
            .config
            .as_ref()
            .and_then(|s| s.file())
            .map(|p| ("--config", p))
            .into_iter()
            .collect();
        py.detach(|| {
            mc::run_montecarlo(
                &campaign,
                &identity,
                &out,
                resume,
                &inputs,
                &info,
                &|_, _| {},
            )
        })
        .map_err(mc_error)?
    };
    Ok(MonteCarlo {
        runs: Py::new(py, read_table(&out.join(mc::RUNS_PARQUET))?)?,
        summary: Py::new(py, read_table(&out.join(mc::SUMMARY_CSV))?)?,
        roc: Py::new(py, read_table(&out.join(mc::ROC_CSV))?)?,
        ran: outcome.ran,
        notes: outcome.notes,
        out,
    })
}

/// The extension module.
#[pymodule]
fn _ema(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(monitor, m)?)?;
    m.add_function(wrap_pyfunction!(reproduce, m)?)?;
    m.add_function(wrap_pyfunction!(montecarlo, m)?)?;
    m.add_class::<Table>()?;
    m.add_class::<Run>()?;
    m.add_class::<Reproduction>()?;
    m.add_class::<MonteCarlo>()?;
    m.add_class::<ptm::Olm>()?;
    m.add_class::<ptm::Ilm>()?;
    Ok(())
}
