//! `ema.Olm` and `ema.Ilm`: one position-tracking monitor, stepped one
//! sample at a time from Python (a rig loop, a notebook), with the
//! parameters `ema.monitor` and `ema monitor` use.

use ema_campaign::single::RequestError;
use ema_io::load::{self, ConfigSource};
use ema_monitor::{IlmPtm, OlmPtm, Predictor, PtmState, StandardLane};
use ema_sim::{Fidelity, MonitorSetup};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::config;

/// The monitors of `config` (None, a path or a dict) with the `[monitor]`
/// keys `params` set (the PTM's own `u_th` under `[monitor.<name>]`).
pub fn setup(
    config: Option<&Bound<'_, PyAny>>,
    name: &str,
    params: Option<&Bound<'_, PyDict>>,
) -> PyResult<MonitorSetup<StandardLane<f64>>> {
    let c = config::extract(config)?;
    let (cfg, text) =
        load::config_from::<StandardLane<f64>>(c.source.as_ref(), Fidelity::Averaged, 0).map_err(
            |e| crate::errors::request(RequestError::new("--config", e), c.dict_toml.as_deref()),
        )?;
    let Some(params) = params.filter(|p| !p.is_empty()) else {
        return Ok(cfg.monitor);
    };
    // The keyword arguments over the configuration's [monitor] section,
    // checked by the same code as a file's.
    let mut table: toml::Table = match &text {
        Some(t) => toml::from_str(t).map_err(|e| crate::errors::value(format!("--config: {e}")))?,
        None => toml::Table::new(),
    };
    let flag = match name {
        "olm" => "Olm",
        _ => "Ilm",
    };
    for (k, v) in params.iter() {
        if v.is_instance_of::<PyDict>() {
            return Err(crate::errors::value(format!(
                "{flag}: keyword `{k}`: expected a value of the [monitor] section, found a dict \
                 (a monitor's own section goes in config=)"
            )));
        }
    }
    let kw = config::toml_text(params.as_any(), flag, "keyword arguments")?;
    let kw: toml::Table = toml::from_str(&kw)
        .map_err(|e| crate::errors::value(format!("{flag}: keyword arguments: {e}")))?;
    let monitor = table
        .entry("monitor")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    let Some(monitor) = monitor.as_table_mut() else {
        return Err(crate::errors::value("--config: `monitor` is not a table"));
    };
    for (k, v) in kw {
        if k == "u_th" {
            let own = monitor
                .entry(name)
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            if let Some(own) = own.as_table_mut() {
                own.insert(k, v);
            }
        } else {
            monitor.insert(k, v);
        }
    }
    let text = toml::to_string(&table)
        .map_err(|e| crate::errors::value(format!("{flag}: keyword arguments: {e}")))?;
    let source = ConfigSource::Text {
        label: "keyword arguments".into(),
        text: text.clone(),
    };
    let (cfg, _) = load::config_from::<StandardLane<f64>>(Some(&source), Fidelity::Averaged, 0)
        .map_err(|e| crate::errors::request(RequestError::new(flag, e), Some(&text)))?;
    Ok(cfg.monitor)
}

macro_rules! ptm_class {
    ($class:ident, $pyname:literal, $name:literal, $ptm:ty, $index:tt, $doc:literal) => {
        #[doc = $doc]
        #[pyclass(module = "ema", name = $pyname)]
        pub struct $class {
            ptm: $ptm,
            state: PtmState<f64, <$ptm as PtmParts>::State>,
        }

        #[pymethods]
        impl $class {
            #[new]
            #[pyo3(signature = (*, config=None, **params))]
            fn new(
                config: Option<&Bound<'_, PyAny>>,
                params: Option<&Bound<'_, PyDict>>,
            ) -> PyResult<Self> {
                let setup = setup(config, $name, params)?;
                Ok(Self {
                    ptm: setup.monitors().$index,
                    state: PtmState::default(),
                })
            }

            /// One monitor sample (every `t_m` seconds): the demand and
            /// the feedback (rad) and the supply (V). Returns
            /// `(theta_rad, u, count, flag)`: the predicted position, the
            /// residual (NaN at a bad sample), the counter and the latched
            /// flag.
            fn step(&mut self, demand: f64, feedback: f64, supply: f64) -> (f64, f64, u16, bool) {
                let o = self.ptm.step(&mut self.state, demand, feedback, supply);
                (o.theta_rad, o.u, o.count, o.flag)
            }

            /// Back to the state after construction: flag down, counter
            /// zero, prediction uninitialised.
            fn reset(&mut self) {
                self.state = PtmState::default();
            }

            /// The fault-state counter, in `[0, lat]`.
            #[getter]
            fn count(&self) -> u16 {
                self.state.count()
            }

            /// The latched fault flag.
            #[getter]
            fn flag(&self) -> bool {
                self.state.flag()
            }

            /// The bad samples since construction or the last reset.
            #[getter]
            fn bad_samples(&self) -> u32 {
                self.state.bad_samples()
            }

            /// The monitor sample time, s.
            #[getter]
            fn t_m(&self) -> f64 {
                self.ptm.predictor.params().t_m
            }

            /// The threshold on the residual.
            #[getter]
            fn u_th(&self) -> f64 {
                self.ptm.fdl.u_th()
            }

            /// The counter's latching value.
            #[getter]
            fn lat(&self) -> u16 {
                self.ptm.fdl.lat()
            }

            fn __repr__(&self) -> String {
                format!(
                    "ema.{}(u_th={}, lat={}, t_m={}; count={}, flag={})",
                    $pyname,
                    self.u_th(),
                    self.lat(),
                    self.t_m(),
                    self.count(),
                    if self.flag() { "True" } else { "False" }
                )
            }
        }
    };
}

/// The predictor state type of a PTM.
pub trait PtmParts {
    /// The predictor's state.
    type State: Default + Copy + Send;
}

impl<P: Predictor<f64>> PtmParts for ema_monitor::Ptm<f64, P>
where
    P::State: Default + Copy + Send,
{
    type State = P::State;
}

ptm_class!(
    Olm,
    "Olm",
    "olm",
    OlmPtm<f64>,
    0,
    "The open-loop-model PTM (OLM), stepped one sample at a time. Its parameters are Table 1's \
     unless `config=` (a path or a dict) or keyword arguments (`u_th=`, `lat=`, `t_m=`, any key \
     of the `[monitor]` section) set them, checked as a configuration file is."
);
ptm_class!(
    Ilm,
    "Ilm",
    "ilm",
    IlmPtm<f64>,
    1,
    "The in-loop-model PTM (ILM), stepped one sample at a time. Its parameters are Table 1's \
     unless `config=` (a path or a dict) or keyword arguments (`u_th=`, `lat=`, `t_m=`, any key \
     of the `[monitor]` section) set them, checked as a configuration file is."
);
