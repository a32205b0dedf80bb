//! The monitors on a recorded log: read a monitor log CSV, run the lane's
//! monitors (the OLM and the ILM) on every row, write one output row per
//! input row.
//!
//! Input: a header row holding at least `time_s` and the columns of the
//! inputs the lane's monitors read ([`input_columns`]: for the project's
//! lane, [`INPUT_COLUMNS`]), in any order (other columns are ignored), then
//! one row per monitor sample.
//! The spacing of `time_s` must be the monitor sample time `t_m` within 1 %
//! and time must increase. The literal samples `NaN`, `inf` and `-inf` are
//! accepted and handled as the monitor library handles them (an exceedance;
//! the prediction runs on through it on the last valid demand and supply).
//!
//! Output: `time_s` and each monitor's columns ([`output_header`]: for
//! the project's lane, [`OUTPUT_HEADER`]): flags as 0/1, counters as
//! integers, floats exactly as `{}` writes them (Rust's shortest round-trip
//! form), so each reads back to the same `f64`.
//!
//! The log streams through: memory use does not grow with its length, and
//! the row loop does not allocate.

use crate::fsio::{LineIndexed, csv_error_line};
use std::fs::File;
use std::io::{self, Read, Write};
use std::path::{Path, PathBuf};

use crate::fsio::{FileError, csv_error_message, open_input, write_atomic};
use ema_monitor::{Input, MonInputs, MonitorInfo, MonitorList, MonitorOutput, Role};
use ema_num::Num;
use ema_sim::MonitorSetup;

/// The input columns the project's lane needs, by name: `time_s`, then
/// [`input_columns`] of [`ema_monitor::StandardLane`].
pub const INPUT_COLUMNS: [&str; 4] = [
    "time_s",
    "theta_demand_rad",
    "theta_feedback_rad",
    "supply_voltage_v",
];

/// The MON-lane RVDT's column in a log written by `ema simulate`: read as
/// `theta_feedback_rad` when the log has no column of that name, so a
/// simulated run's CSV is a monitor log as it is.
pub const SIMULATED_FEEDBACK_COLUMN: &str = "theta_rvdt2_rad";

/// The header of the output CSV for the project's lane: [`output_header`]
/// of [`ema_monitor::StandardLane`].
pub const OUTPUT_HEADER: &str =
    "time_s,olm_theta_rad,olm_u,olm_count,olm_flag,ilm_theta_rad,ilm_u,ilm_count,ilm_flag";

/// The inputs the monitors `infos` read, in the order of [`Input::ALL`].
pub fn inputs_of(infos: &[MonitorInfo<f64>]) -> Vec<Input> {
    Input::ALL
        .into_iter()
        .filter(|i| infos.iter().any(|m| m.inputs.contains(i)))
        .collect()
}

/// The columns a log must have for the monitors `infos`: `time_s`, then
/// the columns of the inputs they read.
pub fn input_columns(infos: &[MonitorInfo<f64>]) -> Vec<&'static str> {
    std::iter::once("time_s")
        .chain(inputs_of(infos).into_iter().map(Input::column))
        .collect()
}

/// The columns of one monitor in a file: its signals, `u`, `count`, `flag`,
/// each prefixed with its name (`olm_theta_rad`, `olm_u`, ...).
pub fn monitor_columns(info: &MonitorInfo<f64>) -> Vec<String> {
    info.signals
        .iter()
        .map(|s| s.suffix)
        .chain(["u", "count", "flag"])
        .map(|suffix| format!("{}_{suffix}", info.name))
        .collect()
}

/// The header of the output CSV for the monitors `infos`: `time_s`, then
/// each monitor's [`monitor_columns`].
pub fn output_header(infos: &[MonitorInfo<f64>]) -> String {
    std::iter::once("time_s".to_string())
        .chain(infos.iter().flat_map(monitor_columns))
        .collect::<Vec<_>>()
        .join(",")
}

/// Allowed relative deviation of the sample spacing from `t_m`.
pub const SPACING_TOLERANCE: f64 = 0.01;

/// A log that cannot be monitored, or an output that cannot be written.
/// Every input error names the file, and the line and column where it
/// can. Each message is complete in itself (it includes its cause), so the
/// cause is not also chained as `source()`.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    /// The input cannot be opened or read.
    #[error("{}: {cause}", path.display())]
    Read {
        /// The input file.
        path: PathBuf,
        /// Why.
        cause: io::Error,
    },
    /// The CSV itself is malformed (for instance a row with a different
    /// number of fields); the message gives the line.
    #[error("{}", csv_message(path, *line, cause))]
    Csv {
        /// The input file.
        path: PathBuf,
        /// The line of the record concerned, if any.
        line: Option<u64>,
        /// Where and why.
        cause: csv::Error,
    },
    /// A field runs over a line end: most likely a quote that is never
    /// closed, which would make the rest of the file one field.
    #[error("{}, line {line}, column {index}: {}", path.display(), crate::csvtext::LINE_SPANNING)]
    SpansLines {
        /// The input file.
        path: PathBuf,
        /// The line where the field (and its quote) starts.
        line: u64,
        /// Column, from 1.
        index: usize,
    },
    /// A row with another number of fields than the header.
    #[error("{}, line {line}: {len} fields where the header has {expected}", path.display())]
    FieldCount {
        /// The input file.
        path: PathBuf,
        /// Line, from 1 (the header).
        line: u64,
        /// Fields in the row.
        len: usize,
        /// Fields in the header.
        expected: usize,
    },
    /// The file is UTF-16 text, not UTF-8.
    #[error("{}, line 1: {}", path.display(), crate::csvtext::UTF16)]
    Utf16 {
        /// The input file.
        path: PathBuf,
    },
    /// The header lacks a column the monitors need.
    #[error("{}, line 1: missing column `{column}`{hint}", path.display())]
    MissingColumn {
        /// The input file.
        path: PathBuf,
        /// The column.
        column: &'static str,
        /// A hint at the likely cause (empty when there is none).
        hint: &'static str,
    },
    /// The header names a needed column twice (or, without a
    /// `theta_feedback_rad`, names `theta_rvdt2_rad` twice).
    #[error("{}, line 1: column `{column}` appears twice", path.display())]
    DuplicateColumn {
        /// The input file.
        path: PathBuf,
        /// The column.
        column: &'static str,
    },
    /// A field is not a number.
    #[error(
        "{}, line {line}, column {index} (`{column}`): `{}` is not a number",
        path.display(),
        crate::csvtext::quote_field(value.as_bytes())
    )]
    NotANumber {
        /// The input file.
        path: PathBuf,
        /// Line, from 1 (the header).
        line: u64,
        /// Column, from 1.
        index: usize,
        /// Column name.
        column: &'static str,
        /// The field as written.
        value: String,
    },
    /// A time stamp is NaN or infinite.
    #[error(
        "{}, line {line}, column {index} (`time_s`): time must be finite, got `{}`",
        path.display(),
        Num(*value)
    )]
    NonFiniteTime {
        /// The input file.
        path: PathBuf,
        /// Line, from 1 (the header).
        line: u64,
        /// Column, from 1.
        index: usize,
        /// The time as read.
        value: f64,
    },
    /// Time does not increase.
    #[error(
        "{}, line {line}, column {index} (`time_s`): time does not increase ({} s, then {} s)",
        path.display(),
        Num(*previous_s),
        Num(*time_s)
    )]
    NotIncreasing {
        /// The input file.
        path: PathBuf,
        /// Line, from 1 (the header).
        line: u64,
        /// Column, from 1.
        index: usize,
        /// The previous time, s.
        previous_s: f64,
        /// This time, s.
        time_s: f64,
    },
    /// The sample spacing is not `t_m` within 1 %: a gap in the log, or a
    /// log recorded at another rate.
    #[error(
        "{}, line {line}, column {index} (`time_s`): sample spacing {} s ({} s to {} s) \
         is not t_m = {} s within 1 % (another rate: set `monitor.t_m`)",
        path.display(),
        Num(significant(*spacing_s)),
        Num(*previous_s),
        Num(*time_s),
        Num(*t_m_s)
    )]
    Spacing {
        /// The input file.
        path: PathBuf,
        /// Line, from 1 (the header).
        line: u64,
        /// Column, from 1.
        index: usize,
        /// The previous time, s.
        previous_s: f64,
        /// This time, s.
        time_s: f64,
        /// The spacing found, s.
        spacing_s: f64,
        /// The monitor sample time, s.
        t_m_s: f64,
    },
    /// The output path names the input log itself.
    #[error(
        "{}: the output would replace the input log; give --output another path",
        path.display()
    )]
    OutputIsInput {
        /// The path.
        path: PathBuf,
    },
    /// The output cannot be written.
    #[error("cannot write the output: {0}")]
    Write(io::Error),
    /// The output file cannot be written.
    #[error("cannot write the output")]
    WriteFile(#[source] FileError),
}

/// `x` to six significant digits: a difference of two time stamps without
/// its rounding noise (0.0001, not 0.00010000000000000026).
pub fn significant(x: f64) -> f64 {
    format!("{x:.5e}").parse::<f64>().unwrap_or(x)
}

/// `path, line N: what` for a malformed CSV, in the words of the profile
/// reader (a short row says how many fields it has and the header has).
fn csv_message(path: &Path, line: Option<u64>, e: &csv::Error) -> String {
    let at = match line {
        Some(line) => format!("{}, line {line}", path.display()),
        None => path.display().to_string(),
    };
    format!("{at}: {}", csv_error_message(e))
}

/// The first sample at which a monitor's flag rose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlagEvent {
    /// Its `time_s`, s.
    pub time_s: f64,
    /// Its line in the input, from 1 (the header).
    pub line: u64,
    /// Its index among the samples, from 0.
    pub sample: u64,
}

/// What one monitor did over the log.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MonitorSummary {
    /// The monitor's name (`olm`).
    pub name: &'static str,
    /// The monitor's name as the paper writes it (`OLM`).
    pub label: &'static str,
    /// When the flag first rose, if it did.
    pub first_flag: Option<FlagEvent>,
    /// Highest counter value over the log.
    pub peak_count: u16,
    /// The monitor's counter threshold `lat`.
    pub lat: u16,
}

impl std::fmt::Display for MonitorSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.first_flag {
            Some(e) => write!(
                f,
                "fault detected at time_s = {} (line {}, sample {})",
                Num(e.time_s),
                e.line,
                e.sample
            ),
            None => write!(
                f,
                "no fault detected (counter peak {} of lat = {})",
                self.peak_count, self.lat
            ),
        }
    }
}

/// What the monitors did over the log.
#[derive(Debug, Clone, PartialEq)]
pub struct LogSummary {
    /// Samples (data rows) read.
    pub samples: u64,
    /// Bad samples: a non-finite demand, feedback or supply, or a supply at
    /// or below the monitors' floor `supply_min_v` (each counts as an
    /// exceedance).
    pub bad_samples: u64,
    /// Each monitor, in the lane's order.
    pub monitors: Vec<MonitorSummary>,
}

impl LogSummary {
    /// The monitor named `name`.
    pub fn monitor(&self, name: &str) -> Option<&MonitorSummary> {
        self.monitors.iter().find(|m| m.name == name)
    }
}

/// Runs the monitors on the log `input` and writes the output to `out`
/// (for instance standard output). On an input error, the rows before it
/// have already been written.
pub fn run_to_writer<W: Write, L: MonitorList<f64>>(
    input: &Path,
    monitors: &MonitorSetup<L>,
    mut out: W,
) -> Result<LogSummary, LogError> {
    let file = open(input)?;
    let summary = process(file, input, monitors, &mut out)?;
    out.flush().map_err(LogError::Write)?;
    Ok(summary)
}

/// Runs the monitors on the log `input` and writes the output file
/// `output` atomically: on any error it is left as it was.
pub fn run_to_file<L: MonitorList<f64>>(
    input: &Path,
    output: &Path,
    monitors: &MonitorSetup<L>,
) -> Result<LogSummary, LogError> {
    let file = open(input)?;
    // The same file under another name (a link, `./log.csv`) too; a path
    // that does not exist yet is not the input.
    if crate::fsio::is_same_file(input, output) {
        return Err(LogError::OutputIsInput {
            path: output.to_path_buf(),
        });
    }
    let mut outcome = None;
    let written = write_atomic(output, |w| match process(file, input, monitors, w) {
        Ok(summary) => {
            outcome = Some(Ok(summary));
            Ok(())
        }
        Err(LogError::Write(e)) => Err(e),
        Err(e) => {
            outcome = Some(Err(e));
            Err(io::Error::other("the input log is invalid"))
        }
    });
    match (written, outcome) {
        (_, Some(Err(e))) => Err(e),
        (Err(e), _) => Err(LogError::WriteFile(e)),
        (Ok(()), Some(Ok(summary))) => Ok(summary),
        (Ok(()), None) => Err(LogError::Write(io::Error::other(
            "the output was not written",
        ))),
    }
}

fn open(input: &Path) -> Result<File, LogError> {
    open_input(input, "a CSV log").map_err(|cause| LogError::Read {
        path: input.to_path_buf(),
        cause,
    })
}

/// Flush threshold of the output buffer, bytes.
const OUT_CHUNK: usize = 1 << 16;

/// Reads the log from `reader` (named `path` in errors), runs both monitors
/// and writes the output CSV to `out`.
pub fn process<R: Read, W: Write + ?Sized, L: MonitorList<f64>>(
    reader: R,
    path: &Path,
    monitors: &MonitorSetup<L>,
    out: &mut W,
) -> Result<LogSummary, LogError> {
    let csv_err = |cause: csv::Error, input: &LineIndexed<R>| LogError::Csv {
        path: path.to_path_buf(),
        line: csv_error_line(&cause, input),
        cause,
    };
    // Untrimmed and flexible: a field over a line end (an unclosed quote)
    // and a row of another length are told here, in that order, so the
    // first names the line where the quote opens.
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .buffer_capacity(OUT_CHUNK)
        .from_reader(LineIndexed::new(reader));
    let all_infos = monitors.info();
    let header = match rdr.byte_headers() {
        Ok(h) => h.clone(),
        Err(e) => return Err(csv_err(e, rdr.get_ref())),
    };
    // The detectors (the PTMs) run on every log; an isolator runs when the
    // log holds every input it reads (a rig log of the PTMs' three signals
    // runs the PTMs alone). The inputs of a monitor that does not run are
    // zero: it sees no demand, and its columns are not written.
    let enabled: Vec<bool> = all_infos
        .iter()
        .map(|m| m.role == Role::Detector || has_columns(&header, m))
        .collect();
    let infos: Vec<MonitorInfo<f64>> = all_infos
        .iter()
        .zip(&enabled)
        .filter(|(_, e)| **e)
        .map(|(m, _)| *m)
        .collect();
    let needed = input_columns(&infos);
    let inputs = inputs_of(&infos);
    let (columns, header_len) = (locate_columns(&header, &needed, path)?, header.len());
    let t_m = monitors.t_m();
    let lane = monitors.monitors();
    let mut states = L::States::default();
    let mut summary = LogSummary {
        samples: 0,
        bad_samples: 0,
        monitors: infos
            .iter()
            .map(|m| MonitorSummary {
                name: m.name,
                label: m.label,
                first_flag: None,
                peak_count: 0,
                lat: m.lat,
            })
            .collect(),
    };
    // Room for a full chunk plus the longest row (floats of up to ~330
    // digits each in positional form), so the buffer never regrows.
    let mut buf = Vec::with_capacity(OUT_CHUNK + 1024 * (1 + 4 * infos.len()));
    buf.extend_from_slice(output_header(&infos).as_bytes());
    buf.push(b'\n');
    let mut record = csv::ByteRecord::new();
    let mut previous_s: Option<f64> = None;
    let mut x = MonInputs::ptm(0.0, 0.0, 0.0);
    x.i_abc_a = [0.0; 3];
    x.v_abc_v = [0.0; 3];
    x.i_demand_abc_a = [0.0; 3];
    x.v_demand_abc_v = [0.0; 3];
    x.psu_temp_c = 0.0;
    // The inputs a log does not have read 0, not NaN: the monitors that
    // read them are not run (their columns are missing), and a NaN would
    // count every sample as bad.
    x.rvdt2_v = [0.0; 2];
    x.link_seq = 0.0;
    x.con_alive = 0.0;
    x.i_con_abc_a = [0.0; 3];
    x.rvdt1_v = [0.0; 2];
    x.resolver_sc = [0.0; 2];
    let mut run_outputs = vec![MonitorOutput::<f64>::default(); infos.len()];
    loop {
        match rdr.read_byte_record(&mut record) {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => return Err(csv_err(e, rdr.get_ref())),
        }
        let line = rdr.get_ref().line_of(record.position());
        check_record(&record, header_len, line, path)?;
        let field = |i: usize| parse_field(&record, columns[i], needed[i], line, path);
        let time_s = field(0)?;
        check_time(time_s, previous_s, t_m, line, columns[0] + 1, path)?;
        previous_s = Some(time_s);
        for (k, input) in inputs.iter().enumerate() {
            input.set(&mut x, field(k + 1)?);
        }
        let all_outputs = lane.step(&mut states, &x);
        let mut j = 0;
        for (o, e) in all_outputs.as_ref().iter().zip(&enabled) {
            if *e {
                run_outputs[j] = *o;
                j += 1;
            }
        }
        let outputs = &run_outputs;
        let sample = summary.samples;
        summary.samples += 1;
        summary.bad_samples += u64::from(!lane.sample_is_valid(&x));
        for (s, out) in summary.monitors.iter_mut().zip(outputs.iter()) {
            s.peak_count = s.peak_count.max(out.count);
            if out.flag && s.first_flag.is_none() {
                s.first_flag = Some(FlagEvent {
                    time_s,
                    line,
                    sample,
                });
            }
        }
        write_row(&mut buf, time_s, &infos, outputs).map_err(LogError::Write)?;
        if buf.len() >= OUT_CHUNK {
            out.write_all(&buf).map_err(LogError::Write)?;
            buf.clear();
        }
    }
    out.write_all(&buf).map_err(LogError::Write)?;
    Ok(summary)
}

/// Whether the header names every input column of the monitor `m`, the
/// feedback under either of its names ([`SIMULATED_FEEDBACK_COLUMN`], as
/// [`locate_columns`] reads it).
fn has_columns(header: &csv::ByteRecord, m: &MonitorInfo<f64>) -> bool {
    m.inputs.iter().all(|i| {
        header.iter().any(|name| {
            let name = name.trim_ascii();
            let name = name
                .strip_prefix(b"\xEF\xBB\xBF")
                .unwrap_or(name)
                .trim_ascii();
            name == i.column().as_bytes()
                || (*i == Input::Feedback && name == SIMULATED_FEEDBACK_COLUMN.as_bytes())
        })
    })
}

/// A record's shape: no field over a line end, as many fields as the
/// header.
#[inline]
fn check_record(
    record: &csv::ByteRecord,
    header_len: usize,
    line: u64,
    path: &Path,
) -> Result<(), LogError> {
    if let Some(i) = crate::csvtext::line_spanning_field(record) {
        return Err(LogError::SpansLines {
            path: path.to_path_buf(),
            line,
            index: i + 1,
        });
    }
    if record.len() != header_len {
        return Err(LogError::FieldCount {
            path: path.to_path_buf(),
            line,
            len: record.len(),
            expected: header_len,
        });
    }
    Ok(())
}

/// The hint of a missing column when the file is Parquet.
const PARQUET_HINT: &str =
    " (this is a Parquet file: the monitor log is CSV, as `ema simulate --format csv` writes it)";

/// The index of each of the `needed` columns in the header.
fn locate_columns(
    header: &csv::ByteRecord,
    needed: &[&'static str],
    path: &Path,
) -> Result<Vec<usize>, LogError> {
    if header.get(0).is_some_and(|f| f.starts_with(b"PAR1")) {
        // Binary: its bytes say nothing of quotes, lines or encodings.
        return Err(LogError::MissingColumn {
            path: path.to_path_buf(),
            column: needed[0],
            hint: PARQUET_HINT,
        });
    }
    if crate::csvtext::is_utf16(header) {
        return Err(LogError::Utf16 {
            path: path.to_path_buf(),
        });
    }
    check_record(header, header.len(), 1, path)?;
    let mut found = vec![None; needed.len()];
    let mut simulated_feedback = None;
    let mut simulated_feedback_twice = false;
    for (index, name) in header.iter().enumerate() {
        let name = name.trim_ascii();
        let name = name
            .strip_prefix(b"\xEF\xBB\xBF")
            .unwrap_or(name)
            .trim_ascii();
        if name == SIMULATED_FEEDBACK_COLUMN.as_bytes() {
            simulated_feedback_twice |= simulated_feedback.is_some();
            simulated_feedback = Some(index);
        }
        if let Some(c) = needed.iter().position(|c| c.as_bytes() == name) {
            if found[c].is_some() {
                return Err(LogError::DuplicateColumn {
                    path: path.to_path_buf(),
                    column: needed[c],
                });
            }
            found[c] = Some(index);
        }
    }
    // One header field holding the names and a separator other than the
    // comma: a CSV exported with semicolons or tabs.
    let hint = match header.iter().next() {
        Some(only) if header.len() == 1 && only.iter().any(|b| matches!(b, b';' | b'\t')) => {
            " (the header is one field: the columns must be separated by commas)"
        }
        _ => "",
    };
    if let Some(c) = needed
        .iter()
        .position(|c| *c == Input::Feedback.column())
        .filter(|&c| found[c].is_none())
    {
        // Read as the feedback only without a `theta_feedback_rad` column;
        // then twice is as ambiguous as that column twice.
        if simulated_feedback_twice {
            return Err(LogError::DuplicateColumn {
                path: path.to_path_buf(),
                column: SIMULATED_FEEDBACK_COLUMN,
            });
        }
        found[c] = simulated_feedback;
    }
    found
        .iter()
        .zip(needed)
        .map(|(f, column)| {
            f.ok_or_else(|| LogError::MissingColumn {
                path: path.to_path_buf(),
                column,
                hint,
            })
        })
        .collect()
}

/// Parses one field as `f64` (`str::parse`: accepts `NaN`, `inf`, `-inf`),
/// surrounding blanks allowed.
#[inline]
fn parse_field(
    record: &csv::ByteRecord,
    index: usize,
    column: &'static str,
    line: u64,
    path: &Path,
) -> Result<f64, LogError> {
    let raw = record.get(index).unwrap_or(b"");
    std::str::from_utf8(raw.trim_ascii())
        .ok()
        .and_then(|s| s.parse::<f64>().ok())
        .ok_or_else(|| LogError::NotANumber {
            path: path.to_path_buf(),
            line,
            index: index + 1,
            column,
            value: String::from_utf8_lossy(raw).into_owned(),
        })
}

/// What is wrong with a time stamp, if anything ([`time_fault`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeFault {
    /// NaN or infinite.
    NonFinite,
    /// Not after the previous one.
    NotIncreasing,
    /// Not `t_m` after the previous one within 1 %: the spacing found, s.
    Spacing(f64),
}

/// Time must be finite, increase, and advance by `t_m` within
/// [`SPACING_TOLERANCE`]: `time_s` after `previous_s` (`None` for the
/// first sample).
#[inline]
pub fn time_fault(time_s: f64, previous_s: Option<f64>, t_m: f64) -> Option<TimeFault> {
    if !time_s.is_finite() {
        return Some(TimeFault::NonFinite);
    }
    let previous_s = previous_s?;
    let spacing_s = time_s - previous_s;
    if spacing_s <= 0.0 {
        return Some(TimeFault::NotIncreasing);
    }
    // Within 1 %, a spacing of exactly 1 % included: the difference of two
    // stamps carries their rounding (0.00404 - 0.004 is 4.0000000000000105e-5,
    // not 4e-5), a few ulps of the stamps.
    let slack = 4.0 * f64::EPSILON * time_s.abs().max(previous_s.abs());
    if (spacing_s - t_m).abs() > SPACING_TOLERANCE * t_m + slack {
        return Some(TimeFault::Spacing(spacing_s));
    }
    None
}

/// Time must be finite, increase, and advance by `t_m` within 1 %.
#[inline]
fn check_time(
    time_s: f64,
    previous_s: Option<f64>,
    t_m: f64,
    line: u64,
    index: usize,
    path: &Path,
) -> Result<(), LogError> {
    let path = || path.to_path_buf();
    match time_fault(time_s, previous_s, t_m) {
        None => Ok(()),
        Some(TimeFault::NonFinite) => Err(LogError::NonFiniteTime {
            path: path(),
            line,
            index,
            value: time_s,
        }),
        Some(TimeFault::NotIncreasing) => Err(LogError::NotIncreasing {
            path: path(),
            line,
            index,
            previous_s: previous_s.unwrap_or(f64::NAN),
            time_s,
        }),
        Some(TimeFault::Spacing(spacing_s)) => Err(LogError::Spacing {
            path: path(),
            line,
            index,
            previous_s: previous_s.unwrap_or(f64::NAN),
            time_s,
            spacing_s,
            t_m_s: t_m,
        }),
    }
}

/// Appends one output row: the time, then each monitor's signals, `u`,
/// counter and flag. Floats are written exactly as `{}` writes them (see
/// [`push_f64`]); no allocation once `buf` has room.
#[inline]
fn write_row(
    buf: &mut Vec<u8>,
    time_s: f64,
    infos: &[MonitorInfo<f64>],
    outputs: &[MonitorOutput<f64>],
) -> io::Result<()> {
    let mut ryu = ryu::Buffer::new();
    push_f64(buf, &mut ryu, time_s)?;
    for (info, o) in infos.iter().zip(outputs) {
        for &x in o.signals.iter().take(info.signals.len()) {
            buf.push(b',');
            push_f64(buf, &mut ryu, x)?;
        }
        buf.push(b',');
        push_f64(buf, &mut ryu, o.u)?;
        buf.push(b',');
        push_u16(buf, o.count);
        buf.extend_from_slice(if o.flag { b",1" } else { b",0" });
    }
    buf.push(b'\n');
    Ok(())
}

/// Appends `x` exactly as `format!("{x}")` writes it: the shortest digits
/// that read back to the same `f64`, in positional notation (`0.000012`,
/// `1500`, `-0`, `NaN`, `inf`, `-inf`).
///
/// The digits come from Ryu, which finds the same shortest, closest digits
/// as the standard library at about a third of the cost; only the layout is
/// redone here. A test compares the two on millions of values.
#[inline]
fn push_f64(buf: &mut Vec<u8>, ryu: &mut ryu::Buffer, x: f64) -> io::Result<()> {
    if !x.is_finite() {
        buf.extend_from_slice(match x {
            x if x.is_nan() => b"NaN",
            x if x > 0.0 => b"inf",
            _ => b"-inf",
        });
        return Ok(());
    }
    let text = ryu.format_finite(x).as_bytes();
    if !text.contains(&b'e') && !tie_possible(x) {
        // Ryu's positional form is that of `{}` but for the `.0` it gives
        // integers (`1500.0`, `-0.0`).
        buf.extend_from_slice(text.strip_suffix(b".0").unwrap_or(text));
        return Ok(());
    }
    push_f64_general(buf, x, text)
}

/// [`push_f64`] for Ryu's exponent form and for possible ties: rebuild the
/// positional layout from the digits.
fn push_f64_general(buf: &mut Vec<u8>, x: f64, text: &[u8]) -> io::Result<()> {
    let (negative, text) = match text.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, text),
    };
    // Ryu writes `I.F` or `IeE` / `I.FeE`: gather the digits D = I F and
    // the decimal point position p, value = 0.D * 10^p.
    let (mantissa, exponent) = match text.iter().position(|&c| c == b'e') {
        Some(e) => (&text[..e], parse_exponent(&text[e + 1..])),
        None => (text, 0),
    };
    let (int, frac) = match mantissa.iter().position(|&c| c == b'.') {
        Some(dot) => (&mantissa[..dot], &mantissa[dot + 1..]),
        None => (mantissa, &[][..]),
    };
    let mut digits = [0u8; 40];
    let mut n = 0;
    let mut point = int.len() as i32 + exponent;
    for &d in int.iter().chain(frac) {
        if n == 0 && d == b'0' {
            point -= 1; // leading zero
        } else if n < digits.len() {
            digits[n] = d;
            n += 1;
        }
    }
    while n > 0 && digits[n - 1] == b'0' {
        n -= 1;
    }
    let digits = &digits[..n];
    if n >= 16 && is_tie(x, digits, point) {
        // Two shortest candidates equally close: Ryu and the standard
        // library break the tie differently. Rare; let `{}` decide.
        return write!(buf, "{x}");
    }
    if negative {
        buf.push(b'-');
    }
    if n == 0 {
        buf.push(b'0');
        return Ok(());
    }
    if point <= 0 {
        buf.extend_from_slice(b"0.");
        buf.resize(buf.len() + (-point) as usize, b'0');
        buf.extend_from_slice(digits);
    } else if point as usize >= n {
        buf.extend_from_slice(digits);
        buf.resize(buf.len() + (point as usize - n), b'0');
    } else {
        let (a, b) = digits.split_at(point as usize);
        buf.extend_from_slice(a);
        buf.push(b'.');
        buf.extend_from_slice(b);
    }
    Ok(())
}

/// Whether `|x|` lies exactly halfway between the shortest digits `D`
/// (value `D * 10^s`, `s = point - n`) and a neighbour `D ± 1`, that is
/// `|x| = (2D ± 1) * 5^s * 2^(s-1)`: the only case in which two shortest
/// representations are equally close. (With 15 digits or fewer, the
/// rounding interval of an `f64` is too narrow to hold two candidates.)
fn is_tie(x: f64, digits: &[u8], point: i32) -> bool {
    let Some((odd, two_power)) = odd_times_two_power(x) else {
        return false;
    };
    let odd = u128::from(odd);
    let s = point - digits.len() as i32;
    if two_power != s - 1 {
        return false;
    }
    let d = digits
        .iter()
        .fold(0u128, |acc, &c| acc * 10 + u128::from(c - b'0'));
    let pow5 = |k: u32| if k <= 27 { Some(5u128.pow(k)) } else { None };
    [2 * d + 1, 2 * d - 1].into_iter().any(|c| {
        if s >= 0 {
            pow5(s as u32).is_some_and(|p| c * p == odd)
        } else {
            pow5((-s) as u32).is_some_and(|p| odd * p == c)
        }
    })
}

/// `|x| = odd * 2^E` with `odd` odd, for finite non-zero `x`.
#[inline]
fn odd_times_two_power(x: f64) -> Option<(u64, i32)> {
    let bits = x.abs().to_bits();
    let (biased, fraction) = ((bits >> 52) as i32, bits & ((1 << 52) - 1));
    let (mantissa, exponent) = if biased == 0 {
        (fraction, -1074)
    } else {
        (fraction | (1 << 52), biased - 1075)
    };
    if mantissa == 0 {
        return None;
    }
    let zeros = mantissa.trailing_zeros();
    Some((mantissa >> zeros, exponent + zeros as i32))
}

/// Whether [`is_tie`] can hold, from the bits alone: a tie needs
/// `E = s - 1` with `c * 5^s = odd < 2^53` (`s <= 22`) or
/// `odd * 5^-s = c < 2^58` (`-s <= 24`), so `-25 <= E <= 21`. Values
/// computed in floating point almost never qualify.
#[inline]
fn tie_possible(x: f64) -> bool {
    odd_times_two_power(x).is_some_and(|(_, e)| (-25..=21).contains(&e))
}

/// The decimal exponent after Ryu's `e` (`-7`, `22`).
fn parse_exponent(text: &[u8]) -> i32 {
    let (sign, digits) = match text.split_first() {
        Some((b'-', rest)) => (-1, rest),
        _ => (1, text),
    };
    sign * digits
        .iter()
        .fold(0i32, |acc, &d| acc * 10 + i32::from(d - b'0'))
}

/// Appends the decimal digits of `n`.
#[inline]
fn push_u16(buf: &mut Vec<u8>, n: u16) {
    let mut digits = [0u8; 5];
    let mut k = digits.len();
    let mut n = n;
    loop {
        k -= 1;
        digits[k] = b'0' + (n % 10) as u8;
        n /= 10;
        if n == 0 {
            break;
        }
    }
    buf.extend_from_slice(&digits[k..]);
}

#[cfg(test)]
mod tests {
    use super::*;
    use ema_monitor::PtmState;

    fn table1() -> MonitorSetup {
        MonitorSetup::default()
    }

    #[test]
    fn the_standard_lane_s_columns_are_the_documented_ones() {
        // The detectors' (the PTMs') inputs and columns: what every log has.
        let infos: Vec<_> = table1()
            .info()
            .into_iter()
            .filter(|m| m.role == Role::Detector)
            .collect();
        assert_eq!(input_columns(&infos), INPUT_COLUMNS);
        assert_eq!(output_header(&infos), OUTPUT_HEADER);
    }

    #[test]
    fn the_current_monitor_runs_when_the_log_has_its_columns() {
        // A log of the PTMs' signals: the PTMs alone.
        let (s, out) = run("time_s,theta_demand_rad,theta_feedback_rad,supply_voltage_v
                            0,0,0,28
0.004,0,0,28
")
        .unwrap();
        assert_eq!(s.monitors.len(), 2);
        assert_eq!(out.lines().next(), Some(OUTPUT_HEADER));
        // With the currents, voltages and demands: the current monitor too,
        // and an open coil b (demanded 1 A at 10 V, none flowing) is isolated.
        let mut text = String::from(
            "time_s,theta_demand_rad,theta_feedback_rad,supply_voltage_v,cs_a2_a,cs_b2_a,cs_c2_a,\
             vs_a_v,vs_b_v,vs_c_v,i_a_demand_a,i_b_demand_a,i_c_demand_a,v_a_demand_v,\
             v_b_demand_v,v_c_demand_v\n",
        );
        for k in 0..20 {
            text.push_str(&format!(
                "{},0,0,28,0.5,0,-0.5,5,10,-5,0.5,1,-0.5,5,10,-5\n",
                k as f64 * 0.004
            ));
        }
        let (s, out) = run(&text).unwrap();
        assert_eq!(s.monitors.len(), 3);
        assert!(
            out.lines()
                .next()
                .unwrap()
                .ends_with(",coil_u,coil_count,coil_flag")
        );
        let coil = s.monitor("coil").unwrap();
        assert_eq!(coil.first_flag.map(|f| f.sample), Some(4));
    }

    /// An isolator reading the feedback runs on a log of `ema simulate`,
    /// whose feedback column is `theta_rvdt2_rad`: the jam isolator names
    /// a lever standing still 20 mrad off its demand with the current
    /// demand at the limit (it did not run: its feedback column was
    /// looked up under its own name only).
    #[test]
    fn an_isolator_reads_the_simulated_feedback_column() {
        let i = 1.6478_f64 * (1.5_f64).sqrt();
        let mut text = String::from(
            "time_s,theta_demand_rad,theta_rvdt2_rad,supply_voltage_v,i_a_demand_a,\
             i_b_demand_a,i_c_demand_a,link_seq,link_con_alive\n",
        );
        for k in 0..40 {
            text.push_str(&format!(
                "{},0.02,0,28,{i},{},{},{},{}\n",
                k as f64 * 0.004,
                -i / 2.0,
                -i / 2.0,
                k + 1,
                k + 1
            ));
        }
        let (s, out) = run(&text).unwrap();
        assert!(
            out.lines()
                .next()
                .unwrap()
                .contains(",jam_u,jam_count,jam_flag")
        );
        let jam = s.monitor("jam").expect("the jam isolator runs");
        assert!(jam.first_flag.is_some(), "{jam:?}");
    }

    fn run(text: &str) -> Result<(LogSummary, String), LogError> {
        let mut out = Vec::new();
        let s = process(text.as_bytes(), Path::new("log.csv"), &table1(), &mut out)?;
        Ok((s, String::from_utf8(out).unwrap()))
    }

    #[test]
    fn columns_in_any_order_others_ignored() {
        let text = "supply_voltage_v,extra,theta_feedback_rad,time_s,theta_demand_rad\n\
                    28,x,0.1,0.000,0.3\n28,y,0.1,0.004,0.3\n";
        let (s, out) = run(text).unwrap();
        assert_eq!(s.samples, 2);
        let lines: Vec<&str> = out.lines().collect();
        assert_eq!(lines[0], OUTPUT_HEADER);
        // The first sample starts at the feedback: u = 0.
        assert_eq!(lines[1], "0,0.1,0,0,0,0.1,0,0,0");
        // Compare with the library on the same inputs.
        let (olm, ilm, ..) = *table1().monitors();
        let (mut so, mut si) = (PtmState::default(), PtmState::default());
        olm.step(&mut so, 0.3, 0.1, 28.0);
        ilm.step(&mut si, 0.3, 0.1, 28.0);
        let (o, i) = (
            olm.step(&mut so, 0.3, 0.1, 28.0),
            ilm.step(&mut si, 0.3, 0.1, 28.0),
        );
        let f: Vec<&str> = lines[2].split(',').collect();
        assert_eq!(f[0].parse::<f64>().unwrap(), 0.004);
        assert_eq!(
            f[1].parse::<f64>().unwrap().to_bits(),
            o.theta_rad.to_bits()
        );
        assert_eq!(f[2].parse::<f64>().unwrap().to_bits(), o.u.to_bits());
        assert_eq!(f[3], o.count.to_string());
        assert_eq!(
            f[5].parse::<f64>().unwrap().to_bits(),
            i.theta_rad.to_bits()
        );
        assert_eq!(f[6].parse::<f64>().unwrap().to_bits(), i.u.to_bits());
    }

    #[test]
    fn non_finite_samples_are_accepted() {
        let text = "time_s,theta_demand_rad,theta_feedback_rad,supply_voltage_v\n\
                    0,0,0,28\n0.004,NaN,0,28\n0.008,0,inf,28\n0.012,0,0,-inf\n0.016, 0 ,0,28\n\
                    0.02,0,0,0\n0.024,0,0,-28\n";
        let (s, out) = run(text).unwrap();
        // A supply at or below zero is a bad sample too.
        assert_eq!((s.samples, s.bad_samples), (7, 5));
        let lines: Vec<&str> = out.lines().collect();
        assert_eq!(lines[2], "0.004,0,NaN,2,0,0,NaN,2,0");
        assert_eq!(lines[4], "0.012,0,NaN,6,0,0,NaN,6,0");
        assert_eq!(lines[5], "0.016,0,0,5,0,0,0,5,0");
        assert_eq!(lines[6], "0.02,0,NaN,7,0,0,NaN,7,0");
        assert_eq!(lines[7], "0.024,0,NaN,9,0,0,NaN,9,0");
        assert_eq!(s.monitor("olm").unwrap().peak_count, 9);
        assert_eq!(
            s.monitor("olm").unwrap().to_string(),
            "no fault detected (counter peak 9 of lat = 40)"
        );
    }

    #[test]
    fn flag_time_is_reported() {
        let mut text =
            String::from("time_s,theta_demand_rad,theta_feedback_rad,supply_voltage_v\n");
        for k in 0..30 {
            text.push_str(&format!(
                "{},0,{},28\n",
                k as f64 * 0.004,
                if k < 5 { "0" } else { "nan" }
            ));
        }
        let (s, _) = run(&text).unwrap();
        let e = s.monitor("olm").unwrap().first_flag.unwrap();
        // Bad samples from sample 5; 20 exceedances flag at sample 24, line 26.
        assert_eq!((e.sample, e.line), (24, 26));
        assert_eq!(e.time_s, 24.0 * 0.004);
        assert_eq!(
            s.monitor("ilm").unwrap().first_flag,
            s.monitor("olm").unwrap().first_flag
        );
        assert!(
            s.monitor("olm")
                .unwrap()
                .to_string()
                .starts_with("fault detected at time_s = 0.096 (line 26, sample 24)")
        );
    }

    #[test]
    fn bad_inputs_name_file_line_and_column() {
        let h = "time_s,theta_demand_rad,theta_feedback_rad,supply_voltage_v\n";
        let cases = [
            (
                "time_s,theta_demand_rad,supply_voltage_v\n0,0,28\n".to_string(),
                "log.csv, line 1: missing column `theta_feedback_rad`",
            ),
            ("".to_string(), "log.csv, line 1: missing column `time_s`"),
            (
                "PAR1\u{15}\u{4}rest of a Parquet file\n".to_string(),
                "log.csv, line 1: missing column `time_s` (this is a Parquet file: \
                 the monitor log is CSV, as `ema simulate --format csv` writes it)",
            ),
            (
                "time_s;theta_demand_rad;theta_feedback_rad;supply_voltage_v\n0;0;0;28\n"
                    .to_string(),
                "log.csv, line 1: missing column `time_s` (the header is one field: \
                 the columns must be separated by commas)",
            ),
            (
                format!("{h}0,0,0,28\n0.004,0,abc,28\n"),
                "log.csv, line 3, column 3 (`theta_feedback_rad`): `abc` is not a number",
            ),
            (
                format!("{h}0,0,0,\n"),
                "log.csv, line 2, column 4 (`supply_voltage_v`): `` is not a number",
            ),
            (
                format!("{h}0,0,0,28\n0.004,0,0,28\n0.012,0,0,28\n"),
                "log.csv, line 4, column 1 (`time_s`): sample spacing",
            ),
            (
                format!("{h}0,0,0,28\n0.002,0,0,28\n"),
                "log.csv, line 3, column 1 (`time_s`): sample spacing",
            ),
            (
                format!("{h}0.004,0,0,28\n0.004,0,0,28\n"),
                "log.csv, line 3, column 1 (`time_s`): time does not increase",
            ),
            (
                format!("{h}0.004,0,0,28\n0,0,0,28\n"),
                "log.csv, line 3, column 1 (`time_s`): time does not increase",
            ),
            (
                format!("{h}NaN,0,0,28\n"),
                "log.csv, line 2, column 1 (`time_s`): time must be finite",
            ),
            (
                format!("{h}0,0,0,28\n0.004,0,0\n"),
                "log.csv, line 3: 3 fields where the header has 4",
            ),
            (
                "time_s,time_s,theta_demand_rad,theta_feedback_rad,supply_voltage_v\n".to_string(),
                "log.csv, line 1: column `time_s` appears twice",
            ),
        ];
        for (text, expected) in cases {
            let e = run(&text).unwrap_err().to_string();
            assert!(
                e.starts_with(expected),
                "{e:?} does not start with {expected:?}"
            );
        }
    }

    /// A quote that is never closed, in a column the monitors ignore,
    /// would make the rest of the log one field: refused at the line where
    /// it opens, whatever the line ends, and with a short message when the
    /// quote is in a column the monitors read.
    #[test]
    fn an_unclosed_quote_is_refused_at_its_line() {
        let h = "time_s,theta_demand_rad,theta_feedback_rad,supply_voltage_v,note\n";
        let mut text = String::from(h);
        for k in 0..50 {
            let note = if k == 20 { "\"open" } else { "x" };
            text.push_str(&format!("{:.3},0.1,0,28,{note}\n", k as f64 * 0.004));
        }
        for text in [text.clone(), text.replace('\n', "\r\n")] {
            let e = run(&text).unwrap_err().to_string();
            assert_eq!(
                e,
                format!(
                    "log.csv, line 22, column 5: {}",
                    crate::csvtext::LINE_SPANNING
                )
            );
        }
        // In a column the monitors read: the same, not the rest of the file.
        let mut text = String::from(h);
        for k in 0..2000 {
            let supply = if k == 20 { "\"28" } else { "28" };
            text.push_str(&format!("{:.3},0.1,0,{supply},x\n", k as f64 * 0.004));
        }
        let e = run(&text).unwrap_err().to_string();
        assert!(
            e.starts_with("log.csv, line 22, column 4: a quote opens"),
            "{e}"
        );
        // A closed quote over a line end is refused too; one on its line is
        // a field as any other.
        let e = run(&format!("{h}0,0,0,28,\"a\nb\"\n"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("log.csv, line 2, column 5: "), "{e}");
        assert!(run(&format!("{h}0,0,0,28,\"a,b\"\n0.004,\"0\",0,28,\"\"\n")).is_ok());
        // In the header.
        let e = run("time_s,\"theta\ndemand\",x\n").unwrap_err().to_string();
        assert!(e.starts_with("log.csv, line 1, column 2: "), "{e}");
    }

    #[test]
    fn a_long_bad_field_is_quoted_short() {
        let h = "time_s,theta_demand_rad,theta_feedback_rad,supply_voltage_v\n";
        let e = run(&format!("{h}0,0,{}x,28\n", "7".repeat(5000)))
            .unwrap_err()
            .to_string();
        assert!(
            e.ends_with(&format!("`{}…` is not a number", "7".repeat(40))),
            "{e}"
        );
        assert!(e.len() < 200, "{e}");
    }

    #[test]
    fn a_utf16_log_is_told() {
        let text = "time_s,theta_demand_rad,theta_feedback_rad,supply_voltage_v\n0,0,0,28\n";
        for bom in [true, false] {
            let units = if bom { "\u{feff}" } else { "" }.to_string() + text;
            let le: Vec<u8> = units.encode_utf16().flat_map(u16::to_le_bytes).collect();
            let mut out = Vec::new();
            let e = process(&le[..], Path::new("log.csv"), &table1(), &mut out)
                .unwrap_err()
                .to_string();
            assert_eq!(e, format!("log.csv, line 1: {}", crate::csvtext::UTF16));
        }
    }

    /// Without `theta_feedback_rad`, `theta_rvdt2_rad` is the feedback: twice,
    /// it is refused as a doubled feedback column is; beside a
    /// `theta_feedback_rad` it is ignored, once or twice.
    #[test]
    fn a_doubled_simulated_feedback_column_is_refused() {
        let e = run("time_s,theta_demand_rad,theta_rvdt2_rad,supply_voltage_v,theta_rvdt2_rad\n0,0,0,28,1\n")
            .unwrap_err()
            .to_string();
        assert_eq!(e, "log.csv, line 1: column `theta_rvdt2_rad` appears twice");
        let both = "time_s,theta_demand_rad,theta_rvdt2_rad,theta_feedback_rad,supply_voltage_v,theta_rvdt2_rad\n0,0,0,0,28,1\n";
        assert_eq!(run(both).unwrap().0.samples, 1);
        let once = "time_s,theta_demand_rad,theta_rvdt2_rad,supply_voltage_v\n0,0,0,28\n";
        assert_eq!(run(once).unwrap().0.samples, 1);
    }

    /// Numbers of the log in a message are written short: `1e300`, not
    /// 301 digits.
    #[test]
    fn long_numbers_of_the_log_are_written_short() {
        let h = "time_s,theta_demand_rad,theta_feedback_rad,supply_voltage_v\n";
        let big = format!("1{}", "0".repeat(300));
        let e = run(&format!("{h}{big},0,0,28\n0,0,0,28\n"))
            .unwrap_err()
            .to_string();
        assert!(
            e.ends_with("time does not increase (1e300 s, then 0 s)"),
            "{e}"
        );
        let tiny = format!("0.{}1", "0".repeat(299));
        let e = run(&format!("{h}0,0,0,28\n{tiny},0,0,28\n"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("sample spacing 1e-300 s (0 s to 1e-300 s)"),
            "{e}"
        );
        assert!(e.len() < 200, "{e}");
        let s = MonitorSummary {
            name: "olm",
            label: "OLM",
            first_flag: Some(FlagEvent {
                time_s: 1e300,
                line: 2,
                sample: 0,
            }),
            peak_count: 40,
            lat: 40,
        };
        assert_eq!(
            s.to_string(),
            "fault detected at time_s = 1e300 (line 2, sample 0)"
        );
    }

    #[test]
    fn spacing_within_one_percent_is_accepted() {
        let h = "time_s,theta_demand_rad,theta_feedback_rad,supply_voltage_v\n";
        assert!(run(&format!("{h}0,0,0,28\n0.00403,0,0,28\n0.00800,0,0,28\n")).is_ok());
        assert!(run(&format!("{h}0,0,0,28\n0.00405,0,0,28\n")).is_err());
        // Exactly 1 % off, in both directions, whatever the stamps' rounding;
        // and later in a long log.
        assert!(run(&format!("{h}0,0,0,28\n0.00404,0,0,28\n0.00800,0,0,28\n")).is_ok());
        assert!(run(&format!("{h}3600,0,0,28\n3600.00404,0,0,28\n")).is_ok());
        assert!(run(&format!("{h}3600,0,0,28\n3600.00405,0,0,28\n")).is_err());
    }

    #[test]
    fn file_output_is_atomic() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("in.csv");
        let output = dir.path().join("out.csv");
        std::fs::write(
            &input,
            "time_s,theta_demand_rad,theta_feedback_rad,supply_voltage_v\n0,0,0,28\n",
        )
        .unwrap();
        let s = run_to_file(&input, &output, &table1()).unwrap();
        assert_eq!(s.samples, 1);
        assert!(
            std::fs::read_to_string(&output)
                .unwrap()
                .starts_with(OUTPUT_HEADER)
        );
        std::fs::write(
            &input,
            "time_s,theta_demand_rad,theta_feedback_rad,supply_voltage_v\n0,0,x,28\n",
        )
        .unwrap();
        std::fs::write(&output, "old").unwrap();
        let e = run_to_file(&input, &output, &table1()).unwrap_err();
        assert!(
            matches!(
                e,
                LogError::NotANumber {
                    line: 2,
                    index: 3,
                    ..
                }
            ),
            "{e}"
        );
        assert_eq!(std::fs::read_to_string(&output).unwrap(), "old");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
        let e = run_to_file(&dir.path().join("missing.csv"), &output, &table1()).unwrap_err();
        assert!(matches!(e, LogError::Read { .. }));
    }

    fn display_of(x: f64) -> String {
        let mut b = Vec::new();
        push_f64(&mut b, &mut ryu::Buffer::new(), x).unwrap();
        String::from_utf8(b).unwrap()
    }

    #[test]
    fn push_f64_writes_what_display_writes() {
        let specials = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1,
            0.004,
            6.18,
            1500.0,
            1e15,
            1e16,
            1e17,
            1e21,
            1e22,
            1e-5,
            1e-7,
            1.234_567_890_123_456_8e17,
            0.000012345,
            f64::MAX,
            f64::MIN,
            f64::MIN_POSITIVE,
            f64::EPSILON,
            5e-324,
            -5e-324,
            f64::from_bits(0x000F_FFFF_FFFF_FFFF),
            f64::from_bits(0x4340_0000_0000_0001),
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for x in specials {
            assert_eq!(display_of(x), format!("{x}"), "{x:e}");
        }
        for k in 0..100_000 {
            let t = k as f64 * 0.004;
            assert_eq!(display_of(t), format!("{t}"));
        }
        for e in -330..310 {
            for m in [1.0, 2.5, 9.999, 7.0] {
                let x = m * 10f64.powi(e);
                assert_eq!(display_of(x), format!("{x}"), "{x:e}");
            }
        }
        // Exact ties between two shortest candidates (`...562.25`), where
        // Ryu rounds to even and `{}` does not.
        for bits in [
            0x4317_9085_685d_83c9_u64,
            0x4340_0000_0000_0001,
            0x4350_0000_0000_0003,
        ] {
            let x = f64::from_bits(bits);
            assert_eq!(display_of(x), format!("{x}"), "{bits:#x}");
            assert_eq!(display_of(-x), format!("{}", -x), "{bits:#x}");
        }
        // Random values from 2^48 to 2^62, where the exact value has few
        // decimals and ties are common.
        let mut bits = 0x2545_F491_4F6C_DD1D_u64;
        let mut ties = 0;
        for _ in 0..300_000 {
            bits ^= bits << 13;
            bits ^= bits >> 7;
            bits ^= bits << 17;
            let exponent = 1023 + 48 + (bits >> 60) % 14;
            let x = f64::from_bits((exponent << 52) | (bits & ((1 << 52) - 1)));
            assert_eq!(display_of(x), format!("{x}"), "{x:e}");
            // A tie: Ryu's digits differ from those of `{}`.
            let digits = |t: &str| -> String {
                let m = t.split('e').next().unwrap_or("");
                m.replace('.', "").trim_matches('0').to_string()
            };
            ties +=
                usize::from(digits(ryu::Buffer::new().format_finite(x)) != digits(&format!("{x}")));
        }
        assert!(ties > 100, "only {ties} ties exercised");
        // Random bit patterns: every exponent, subnormals included.
        let mut bits = 0x9E37_79B9_7F4A_7C15_u64;
        for _ in 0..1_000_000 {
            bits ^= bits << 13;
            bits ^= bits >> 7;
            bits ^= bits << 17;
            let x = f64::from_bits(bits);
            assert_eq!(display_of(x), format!("{x}"), "{bits:#x}");
        }
    }

    #[test]
    fn push_u16_digits() {
        for n in [0u16, 7, 10, 40, 999, 65535] {
            let mut b = Vec::new();
            push_u16(&mut b, n);
            assert_eq!(b, n.to_string().as_bytes());
        }
    }
}
