//! A third monitor, written here as a test-only module and registered in
//! one place (the lane type `ThreeMonitors`), appears everywhere the
//! toolkit shows a monitor: its `[monitor.dem]` section is read and
//! checked, `ema simulate`'s files carry its columns and its first flag,
//! and the log replay of `ema monitor` writes its columns. Nothing outside
//! this file knows it (docs/how-to-add-a-monitor.md walks through it).

use std::path::Path;

use ema_io::load::{configuration_json, parse_config_for};
use ema_io::monitor_log;
use ema_io::output::{self, Format, RunDescription, Summary};
use ema_monitor::{
    Fdl, FdlState, Float, IlmPtm, Input, LaneParams, MAX_SIGNALS, MonInputs, Monitor,
    MonitorOutput, OlmPtm, ParamError, ParamInfo, Signal,
};
use ema_sim::{Fault, FaultSchedule, Fidelity, simulate};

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
        // Forty exceedances: the flag rises (and latches) whatever `lat`.
        for _ in 0..=self.fdl.lat() {
            self.fdl.update(state, F::NAN);
        }
    }
}

/// The one registration: the project's lane plus the new monitor.
type ThreeMonitors = (OlmPtm<f64>, IlmPtm<f64>, Dem<f64>);

fn config(text: &str) -> ema_sim::SimConfig<ThreeMonitors> {
    parse_config_for::<ThreeMonitors>(text, Path::new("c.toml"), Fidelity::Averaged, 0)
        .expect("a valid configuration")
}

#[test]
fn its_section_is_read_and_checked() {
    let cfg = config("[monitor.dem]\nu_th = 0.3\n[monitor.olm]\nu_th = 0.005\n");
    assert_eq!(cfg.monitor.param("dem", "u_th"), Some(0.3));
    assert_eq!(cfg.monitor.param("olm", "u_th"), Some(0.005));
    let err = |text: &str| {
        parse_config_for::<ThreeMonitors>(text, Path::new("c.toml"), Fidelity::Averaged, 0)
            .unwrap_err()
            .to_string()
    };
    let e = err("[monitor.dem]\nu_th = 2\n");
    assert!(
        e.contains("monitor.dem.u_th") && e.contains("below 1"),
        "{e}"
    );
    let e = err("[monitor.dem]\nlat = 3\n");
    assert!(e.contains("`lat`") && e.contains("line 2"), "{e}");
    // The project's lane has no such section.
    let e = ema_io::load::parse_config(
        "[monitor.dem]\n",
        Path::new("c.toml"),
        Fidelity::Averaged,
        0,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("`dem`"), "{e}");
    let json = configuration_json(&cfg);
    assert_eq!(json["monitor"]["dem"]["u_th"], 0.3);
}

#[test]
fn its_columns_and_first_flag_are_in_a_run_s_files() {
    let cfg = config("");
    let profile = ema_io::profile::trainer();
    let faults: FaultSchedule = ["jam@1.2".parse::<Fault>().unwrap()].into_iter().collect();
    let duration_s = 2.5;
    let result = simulate(&cfg, &profile, &faults, duration_s, &mut |_| {}).expect("a run");
    let dem = result.record.monitor("dem").expect("its columns");
    assert_eq!(dem.signals[0].0, "error_rad");
    let flag = result.first_flag_s("dem").expect("the jam flagged");
    assert!(flag > 1.2 && flag < 2.5, "{flag}");

    let dir = tempfile::tempdir().unwrap();
    let ts = dir.path().join(Format::Csv.file_name());
    output::write_timeseries(&ts, &result.record, Format::Csv).unwrap();
    let configuration = configuration_json(&cfg);
    let summary = Summary::new(
        &RunDescription {
            case: None,
            profile_name: "trainer",
            profile: &profile,
            duration_s,
            fidelity: cfg.fidelity,
            seed: cfg.seed,
            configuration: &configuration,
            config_toml: None,
            faults: &faults,
        },
        &result,
    );
    let summary_path = dir.path().join(output::SUMMARY_FILE);
    output::write_summary(&summary_path, &summary).unwrap();

    let text = std::fs::read_to_string(&ts).unwrap();
    let header = text.lines().next().unwrap();
    assert!(
        header.contains(",ilm_flag,dem_error_rad,dem_u,dem_count,dem_flag,theta_lever_rad,"),
        "{header}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary_path).unwrap()).unwrap();
    assert_eq!(json["first_flag"]["dem_s"], flag);
    assert!(json["first_flag"]["olm_s"].is_number());

    // The log replay of `ema monitor` on the run's own CSV gives the run's
    // columns of all three monitors.
    let monitors = ema_sim::MonitorSetup::<ThreeMonitors>::default();
    let mut out = Vec::new();
    let log = monitor_log::process(std::fs::File::open(&ts).unwrap(), &ts, &monitors, &mut out)
        .expect("the run's CSV is a monitor log");
    let out = String::from_utf8(out).unwrap();
    assert_eq!(
        out.lines().next().unwrap(),
        "time_s,olm_theta_rad,olm_u,olm_count,olm_flag,ilm_theta_rad,ilm_u,ilm_count,ilm_flag,\
         dem_error_rad,dem_u,dem_count,dem_flag"
    );
    let replayed = log
        .monitor("dem")
        .and_then(|m| m.first_flag)
        .expect("flagged");
    assert_eq!(replayed.time_s, flag);
}
