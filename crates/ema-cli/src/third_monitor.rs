//! A third monitor, written here as a test-only module and registered in
//! one place (the lane type `ThreeMonitors`), appears everywhere the
//! toolkit shows a monitor: `ema simulate` run with that lane reads and
//! checks its `[monitor.dem]` section and writes its columns, its first
//! flag and its parameters; `ema monitor` run with it needs its input
//! columns and writes its columns. Nothing outside this file knows it
//! (docs/how-to-add-a-monitor.md walks through it).

use clap::Parser;
use ema_monitor::{
    Fdl, FdlState, Float, IlmPtm, Input, LaneParams, MAX_SIGNALS, MonInputs, Monitor,
    MonitorOutput, OlmPtm, ParamError, ParamInfo, Signal,
};

use crate::{Cli, Command};

/// The demand-error monitor: the distance between the demand and the
/// feedback, normalised by the end stroke, against a wide threshold with
/// the FDL's persistence counter. A toy: it flags any large, lasting
/// tracking error, a jam among them.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Dem<F> {
    theta_sat: F,
    fdl: Fdl<F>,
}

/// Its own parameter, `[monitor.dem] u_th`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct DemParams<F> {
    u_th: F,
}

impl<F: Float> Monitor<F> for Dem<F> {
    type State = FdlState;
    type Params = DemParams<F>;

    const NAME: &'static str = "dem";
    const LABEL: &'static str = "DEM";
    const SIGNALS: &'static [Signal] = &[Signal {
        suffix: "error_rad",
        doc: "demand minus feedback, rad",
    }];
    const INPUTS: &'static [Input] = &[Input::Demand, Input::Feedback];
    const PARAMS: &'static [ParamInfo] = &[ParamInfo {
        key: "u_th",
        unit: "-",
        doc: "normalised tracking-error threshold",
    }];
    const LANE_KEYS: &'static [&'static str] = &["theta_sat", "lat"];

    fn default_params() -> DemParams<F> {
        DemParams {
            u_th: F::from_f64(0.2),
        }
    }

    fn param(p: &DemParams<F>, key: &str) -> Option<F> {
        (key == "u_th").then_some(p.u_th)
    }

    fn set_param(p: &mut DemParams<F>, key: &str, value: F) -> bool {
        if key == "u_th" {
            p.u_th = value;
        }
        key == "u_th"
    }

    fn new(lane: &LaneParams<F>, p: &DemParams<F>) -> Result<Self, ParamError> {
        Ok(Dem {
            theta_sat: lane.predictor.theta_sat,
            fdl: Fdl::new(p.u_th, lane.lat)?,
        })
    }

    fn step(&self, state: &mut FdlState, x: &MonInputs<F>) -> MonitorOutput<F> {
        let error = x.theta_demand_rad - x.theta_feedback_rad;
        // A non-finite error stays NaN: the FDL counts it.
        let u = error.abs() / self.theta_sat;
        self.fdl.update(state, u);
        let mut signals = [F::ZERO; MAX_SIGNALS];
        signals[0] = error;
        MonitorOutput {
            signals,
            u,
            count: state.count(),
            flag: state.flag(),
        }
    }

    fn sample_is_valid(&self, x: &MonInputs<F>) -> bool {
        x.theta_demand_rad.is_finite() && x.theta_feedback_rad.is_finite()
    }

    fn u_th(&self) -> F {
        self.fdl.u_th()
    }

    fn lat(&self) -> u16 {
        self.fdl.lat()
    }

    fn flag(state: &FdlState) -> bool {
        state.flag()
    }

    fn latch(&self, state: &mut FdlState) {
        *state = FdlState::latched(self.fdl.lat());
    }
}

/// The one registration: the project's lane plus the new monitor.
type ThreeMonitors = (OlmPtm<f64>, IlmPtm<f64>, Dem<f64>);

/// `ema ARGS...` with the lane `ThreeMonitors`.
fn ema(args: &[&str]) -> anyhow::Result<()> {
    let cli = Cli::try_parse_from(std::iter::once("ema").chain(args.iter().copied()))
        .expect("the arguments parse");
    match cli.command {
        Command::Simulate(a) => crate::simulate::run_with::<ThreeMonitors>(a),
        Command::Monitor(a) => crate::monitor::run_with::<ThreeMonitors>(a),
        Command::Reproduce(_) | Command::Faults(_) | Command::Montecarlo(_) | Command::Tune(_) => {
            unreachable!("not with a lane of its own")
        }
    }
}

fn json(path: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).expect("the file")).expect("JSON")
}

#[test]
fn ema_simulate_writes_its_columns_first_flag_and_section() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("c.toml");
    std::fs::write(&config, "[monitor.dem]\nu_th = 0.15\n").unwrap();
    let out = dir.path().join("run");
    let (c, o) = (config.to_str().unwrap(), out.to_str().unwrap());
    ema(&[
        "simulate",
        "--fault",
        "jam@1.2",
        "--duration",
        "2.5",
        "--fidelity",
        "averaged",
        "--format",
        "csv",
        "--config",
        c,
        "--out",
        o,
    ])
    .expect("ema simulate runs");
    let text = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let header = text.lines().next().unwrap();
    assert!(
        header.contains(
            ",ilm_flag,dem_error_rad,dem_u,dem_count,dem_flag,mode,isolation,theta_lever_rad,"
        ),
        "{header}"
    );
    let summary = json(&out.join("summary.json"));
    let flag = summary["first_flag"]["dem_s"]
        .as_f64()
        .expect("the jam flagged");
    assert!(flag > 1.2 && flag < 2.5, "{flag}");
    assert!(summary["first_flag"]["olm_s"].is_number());
    assert_eq!(summary["configuration"]["monitor"]["dem"]["u_th"], 0.15);

    // `ema monitor` on the run's own CSV: all three monitors' columns, and
    // the same first flag.
    let log = dir.path().join("monitored.csv");
    let t = out.join("timeseries.csv");
    ema(&[
        "monitor",
        "--input",
        t.to_str().unwrap(),
        "--config",
        c,
        "--output",
        log.to_str().unwrap(),
    ])
    .expect("ema monitor runs");
    let text = std::fs::read_to_string(&log).unwrap();
    assert_eq!(
        text.lines().next().unwrap(),
        "time_s,olm_theta_rad,olm_u,olm_count,olm_flag,ilm_theta_rad,ilm_u,ilm_count,ilm_flag,\
         dem_error_rad,dem_u,dem_count,dem_flag"
    );
    let first = text
        .lines()
        .skip(1)
        .find(|l| l.ends_with(",1"))
        .and_then(|l| l.split(',').next())
        .and_then(|t| t.parse::<f64>().ok());
    assert_eq!(first, Some(flag));
}

#[test]
fn its_section_is_checked_like_any_other() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("c.toml");
    let out = dir.path().join("run");
    let run = |text: &str| {
        std::fs::write(&config, text).unwrap();
        ema(&[
            "simulate",
            "--duration",
            "0.1",
            "--config",
            config.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .map_err(|e| format!("{e:#}"))
    };
    let e = run("[monitor.dem]\nu_th = 2\n").unwrap_err();
    assert!(
        e.contains("monitor.dem.u_th") && e.contains("below 1"),
        "{e}"
    );
    let e = run("[monitor.dem]\nlat = 3\n").unwrap_err();
    assert!(e.contains("`lat`") && e.contains("line 2"), "{e}");
    // The project's lane has no such section.
    let e = ema_io::load::parse_config(
        "[monitor.dem]\n",
        std::path::Path::new("c.toml"),
        ema_sim::Fidelity::Averaged,
        0,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("`dem`"), "{e}");
}
