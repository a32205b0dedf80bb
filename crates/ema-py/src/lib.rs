//! Python bindings of `ema`: the extension module `ema._ema`, which the
//! package `ema` re-exports. Each function calls the library code the
//! command line calls (`ema_campaign::single` for `simulate`,
//! `ema_io::monitor_arrays` for `monitor`, `ema_report::paper` for
//! `reproduce`, `ema_report::montecarlo` for `montecarlo`), so both give
//! the same results and the same messages; the GIL is released while
//! the simulations and campaigns run (not while the monitors read NumPy's
//! memory).

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use ema_campaign::cases::Case;
use ema_campaign::single::{self, ProfileSpec, Request, RequestError};
use ema_monitor::StandardLane;
use ema_report::mc_figures::McReportInfo;
use ema_report::mc_plan::{McPlan, McRequest, parse_shard, plan};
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

/// `repr(obj)`, for a message.
fn repr_of(obj: &Bound<'_, PyAny>) -> String {
    obj.repr()
        .map_or_else(|_| "?".to_string(), |r| r.to_string())
}

/// A whole number from 0 to 2^64 - 1, for the flag `flag` (a seed, a
/// count): a `ValueError` naming the flag otherwise.
fn whole(obj: &Bound<'_, PyAny>, flag: &str) -> PyResult<u64> {
    let found = || repr_of(obj);
    if obj.is_instance_of::<pyo3::types::PyBool>() {
        return Err(errors::value(format!(
            "{flag}: expected a whole number, found {}",
            found()
        )));
    }
    obj.extract::<u64>().map_err(|_| {
        errors::value(format!(
            "{flag}: expected a whole number from 0 to {}, found {}",
            u64::MAX,
            found()
        ))
    })
}

/// [`whole`] of an optional argument.
fn whole_or(obj: Option<&Bound<'_, PyAny>>, flag: &str, default: u64) -> PyResult<u64> {
    match obj.filter(|o| !o.is_none()) {
        Some(o) => whole(o, flag),
        None => Ok(default),
    }
}

/// `duration=`: a number of seconds (not a bool), or None for the
/// profile's length; its range is the request's to check.
fn duration_of(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<f64>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    let found = || repr_of(obj);
    if obj.is_instance_of::<pyo3::types::PyBool>() {
        return Err(errors::value(format!(
            "--duration: expected a number of seconds, found {}",
            found()
        )));
    }
    obj.extract::<f64>().map(Some).map_err(|_| {
        errors::value(format!(
            "--duration: expected a number of seconds, found {}",
            found()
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

/// Runs `f` without the GIL, on a thread of its own, while the calling
/// thread watches for Ctrl-C: Python runs its signal handlers on this
/// thread (the main thread), and an exception one raises (the
/// `KeyboardInterrupt`) asks the runs under way to stop
/// ([`ema_sim::interrupt`]); it is raised once they have. Nothing is
/// committed by a stopped run, and a campaign's finished batches stay
/// resumable.
fn interruptible<T: Send>(py: Python<'_>, f: impl FnOnce() -> T + Send) -> PyResult<T> {
    let (value, raised) = py.detach(|| {
        std::thread::scope(|s| {
            let (tx, rx) = std::sync::mpsc::channel();
            let worker = s.spawn(move || {
                let _ = tx.send(());
                f()
            });
            // The first message says the worker started; the channel closes
            // when it ends.
            let _ = rx.recv();
            let mut raised = None;
            let wait = std::time::Duration::from_millis(20);
            while let Err(std::sync::mpsc::RecvTimeoutError::Timeout) = rx.recv_timeout(wait) {
                if raised.is_none()
                    && let Err(e) = Python::attach(|py| py.check_signals())
                {
                    ema_sim::interrupt::request();
                    raised = Some(e);
                }
            }
            (worker.join(), raised)
        })
    });
    if let Some(e) = raised {
        return Err(e);
    }
    match value {
        Ok(v) => Ok(v),
        Err(panic) => std::panic::resume_unwind(panic),
    }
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

    /// Pickled as its table, summary and warnings.
    #[allow(clippy::type_complexity)]
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, (Py<Table>, String, Vec<String>))> {
        let from = py.import("ema._ema")?.getattr("_run_from_parts")?;
        Ok((
            from,
            (
                self.timeseries.clone_ref(py),
                self.summary_json.clone(),
                self.warnings.clone(),
            ),
        ))
    }
}

/// A run of its parts (what `Run.__reduce__` gives).
#[pyfunction]
fn _run_from_parts(timeseries: Py<Table>, summary_json: String, warnings: Vec<String>) -> Run {
    Run {
        timeseries,
        summary_json,
        warnings,
    }
}

fn warn(py: Python<'_>, messages: &[String]) -> PyResult<()> {
    let category = py.get_type::<pyo3::exceptions::PyUserWarning>();
    for m in messages {
        let text = std::ffi::CString::new(m.replace('\0', " "))
            .map_err(|e| errors::value(e.to_string()))?;
        // Level 1: the Python frame that called the function.
        PyErr::warn(py, &category, &text, 1)?;
    }
    Ok(())
}

/// Simulates the actuator, as `ema simulate` does with the same arguments.
#[pyfunction]
#[pyo3(signature = (
    case="normal", faults=None, profile=None, duration=None, seed=None,
    fidelity="switching", config=None, dispersed=false, no_fail_safe=false
))]
#[pyo3(
    text_signature = "(case='normal', faults=None, profile=None, duration=None, seed=0, \
    fidelity='switching', config=None, dispersed=False, no_fail_safe=False)"
)]
#[allow(clippy::too_many_arguments)]
fn simulate(
    py: Python<'_>,
    case: &str,
    faults: Option<&Bound<'_, PyAny>>,
    profile: Option<&Bound<'_, PyAny>>,
    duration: Option<&Bound<'_, PyAny>>,
    seed: Option<&Bound<'_, PyAny>>,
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
        duration_s: duration_of(duration)?,
        seed: whole_or(seed, "--seed", 0)?,
        fidelity: fidelity_of(fidelity)?,
        config: c.source.clone(),
        dispersed,
        no_fail_safe,
    };
    let dict = c.dict_toml.as_deref();
    let prepared =
        single::prepare::<StandardLane<f64>>(&request).map_err(|e| errors::request(e, dict))?;
    warn(py, &prepared.warnings)?;
    let (result, summary) = interruptible(py, || single::run(&prepared, &mut |_| {}))?
        .map_err(|e| errors::request(e, dict))?;
    let batch = ema_io::output::to_record_batch(&result.record).map_err(|e| errors::plain(&e))?;
    let summary_json = serde_json::to_string(&summary).map_err(|e| errors::plain(&e))?;
    Ok(Run {
        timeseries: Py::new(py, Table::of(batch))?,
        summary_json,
        warnings: prepared.warnings.clone(),
    })
}

/// NumPy's refusal of an input `name` as a `ValueError` that names it; an
/// exception that is not about the value (`KeyboardInterrupt`,
/// `MemoryError`) as it is.
fn not_numbers(py: Python<'_>, e: PyErr, name: &str) -> PyErr {
    if e.is_instance_of::<pyo3::exceptions::PyValueError>(py)
        || e.is_instance_of::<pyo3::exceptions::PyTypeError>(py)
    {
        errors::value(format!("`{name}`: not an array of numbers: {e}"))
    } else {
        e
    }
}

/// A one-dimensional float64 array of `obj` (no copy where it is one): an
/// array of real numbers, whose masked samples (a NumPy masked array) are
/// NaN, bad samples; complex numbers, dates, text and objects that are not
/// numbers are refused.
fn float_array<'py>(
    py: Python<'py>,
    obj: &Bound<'py, PyAny>,
    name: &str,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let np = py.import("numpy")?;
    if obj.is_none() {
        return Err(errors::value(format!(
            "`{name}`: expected an array, found None"
        )));
    }
    let float64 = np.getattr("float64")?;
    let mut a = np
        .call_method1("asanyarray", (obj,))
        .map_err(|e| not_numbers(py, e, name))?;
    let kind: String = a.getattr("dtype")?.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "f" | "i" | "u") {
        let dtype = a.getattr("dtype")?.str()?.to_string();
        return Err(errors::value(format!(
            "`{name}`: expected real numbers (a float or integer array), found dtype {dtype}"
        )));
    }
    if a.is_instance(&np.getattr("ma")?.getattr("MaskedArray")?)? {
        a = a
            .call_method("astype", (&float64,), None)
            .map_err(|e| not_numbers(py, e, name))?
            .call_method1("filled", (f64::NAN,))?;
    }
    let ndim: usize = a.getattr("ndim")?.extract()?;
    if ndim != 1 {
        return Err(errors::value(format!(
            "`{name}`: expected a one-dimensional array, found {ndim} dimensions"
        )));
    }
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", &float64)?;
    let a = np
        .call_method("ascontiguousarray", (a,), Some(&kwargs))
        .map_err(|e| not_numbers(py, e, name))?;
    a.cast_into::<PyArray1<f64>>()
        .map_err(|_| errors::value(format!("`{name}`: expected a one-dimensional array")))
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
    // The outputs in NumPy's memory (which asks the kernel for huge pages
    // for large arrays: an hour of samples is 34 MB of outputs, whose
    // page faults cost more than the monitors on 4 kB pages).
    let n = s[0].len();
    let names = ema_io::monitor_arrays::detector_names(&setup);
    let theta = [
        PyArray1::<f64>::zeros(py, n, false),
        PyArray1::<f64>::zeros(py, n, false),
    ];
    let u = [
        PyArray1::<f64>::zeros(py, n, false),
        PyArray1::<f64>::zeros(py, n, false),
    ];
    let count = [
        PyArray1::<u16>::zeros(py, n, false),
        PyArray1::<u16>::zeros(py, n, false),
    ];
    let flag = [
        PyArray1::<bool>::zeros(py, n, false),
        PyArray1::<bool>::zeros(py, n, false),
    ];
    {
        let mut w_theta = [theta[0].readwrite(), theta[1].readwrite()];
        let mut w_u = [u[0].readwrite(), u[1].readwrite()];
        let mut w_count = [count[0].readwrite(), count[1].readwrite()];
        let mut w_flag = [flag[0].readwrite(), flag[1].readwrite()];
        let slice = |e: numpy::AsSliceError| errors::value(e.to_string());
        let [t0, t1] = &mut w_theta;
        let [u0, u1] = &mut w_u;
        let [c0, c1] = &mut w_count;
        let [f0, f1] = &mut w_flag;
        let olm = ema_io::monitor_arrays::PtmOut {
            theta_rad: t0.as_slice_mut().map_err(slice)?,
            u: u0.as_slice_mut().map_err(slice)?,
            count: c0.as_slice_mut().map_err(slice)?,
            flag: f0.as_slice_mut().map_err(slice)?,
        };
        let ilm = ema_io::monitor_arrays::PtmOut {
            theta_rad: t1.as_slice_mut().map_err(slice)?,
            u: u1.as_slice_mut().map_err(slice)?,
            count: c1.as_slice_mut().map_err(slice)?,
            flag: f1.as_slice_mut().map_err(slice)?,
        };
        // With the GIL held: the inputs are NumPy's memory, which another
        // Python thread could write while they are read (a few ms for an
        // hour of samples; the two PTMs run on two threads of their own).
        ema_io::monitor_arrays::run_detectors_into(&setup, s[0], s[1], s[2], s[3], olm, ilm)
            .map_err(|e| errors::value(e.to_string()))?;
    }
    // What `ema monitor` warns of.
    let bad = u[0]
        .readonly()
        .as_slice()
        .map_or(0, |u| u.iter().filter(|x| x.is_nan()).count());
    if n == 0 {
        warn(py, &["ema.monitor: the arrays hold no samples".to_string()])?;
    } else if bad > 0 {
        warn(
            py,
            &[format!(
                "ema.monitor: {bad} of {n} samples are bad (a value that is not finite, or a \
                 supply at or below supply_min_v = {} V); each counts as an exceedance",
                setup.lane().predictor.supply_min_v
            )],
        )?;
    }
    let out = PyDict::new(py);
    // A copy (NumPy's, in its memory), not the caller's array.
    out.set_item("time_s", arrays[0].call_method0("copy")?)?;
    for (k, name) in names.iter().enumerate() {
        out.set_item(format!("{name}_theta_rad"), &theta[k])?;
        out.set_item(format!("{name}_u"), &u[k])?;
        out.set_item(format!("{name}_count"), &count[k])?;
        out.set_item(format!("{name}_flag"), &flag[k])?;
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

    /// Pickled as its tables and paths.
    #[allow(clippy::type_complexity)]
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(
        Bound<'py, PyAny>,
        (
            Py<Table>,
            Py<Table>,
            Py<Table>,
            Option<Py<Table>>,
            PathBuf,
            PathBuf,
        ),
    )> {
        Ok((
            py.import("ema._ema")?.getattr("_reproduction_from_parts")?,
            (
                self.table2.clone_ref(py),
                self.table2_other.clone_ref(py),
                self.fault_matrix.clone_ref(py),
                self.design_map.as_ref().map(|t| t.clone_ref(py)),
                self.out.clone(),
                self.report.clone(),
            ),
        ))
    }
}

/// A campaign's result of its parts (what `Reproduction.__reduce__`
/// gives).
#[pyfunction]
fn _reproduction_from_parts(
    table2: Py<Table>,
    table2_other: Py<Table>,
    fault_matrix: Py<Table>,
    design_map: Option<Py<Table>>,
    out: PathBuf,
    report: PathBuf,
) -> Reproduction {
    Reproduction {
        table2,
        table2_other,
        fault_matrix,
        design_map,
        out,
        report,
    }
}

/// The types of the columns of the project's CSV tables that are not
/// floats (the others are, or flags, or text: [`table::csv_table`]), so
/// that a table's schema does not depend on its values.
fn kinds_of(file: &str) -> table::Kinds<'static> {
    use arrow_schema::DataType::{Boolean, Int64, Utf8};
    match file {
        "summary.csv" => &[
            ("class", Utf8),
            ("monitor", Utf8),
            ("runs", Int64),
            ("flagged", Int64),
        ],
        "roc.csv" => &[("monitor", Utf8), ("class", Utf8)],
        "fault_matrix.csv" => &[
            ("fault", Utf8),
            ("ptm_detected", Boolean),
            ("isolated_as", Utf8),
            ("final_mode", Utf8),
            ("correct", Boolean),
        ],
        "design_map.csv" => &[("criteria_met", Int64)],
        _ => &[("case", Utf8), ("monitor", Utf8), ("detected", Boolean)],
    }
}

fn read_table(path: &Path) -> PyResult<Table> {
    let t = if path.extension().is_some_and(|e| e == "parquet") {
        table::parquet_table(path)
    } else {
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        table::csv_table(path, kinds_of(name))
    };
    t.map_err(|e| errors::plain(e.as_ref()))
}

/// Reruns the paper's campaign, as `ema reproduce` does, into `out`.
#[pyfunction]
#[pyo3(signature = (out=PathBuf::from("ema-report"), fidelity="switching", seed=None, config=None, design_map=false))]
#[pyo3(
    text_signature = "(out='ema-report', fidelity='switching', seed=0, config=None, design_map=False)"
)]
fn reproduce(
    py: Python<'_>,
    out: PathBuf,
    fidelity: &str,
    seed: Option<&Bound<'_, PyAny>>,
    config: Option<&Bound<'_, PyAny>>,
    design_map: bool,
) -> PyResult<Reproduction> {
    let seed = whole_or(seed, "--seed", 0)?;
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
    let r = interruptible(py, || {
        paper::run(
            prepared,
            &paper::Progress {
                map: &none,
                matrix: &none,
                case: &|_, _, _| {},
            },
        )
    })?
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
    missed: usize,
    #[pyo3(get)]
    notes: Vec<String>,
}

#[pymethods]
impl MonteCarlo {
    fn __repr__(&self) -> String {
        let n = self.runs.get().num_rows();
        format!(
            "ema.MonteCarlo({n} run{}, {} run now, {} missed their expectation; out={:?})",
            if n == 1 { "" } else { "s" },
            self.ran,
            self.missed,
            self.out
        )
    }

    /// Pickled as its tables and counts.
    #[allow(clippy::type_complexity)]
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(
        Bound<'py, PyAny>,
        (
            Py<Table>,
            Py<Table>,
            Py<Table>,
            PathBuf,
            u64,
            usize,
            Vec<String>,
        ),
    )> {
        Ok((
            py.import("ema._ema")?.getattr("_montecarlo_from_parts")?,
            (
                self.runs.clone_ref(py),
                self.summary.clone_ref(py),
                self.roc.clone_ref(py),
                self.out.clone(),
                self.ran,
                self.missed,
                self.notes.clone(),
            ),
        ))
    }
}

/// A campaign's result of its parts (what `MonteCarlo.__reduce__` gives).
#[pyfunction]
fn _montecarlo_from_parts(
    runs: Py<Table>,
    summary: Py<Table>,
    roc: Py<Table>,
    out: PathBuf,
    ran: u64,
    missed: usize,
    notes: Vec<String>,
) -> MonteCarlo {
    MonteCarlo {
        runs,
        summary,
        roc,
        out,
        ran,
        missed,
        notes,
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
    if let McError::Run {
        cause: ema_sim::SimError::Interrupted,
        ..
    } = &e
    {
        return errors::interrupted();
    }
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
    // The bounds (1 <= K <= M <= the most shards) are the plan's to check,
    // as for the command line.
    match obj.cast::<PyString>() {
        Ok(s) => parse_shard(&s.extract::<String>()?)
            .map(Some)
            .map_err(|e| errors::value(format!("--shard: {e}"))),
        Err(_) => {
            // A pair: a tuple or a list of two.
            let km: Vec<Bound<'_, PyAny>> = obj.extract().map_err(|_| bad())?;
            let [k, m] = km.as_slice() else {
                return Err(bad());
            };
            Ok(Some((whole(k, "--shard")?, whole(m, "--shard")?)))
        }
    }
}

/// The directories of `merge=`: a list of paths (not one string).
fn dirs_of(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Vec<PathBuf>>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    if obj.is_instance_of::<PyString>() || obj.hasattr("__fspath__")? {
        return Err(errors::value(
            "--merge: expected a list of directories, found one path (merge=[dir, ...])",
        ));
    }
    obj.extract::<Vec<PathBuf>>()
        .map(Some)
        .map_err(|_| errors::value("--merge: expected a list of directories"))
}

/// Runs a Monte Carlo campaign, as `ema montecarlo` does, into `out`; or
/// merges the output directories of its shards (`merge=`).
#[pyfunction]
#[pyo3(signature = (
    runs=None, seed=None, faults=None, fidelity=None, config=None,
    out=PathBuf::from("ema-montecarlo"), resume=false, shard=None, merge=None
))]
#[pyo3(
    text_signature = "(runs=None, seed=0, faults=None, fidelity='averaged', config=None, \
    out='ema-montecarlo', resume=False, shard=None, merge=None)"
)]
#[allow(clippy::too_many_arguments)]
fn montecarlo(
    py: Python<'_>,
    runs: Option<&Bound<'_, PyAny>>,
    seed: Option<&Bound<'_, PyAny>>,
    faults: Option<&Bound<'_, PyAny>>,
    fidelity: Option<&str>,
    config: Option<&Bound<'_, PyAny>>,
    out: PathBuf,
    resume: bool,
    shard: Option<&Bound<'_, PyAny>>,
    merge: Option<&Bound<'_, PyAny>>,
) -> PyResult<MonteCarlo> {
    let shard = shard_of(shard)?;
    let runs = runs.filter(|r| !r.is_none());
    let seed = seed.filter(|s| !s.is_none());
    let outcome = if let Some(dirs) = dirs_of(merge)? {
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
        interruptible(py, || mc::merge(&dirs, &out, &info))?.map_err(mc_error)?
    } else {
        let faults = match faults.filter(|f| !f.is_none()) {
            None => None,
            Some(f) => {
                let kinds = strings(Some(f), "--faults")?;
                // An empty list: no fault kind, normal operation only.
                Some(if kinds.is_empty() {
                    "none".to_string()
                } else {
                    kinds.join(",")
                })
            }
        };
        let c = config::extract(config)?;
        let dict = c.dict_toml.as_deref();
        let request = McRequest {
            runs: whole(
                runs.ok_or_else(|| errors::value("--runs: required (or merge=)"))?,
                "--runs",
            )?,
            seed: whole_or(seed, "--seed", 0)?,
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
        interruptible(py, || {
            mc::run_montecarlo(
                &campaign,
                &identity,
                &out,
                resume,
                &inputs,
                &info,
                &|_, _| {},
            )
        })?
        .map_err(mc_error)?
    };
    Ok(MonteCarlo {
        runs: Py::new(py, read_table(&out.join(mc::RUNS_PARQUET))?)?,
        summary: Py::new(py, read_table(&out.join(mc::SUMMARY_CSV))?)?,
        roc: Py::new(py, read_table(&out.join(mc::ROC_CSV))?)?,
        ran: outcome.ran,
        missed: outcome.records.iter().filter(|r| !r.met).count(),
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
    m.add_function(wrap_pyfunction!(table::_table_from_ipc, m)?)?;
    m.add_function(wrap_pyfunction!(_run_from_parts, m)?)?;
    m.add_function(wrap_pyfunction!(_reproduction_from_parts, m)?)?;
    m.add_function(wrap_pyfunction!(_montecarlo_from_parts, m)?)?;
    m.add_class::<Table>()?;
    m.add_class::<Run>()?;
    m.add_class::<Reproduction>()?;
    m.add_class::<MonteCarlo>()?;
    m.add_class::<ptm::Olm>()?;
    m.add_class::<ptm::Ilm>()?;
    Ok(())
}
