//! The fault schedule: what goes wrong, and when.
//!
//! Every fault kind is defined once, in the [`fault_kinds!`] table below:
//! its variant, its arguments, its name on the command line and its help
//! line. The `--fault` grammar (`KIND[:ARG[:ARG]]@TIME_S`), its parser
//! ([`FaultKind`]'s and [`Fault`]'s `FromStr`), its writer (`Display`,
//! which the parser reads back), the validation of code-built values
//! ([`FaultKind::validate`]) and the help text ([`FaultKind::help`]) are
//! generated from it. What a fault does is the simulation loop's
//! ([`crate::simulate`]): a new kind also needs its effect there, and the
//! compiler points at the place (the match on [`FaultKind`] is exhaustive).

use core::fmt;
use core::str::FromStr;

use serde::{Deserialize, Serialize};

pub use ema_monitor::Lane;
pub use ema_plant::{Phase, SensorId};

/// An argument's value, written as its [`FaultArg::write`] writes it.
struct Arg<A: FaultArg>(A::Value);

impl<A: FaultArg> fmt::Display for Arg<A> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        A::write(&self.0, f)
    }
}

/// One kind of argument of a fault specification: how it is named in the
/// grammar, parsed, written and checked.
trait FaultArg {
    /// The value it gives.
    type Value: Copy;
    /// Its name in the grammar (`PHASE`).
    const METAVAR: &'static str;
    /// The value of `text`, or what was expected instead.
    fn parse(text: &str) -> Result<Self::Value, String>;
    /// `value` as [`FaultArg::parse`] reads it back.
    fn write(value: &Self::Value, f: &mut fmt::Formatter<'_>) -> fmt::Result;
    /// `value` in a message: as [`FaultArg::write`] but for a number, which
    /// is written as [`ema_num::Num`] writes it (`1e-300`, not 300 digits).
    fn write_message(value: &Self::Value, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        Self::write(value, f)
    }
    /// Why a value built in code is refused, if it is.
    fn check(value: &Self::Value) -> Result<(), String>;
    /// Whether it names what failed (a phase, a sensor, a lane) rather
    /// than how much: an isolation names a fault by these alone
    /// ([`FaultKind::identity`]).
    const IDENTITY: bool = false;
}

/// `a`, `b` or `c`.
struct PhaseArg;

impl FaultArg for PhaseArg {
    type Value = Phase;
    const METAVAR: &'static str = "PHASE";
    const IDENTITY: bool = true;
    fn parse(text: &str) -> Result<Phase, String> {
        text.parse()
            .map_err(|_| "phase must be a, b or c".to_string())
    }
    fn write(value: &Phase, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(value.as_str())
    }
    fn check(_: &Phase) -> Result<(), String> {
        Ok(())
    }
}

/// A sensor's name ([`SensorId::ALL`]).
struct SensorArg;

impl FaultArg for SensorArg {
    type Value = SensorId;
    const METAVAR: &'static str = "SENSOR";
    const IDENTITY: bool = true;
    fn parse(text: &str) -> Result<SensorId, String> {
        text.parse().map_err(|_| {
            format!(
                "unknown sensor `{text}`; expected one of {}",
                SensorId::names()
            )
        })
    }
    fn write(value: &SensorId, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(value.as_str())
    }
    fn check(_: &SensorId) -> Result<(), String> {
        Ok(())
    }
}

/// `con` or `mon`.
struct LaneArg;

impl FaultArg for LaneArg {
    type Value = Lane;
    const METAVAR: &'static str = "LANE";
    const IDENTITY: bool = true;
    fn parse(text: &str) -> Result<Lane, String> {
        Lane::ALL
            .into_iter()
            .find(|l| l.name() == text)
            .ok_or_else(|| format!("unknown lane `{text}`; expected con or mon"))
    }
    fn write(value: &Lane, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(value.name())
    }
    fn check(_: &Lane) -> Result<(), String> {
        Ok(())
    }
}

/// A lane by its name (`con`, `mon`) in serde's formats (the monitor
/// library, which defines [`Lane`], has no serde).
mod lane_name {
    use super::Lane;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(lane: &Lane, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(lane.name())
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Lane, D::Error> {
        let name = String::deserialize(d)?;
        Lane::ALL
            .into_iter()
            .find(|l| l.name() == name)
            .ok_or_else(|| serde::de::Error::custom(format!("unknown lane `{name}`")))
    }
}

/// A remaining fraction of a nominal value, in (0, 1].
struct FractionArg;

impl FaultArg for FractionArg {
    type Value = f64;
    const METAVAR: &'static str = "REMAINING";
    fn parse(text: &str) -> Result<f64, String> {
        match text.parse::<f64>() {
            Ok(v) if Self::check(&v).is_ok() => Ok(v),
            _ => Err(format!(
                "the remaining fraction `{text}` must be a number in (0, 1]"
            )),
        }
    }
    fn write(value: &f64, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{value}")
    }
    fn write_message(value: &f64, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", ema_num::Num(*value))
    }
    fn check(value: &f64) -> Result<(), String> {
        if *value > 0.0 && *value <= 1.0 {
            Ok(())
        } else {
            Err(format!(
                "the remaining fraction must be in (0, 1], found {}",
                ema_num::Num(*value)
            ))
        }
    }
}

/// A finite offset, in the unit of the sensor.
struct BiasArg;

impl FaultArg for BiasArg {
    type Value = f64;
    const METAVAR: &'static str = "BIAS";
    fn parse(text: &str) -> Result<f64, String> {
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(format!(
                "the bias `{text}` must be a finite number (in the sensor's unit)"
            )),
        }
    }
    fn write(value: &f64, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{value}")
    }
    fn write_message(value: &f64, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", ema_num::Num(*value))
    }
    fn check(value: &f64) -> Result<(), String> {
        if value.is_finite() {
            Ok(())
        } else {
            Err(format!(
                "the sensor bias must be finite, found {}",
                ema_num::Num(*value)
            ))
        }
    }
}

/// One fault kind as the grammar shows it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct KindInfo {
    /// Its name (`open_coil`).
    pub name: &'static str,
    /// Its arguments' names, in order (`PHASE`).
    pub args: &'static [&'static str],
    /// What it does, in one line.
    pub help: &'static str,
}

impl KindInfo {
    /// `name[:ARG[:ARG]]`, as the grammar writes it.
    pub fn usage(&self) -> String {
        let mut s = self.name.to_string();
        for a in self.args {
            s.push(':');
            s.push_str(a);
        }
        s
    }
}

/// Generates [`FaultKind`] and everything the grammar needs from one table.
macro_rules! fault_kinds {
    ($(
        $(#[$doc:meta])*
        $variant:ident $({ $( $(#[$fdoc:meta])* $field:ident : $ty:ty as $arg:ty ),+ $(,)? })?
            = $name:literal, $help:literal;
    )+) => {
        /// What goes wrong.
        #[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
        #[serde(tag = "kind", rename_all = "snake_case")]
        pub enum FaultKind {
            $(
                $(#[$doc])*
                $variant $({ $( $(#[$fdoc])* $field: $ty ),+ })?,
            )+
        }

        impl FaultKind {
            /// Every kind, in the grammar's order.
            pub const KINDS: &'static [KindInfo] = &[$(
                KindInfo {
                    name: $name,
                    args: &[$($(<$arg as FaultArg>::METAVAR),+)?],
                    help: $help,
                },
            )+];

            /// The kind's name on the command line (`open_coil`).
            pub fn name(&self) -> &'static str {
                match self {
                    $( FaultKind::$variant { .. } => $name, )+
                }
            }

            /// Refuses a value that the parser would not give (a bias that
            /// is not finite, a remaining fraction outside (0, 1]), for a
            /// kind built in code.
            pub fn validate(&self) -> Result<(), String> {
                match self {
                    $( FaultKind::$variant $({ $($field),+ })? => {
                        $($( <$arg as FaultArg>::check($field)?; )+)?
                        Ok(())
                    } )+
                }
            }

            fn parse_parts(name: &str, args: &[&str]) -> Result<Self, String> {
                match name {
                    $( $name => {
                        let expected: &[&str] = &[$($(<$arg as FaultArg>::METAVAR),+)?];
                        if args.len() != expected.len() {
                            let usage = KindInfo { name: $name, args: expected, help: "" }.usage();
                            return Err(format!(
                                "`{}` takes {} argument{}: expected {usage}@TIME_S",
                                $name,
                                expected.len(),
                                if expected.len() == 1 { "" } else { "s" }
                            ));
                        }
                        #[allow(unused_mut, unused_variables)]
                        let mut args = args.iter();
                        Ok(FaultKind::$variant $({ $(
                            $field: <$arg as FaultArg>::parse(args.next().copied().unwrap_or(""))?
                        ),+ })?)
                    } )+
                    other => Err(format!(
                        "unknown fault kind `{other}`; expected {}",
                        FaultKind::grammar()
                    )),
                }
            }
        }

        impl fmt::Display for FaultKind {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                match self {
                    $( FaultKind::$variant $({ $($field),+ })? => {
                        f.write_str($name)?;
                        $($(
                            f.write_str(":")?;
                            <$arg as FaultArg>::write($field, f)?;
                        )+)?
                        Ok(())
                    } )+
                }
            }
        }

        impl FaultKind {
            /// The fault without its size, as an isolation names it: the
            /// kind and its phase, sensor or lane (`open_coil:b`,
            /// `sensor_bias:rvdt2`, `supply`, `lane_hang:con`).
            pub fn identity(&self) -> String {
                #[allow(unused_mut)]
                let mut s = String::from(self.name());
                match self {
                    $( FaultKind::$variant $({ $($field),+ })? => {
                        $($(
                            if <$arg as FaultArg>::IDENTITY {
                                s.push(':');
                                s.push_str(&Arg::<$arg>(*$field).to_string());
                            }
                        )+)?
                    } )+
                }
                s
            }

            /// The kind as `Display` writes it, its numbers as
            /// [`ema_num::Num`] writes them.
            fn fmt_message(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                match self {
                    $( FaultKind::$variant $({ $($field),+ })? => {
                        f.write_str($name)?;
                        $($(
                            f.write_str(":")?;
                            <$arg as FaultArg>::write_message($field, f)?;
                        )+)?
                        Ok(())
                    } )+
                }
            }
        }
    };
}

fault_kinds! {
    /// The coil of a phase is open: it carries no current.
    OpenCoil {
        /// The faulted phase.
        phase: Phase as PhaseArg,
    } = "open_coil", "the coil of PHASE is open: it carries no current";
    /// The coil of a phase is short-circuited at its terminals.
    ShortCoil {
        /// The faulted phase.
        phase: Phase as PhaseArg,
    } = "short_coil", "the coil of PHASE is short-circuited at its terminals";
    /// Stepwise magnet degradation: the flux linkage becomes
    /// `remaining` times its nominal value (0.6 for a 40 % loss).
    Magnet {
        /// Remaining flux fraction, in (0, 1].
        remaining: f64 as FractionArg,
    } = "magnet", "the magnet's flux falls to REMAINING of its nominal value (0.6: a 40 % loss)";
    /// Stepwise supply decrease: the source voltage becomes `remaining`
    /// times its nominal value (0.7 for a 30 % decrease).
    Supply {
        /// Remaining voltage fraction, in (0, 1].
        remaining: f64 as FractionArg,
    } = "supply", "the supply falls to REMAINING of its nominal voltage (0.7: a 30 % decrease)";
    /// Mechanical jam: the output lever is held where it is.
    Jam = "jam", "the output lever jams where it is";
    /// A constant bias added to a sensor's reading, in the sensor's unit.
    SensorBias {
        /// The faulted sensor.
        sensor: SensorId as SensorArg,
        /// Bias, in the sensor's unit.
        bias: f64 as BiasArg,
    } = "sensor_bias", "SENSOR reads BIAS (its own unit) more than it should";
    /// The sensor's reading freezes at its value at the injection time.
    SensorStuck {
        /// The faulted sensor.
        sensor: SensorId as SensorArg,
    } = "sensor_stuck", "SENSOR's reading freezes";
    /// The sensor's signal is lost: it reads zero.
    SensorOpen {
        /// The faulted sensor.
        sensor: SensorId as SensorArg,
    } = "sensor_open", "SENSOR's signal is lost: it reads zero (an RVDT: one secondary; the resolver: its sine winding)";
    /// The PSU's cooling degrades: the thermal conductance to ambient
    /// becomes `remaining` times its nominal value.
    CoolingLoss {
        /// Remaining conductance fraction, in (0, 1].
        remaining: f64 as FractionArg,
    } = "cooling_loss", "the PSU's cooling falls to REMAINING of its nominal conductance";
    /// A lane's processor hangs: it stops updating its outputs.
    LaneHang {
        /// The hung lane.
        #[serde(with = "lane_name")]
        lane: Lane as LaneArg,
    } = "lane_hang", "LANE (con or mon) stops updating its outputs";
    /// The CON lane's PWM outputs are corrupted: each bridge's two legs
    /// receive each other's gate signals, so it applies `-d` for its duty
    /// `d` (the opposite voltage).
    ConOutputError = "con_output_error", "the CON lane's PWM outputs are corrupted: each bridge applies the opposite voltage";
    /// The cross-lane data link is lost: no frame arrives any more.
    LinkLoss = "link_loss", "the cross-lane data link is lost: no frame arrives any more";
}

impl FaultKind {
    /// The kinds as the grammar lists them: `open_coil:PHASE, ...,
    /// sensor_open:SENSOR`.
    pub fn grammar() -> String {
        format!(
            "KIND[:ARG[:ARG]]@TIME_S, with KIND one of {} (e.g. open_coil:a@10.4)",
            FaultKind::KINDS
                .iter()
                .map(KindInfo::usage)
                .collect::<Vec<_>>()
                .join(", ")
        )
    }

    /// The help text of `--fault`: the grammar, one line per kind, the
    /// phases and the sensors.
    pub fn help() -> String {
        let mut s = String::from(
            "Adds a fault, KIND[:ARG[:ARG]]@TIME_S, TIME_S in s from the start of the run;\n\
             repeatable, added to the --case schedule. KIND is one of:\n",
        );
        let width = FaultKind::KINDS
            .iter()
            .map(|k| k.usage().len())
            .max()
            .unwrap_or(0);
        for k in FaultKind::KINDS {
            s.push_str(&format!("  {:width$}  {}\n", k.usage(), k.help));
        }
        s.push_str(&format!(
            "PHASE is a, b or c; LANE con or mon; SENSOR one of {}",
            SensorId::names()
        ));
        s
    }
}

/// A fault specification that could not be parsed: the spec and what was
/// expected.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{spec}`: {expected}")]
pub struct FaultSpecError {
    /// The specification as given.
    pub spec: String,
    /// What was expected instead.
    pub expected: String,
}

/// `KIND[:ARG[:ARG]]`, blanks around any part ignored (` magnet: 0.6`).
impl FromStr for FaultKind {
    type Err = FaultSpecError;
    fn from_str(spec: &str) -> Result<Self, FaultSpecError> {
        let mut parts = spec.split(':').map(str::trim);
        let name = parts.next().unwrap_or("");
        let args: Vec<&str> = parts.collect();
        FaultKind::parse_parts(name, &args).map_err(|expected| FaultSpecError {
            spec: spec.to_string(),
            expected,
        })
    }
}

/// One fault and its injection time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Fault {
    /// Injection time, s from the start of the run.
    pub time_s: f64,
    /// What goes wrong.
    #[serde(flatten)]
    pub kind: FaultKind,
}

impl Fault {
    /// Refuses an injection time that is not a finite number of seconds
    /// `>= 0`, and a kind that [`FaultKind::validate`] refuses.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.time_s.is_finite() && self.time_s >= 0.0) {
            return Err(format!(
                "fault injection time must be a finite number of seconds >= 0, found {}",
                self.time_s
            ));
        }
        self.kind.validate()
    }
}

/// `KIND[:ARG[:ARG]]@TIME_S`: `open_coil:a@10.4`, `short_coil:b@20.8`,
/// `magnet:0.6@10.4` (remaining flux fraction), `supply:0.7@10.4`
/// (remaining supply fraction), `jam@5`, `sensor_bias:rvdt2:0.01@3` (bias
/// in the sensor's unit), `sensor_stuck:resolver@3`, `sensor_open:cs_a1@3`.
/// The time is in seconds from the start of the run; blanks around any part
/// are ignored (`jam @ 1`).
impl FromStr for Fault {
    type Err = FaultSpecError;
    fn from_str(spec: &str) -> Result<Self, FaultSpecError> {
        let fail = |expected: String| FaultSpecError {
            spec: spec.to_string(),
            expected,
        };
        let Some((what, time)) = spec.rsplit_once('@') else {
            return Err(fail(format!(
                "missing `@TIME_S`; expected {}",
                FaultKind::grammar()
            )));
        };
        if what.contains('@') {
            return Err(fail(format!(
                "one `@TIME_S` per fault (give each time its own --fault); expected {}",
                FaultKind::grammar()
            )));
        }
        let time_s = match time.trim().parse::<f64>() {
            Ok(t) if t.is_finite() && t >= 0.0 => t,
            _ => {
                return Err(fail(format!(
                    "the injection time `{}` must be a finite number of seconds >= 0",
                    time.trim()
                )));
            }
        };
        let kind = what.parse::<FaultKind>().map_err(|e| fail(e.expected))?;
        Ok(Fault { time_s, kind })
    }
}

/// `KIND[:ARG[:ARG]]@TIME_S`, as the parser reads it back.
impl fmt::Display for Fault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}@{}", self.kind, self.time_s)
    }
}

impl Fault {
    /// The fault for a message: as `Display` writes it, but every number
    /// as [`ema_num::Num`] writes it (`jam@1e-300`, not 300 digits).
    /// `Display` keeps the exact form, which the parser reads back.
    pub fn message(&self) -> FaultMessage<'_> {
        FaultMessage(self)
    }
}

/// A fault as a message writes it ([`Fault::message`]).
#[derive(Debug, Clone, Copy)]
pub struct FaultMessage<'a>(&'a Fault);

impl fmt::Display for FaultMessage<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.kind.fmt_message(f)?;
        write!(f, "@{}", ema_num::Num(self.0.time_s))
    }
}

/// The faults of a run, in order of injection time.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct FaultSchedule {
    faults: Vec<Fault>,
}

impl FaultSchedule {
    /// An empty schedule (normal operation).
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a fault, keeping the schedule sorted by time (stable for equal
    /// times, so faults at the same instant apply in the order given).
    pub fn push(&mut self, fault: Fault) {
        let at = self.faults.partition_point(|f| f.time_s <= fault.time_s);
        self.faults.insert(at, fault);
    }

    /// The faults, in order of injection time.
    pub fn faults(&self) -> &[Fault] {
        &self.faults
    }

    /// Injection times, in order, without repeats.
    pub fn injection_times_s(&self) -> Vec<f64> {
        let mut times: Vec<f64> = self.faults.iter().map(|f| f.time_s).collect();
        times.dedup();
        times
    }

    /// Whether the fault at `index` changes nothing: the same fault
    /// (kind and time) comes earlier in the schedule and is not a bias
    /// (repeated biases add up; any other repeat sets what is set).
    pub fn is_repeat(&self, index: usize) -> bool {
        let f = &self.faults[index];
        !matches!(f.kind, FaultKind::SensorBias { .. }) && self.faults[..index].contains(f)
    }

    /// What a user should know of a schedule whose faults overlap, one line
    /// each: a fault given twice (a second `sensor_bias` adds its bias
    /// again; the others change nothing), and an open and a short on the
    /// same coil (the open coil wins: it carries no current, shorted or
    /// not).
    pub fn overlaps(&self) -> Vec<String> {
        let faults = &self.faults;
        let mut lines = Vec::new();
        for (i, f) in faults.iter().enumerate() {
            if faults[..i].contains(f) {
                let effect = if self.is_repeat(i) {
                    "the repeat changes nothing"
                } else {
                    "the biases add up"
                };
                lines.push(format!(
                    "the fault {} is given more than once: {effect}",
                    f.message()
                ));
            }
        }
        for f in faults {
            if let FaultKind::ShortCoil { phase } = f.kind
                && faults
                    .iter()
                    .any(|g| g.kind == FaultKind::OpenCoil { phase })
            {
                lines.push(format!(
                    "{} and an open coil on the same phase: from the open coil's injection the \
                     coil is open (it carries no current, shorted or not)",
                    f.message()
                ));
            }
        }
        lines
    }
}

impl FromIterator<Fault> for FaultSchedule {
    fn from_iter<I: IntoIterator<Item = Fault>>(iter: I) -> Self {
        let mut s = FaultSchedule::new();
        for f in iter {
            s.push(f);
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn f(s: &str) -> Fault {
        s.parse().unwrap()
    }

    fn e(s: &str) -> String {
        s.parse::<Fault>().unwrap_err().to_string()
    }

    #[test]
    fn good_specs() {
        assert_eq!(f(" jam @ 1 "), f("jam@1"));
        assert_eq!(f("magnet: 0.6@10.4"), f("magnet:0.6@10.4"));
        assert_eq!(
            f("open_coil:a@10.4"),
            Fault {
                time_s: 10.4,
                kind: FaultKind::OpenCoil { phase: Phase::A }
            }
        );
        assert_eq!(
            f("short_coil:c@0").kind,
            FaultKind::ShortCoil { phase: Phase::C }
        );
        assert_eq!(
            f("magnet:0.6@10.4").kind,
            FaultKind::Magnet { remaining: 0.6 }
        );
        assert_eq!(f("supply:1@1").kind, FaultKind::Supply { remaining: 1.0 });
        assert_eq!(
            f("jam@2.5"),
            Fault {
                time_s: 2.5,
                kind: FaultKind::Jam
            }
        );
        assert_eq!(
            f("sensor_bias:rvdt2:-0.01@3").kind,
            FaultKind::SensorBias {
                sensor: SensorId::Rvdt2,
                bias: -0.01
            }
        );
        assert_eq!(
            f("sensor_stuck:resolver@3").kind,
            FaultKind::SensorStuck {
                sensor: SensorId::Resolver
            }
        );
        assert_eq!(
            f("sensor_open:cs_a1@3").kind,
            FaultKind::SensorOpen {
                sensor: SensorId::CsA1
            }
        );
    }

    #[test]
    fn bad_specs_say_what_was_expected() {
        assert_eq!(
            e("open_coil:d@10"),
            "`open_coil:d@10`: phase must be a, b or c"
        );
        assert!(e("open_coil:a").contains("missing `@TIME_S`; expected KIND"));
        assert!(
            e("open_coil@10")
                .contains("`open_coil` takes 1 argument: expected open_coil:PHASE@TIME_S")
        );
        assert!(e("jam:1@10").contains("`jam` takes 0 arguments: expected jam@TIME_S"));
        assert!(
            e("magnet:1.5@10").contains("remaining fraction `1.5` must be a number in (0, 1]"),
            "{}",
            e("magnet:1.5@10")
        );
        assert!(e("supply:0@10").contains("remaining fraction `0`"));
        assert!(e("magnet:nan@10").contains("(0, 1]"));
        assert!(e("open_coil:a@-1").contains("injection time `-1` must be a finite number"));
        assert!(e("open_coil:a@soon").contains("injection time `soon`"));
        assert!(e("jam@inf").contains("injection time `inf`"));
        assert!(e("sensor_bias:rvdt2@1").contains("sensor_bias:SENSOR:BIAS@TIME_S"));
        assert!(e("sensor_bias:rvdt2:x@1").contains("the bias `x` must be a finite number"));
        assert!(
            e("sensor_open:rvdt3@1")
                .contains("unknown sensor `rvdt3`; expected one of svs, ts, cs_a1")
        );
        assert!(e("flood@1").contains("unknown fault kind `flood`"));
        assert!(e("@1").contains("unknown fault kind ``"));
        assert!(e("jam@1@2").contains("one `@TIME_S` per fault"));
    }

    #[test]
    fn display_round_trips() {
        let specs = [
            "open_coil:a@10.4",
            "short_coil:b@20.8",
            "magnet:0.6@10.4",
            "supply:0.7@10.4",
            "jam@0.1",
            "sensor_bias:svs:-1.5@3",
            "sensor_stuck:rvdt1@0",
            "sensor_open:vs_c@31.2",
        ];
        for s in specs {
            let fault = f(s);
            assert_eq!(fault.to_string(), s);
            assert_eq!(f(&fault.to_string()), fault);
            assert_eq!(fault.kind.to_string().parse::<FaultKind>(), Ok(fault.kind));
            // Short numbers: a message writes them as they are.
            assert_eq!(fault.message().to_string(), s);
        }
    }

    /// A message writes a fault's numbers in exponent form where the exact
    /// form runs to hundreds of digits; `Display` keeps the exact form.
    #[test]
    fn a_message_writes_long_numbers_short() {
        let fault = f("sensor_bias:rvdt2:1e-300@1e300");
        assert_eq!(
            fault.message().to_string(),
            "sensor_bias:rvdt2:1e-300@1e300"
        );
        assert!(fault.to_string().len() > 600);
        assert_eq!(f(&fault.to_string()), fault);
        assert_eq!(
            f("magnet:1e-7@0.000001").message().to_string(),
            "magnet:1e-7@1e-6"
        );
        let twice: FaultSchedule = [f("jam@1e-300"), f("jam@1e-300")].into_iter().collect();
        assert_eq!(
            twice.overlaps(),
            ["the fault jam@1e-300 is given more than once: the repeat changes nothing"]
        );
    }

    #[test]
    fn the_grammar_and_the_help_list_every_kind() {
        let g = FaultKind::grammar();
        let h = FaultKind::help();
        assert_eq!(FaultKind::KINDS.len(), 12);
        for k in FaultKind::KINDS {
            assert!(g.contains(&k.usage()), "{g}");
            assert!(h.contains(k.help), "{h}");
        }
        assert!(
            g.contains("sensor_bias:SENSOR:BIAS, sensor_stuck:SENSOR"),
            "{g}"
        );
        assert!(h.contains("rvdt2"), "{h}");
    }

    #[test]
    fn code_built_values_are_validated() {
        assert!(FaultKind::Magnet { remaining: 1.5 }.validate().is_err());
        assert!(FaultKind::Supply { remaining: 0.0 }.validate().is_err());
        assert!(
            FaultKind::SensorBias {
                sensor: SensorId::Svs,
                bias: f64::NAN
            }
            .validate()
            .is_err()
        );
        assert!(FaultKind::Jam.validate().is_ok());
        let late = Fault {
            time_s: f64::INFINITY,
            kind: FaultKind::Jam,
        };
        assert!(late.validate().is_err());
    }

    #[test]
    fn overlapping_faults_are_named() {
        let schedule = |specs: &[&str]| specs.iter().map(|s| f(s)).collect::<FaultSchedule>();
        let w = schedule(&["jam@0.5", "jam@0.5", "jam@0.6"]).overlaps();
        assert_eq!(
            w,
            ["the fault jam@0.5 is given more than once: the repeat changes nothing"]
        );
        let s = schedule(&["jam@0.5", "jam@0.5", "jam@0.6"]);
        assert_eq!(
            (0..3).map(|i| s.is_repeat(i)).collect::<Vec<_>>(),
            [false, true, false]
        );
        let s = schedule(&["sensor_bias:rvdt2:0.01@1", "sensor_bias:rvdt2:0.01@1"]);
        let w = s.overlaps();
        assert!(w.len() == 1 && w[0].ends_with("the biases add up"), "{w:?}");
        assert!(!s.is_repeat(1));
        let w = schedule(&["open_coil:a@0.3", "short_coil:a@0.3", "short_coil:b@1"]).overlaps();
        assert!(
            w.len() == 1 && w[0].starts_with("short_coil:a@0.3 and an open coil"),
            "{w:?}"
        );
    }
}
