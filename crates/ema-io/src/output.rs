//! Output files of a run: the time series (Parquet or CSV) and
//! `summary.json`. Every file is written atomically ([`crate::fsio`]).

use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use arrow_array::{
    ArrayRef, BooleanArray, Float64Array, RecordBatch, StringArray, UInt32Array, UInt64Array,
};
use arrow_schema::{DataType, Field, Schema};
use ema_sim::{
    CommandProfile, EnergyLedger, Fault, FaultSchedule, Fidelity, FirstFlag, RunStats, SimResult,
    Timeseries,
};
use parquet::arrow::ArrowWriter;
use parquet::basic::Compression;
use parquet::file::properties::WriterProperties;
use serde::Serialize;

use crate::fsio::{FileError, write_atomic};

/// Why an output file could not be written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OutputError {
    /// Writing the file failed.
    #[error(transparent)]
    File(#[from] FileError),
    /// The time series' columns do not all have the same length.
    #[error("column `{column}` has {len} rows where `time_s` has {expected}")]
    Shape {
        /// The column.
        column: String,
        /// Its length.
        len: usize,
        /// The length of `time_s`.
        expected: usize,
    },
    /// Arrow or Parquet refused the data.
    #[error("parquet encoding: {0}")]
    Parquet(String),
    /// The summary could not be encoded.
    #[error("summary encoding")]
    Json(#[from] serde_json::Error),
}

/// The on-disk format of a time series.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// Apache Parquet, Snappy-compressed.
    Parquet,
    /// Comma-separated values with a header.
    Csv,
}

impl Format {
    /// The time-series file name in an output directory.
    pub fn file_name(self) -> &'static str {
        match self {
            Format::Parquet => "timeseries.parquet",
            Format::Csv => "timeseries.csv",
        }
    }
}

/// The summary's file name in an output directory.
pub const SUMMARY_FILE: &str = "summary.json";

/// Every file one run may write into `dir`, whatever its format: both
/// time-series files and the summary. (What a run writes, and how a new run
/// replaces an earlier one's files: [`crate::rundir`], [`crate::outdir`].)
pub fn run_files(dir: &Path) -> [PathBuf; 3] {
    [
        dir.join(Format::Parquet.file_name()),
        dir.join(Format::Csv.file_name()),
        dir.join(SUMMARY_FILE),
    ]
}

/// One column of a time series, borrowed (a text column is built for the
/// file: few distinct values, each row an index into them).
#[derive(Debug, Clone, PartialEq)]
pub enum Column<'a> {
    /// A float column.
    F64(&'a [f64]),
    /// A counter column.
    U32(&'a [u32]),
    /// A flag column.
    Bool(&'a [bool]),
    /// A text column: the distinct values, and each row's index into them.
    Text(Vec<String>, Vec<u32>),
}

impl Column<'_> {
    /// Number of rows.
    pub fn len(&self) -> usize {
        match self {
            Column::F64(v) => v.len(),
            Column::U32(v) => v.len(),
            Column::Bool(v) => v.len(),
            Column::Text(_, rows) => rows.len(),
        }
    }

    /// True when the column has no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The columns of a time series in file order: the plant and sensor
/// columns that come first (`SampleSeries::HEAD`, the columns
/// `ema simulate` promises), each monitor's columns as `ema monitor` writes
/// them (signals, `u`, `count`, `flag`, prefixed with its name), then the
/// other plant and sensor columns (`SampleSeries::TAIL`).
pub fn columns(ts: &Timeseries) -> Vec<(String, Column<'_>)> {
    let mut cols: Vec<(String, Column<'_>)> = ts
        .samples
        .head()
        .into_iter()
        .map(|(n, v)| (n.to_string(), Column::F64(v)))
        .collect();
    for m in &ts.monitors {
        for (suffix, v) in &m.signals {
            cols.push((format!("{}_{suffix}", m.name), Column::F64(v)));
        }
        cols.push((format!("{}_u", m.name), Column::F64(&m.u)));
        cols.push((format!("{}_count", m.name), Column::U32(&m.count)));
        cols.push((format!("{}_flag", m.name), Column::Bool(&m.flag)));
    }
    let (modes, isolations) = mode_columns(ts);
    cols.push(("mode".to_string(), modes));
    cols.push(("isolation".to_string(), isolations));
    cols.extend(
        ts.samples
            .tail()
            .into_iter()
            .map(|(n, v)| (n.to_string(), Column::F64(v))),
    );
    cols
}

/// The `mode` and `isolation` columns of each row, from the series' mode
/// changes ([`Timeseries::modes`]).
fn mode_columns(ts: &Timeseries) -> (Column<'static>, Column<'static>) {
    let mut mode_values: Vec<String> = Vec::new();
    let mut iso_values: Vec<String> = Vec::new();
    let index = |values: &mut Vec<String>, v: String| -> u32 {
        match values.iter().position(|x| *x == v) {
            Some(i) => i as u32,
            None => {
                values.push(v);
                (values.len() - 1) as u32
            }
        }
    };
    let mut mode_rows = Vec::with_capacity(ts.len());
    let mut iso_rows = Vec::with_capacity(ts.len());
    let mut last: Option<(ema_monitor::Mode, ema_monitor::Isolation, u32, u32)> = None;
    for (mode, iso) in ts.modes() {
        let (m, i) = match last {
            Some((lm, li, m, i)) if lm == mode && li == iso => (m, i),
            _ => {
                let m = index(&mut mode_values, mode.name().to_string());
                let i = index(&mut iso_values, ema_sim::isolation_spec(&iso));
                last = Some((mode, iso, m, i));
                (m, i)
            }
        };
        mode_rows.push(m);
        iso_rows.push(i);
    }
    (
        Column::Text(mode_values, mode_rows),
        Column::Text(iso_values, iso_rows),
    )
}

/// The columns, checked to have the same number of rows.
fn checked_columns(ts: &Timeseries) -> Result<Vec<(String, Column<'_>)>, OutputError> {
    let cols = columns(ts);
    let expected = ts.samples.time_s.len();
    for (name, c) in &cols {
        if c.len() != expected {
            return Err(OutputError::Shape {
                column: name.clone(),
                len: c.len(),
                expected,
            });
        }
    }
    Ok(cols)
}

/// The time series as an Arrow record batch (Float64, UInt32 counters,
/// Boolean flags; no nulls).
pub fn to_record_batch(ts: &Timeseries) -> Result<RecordBatch, OutputError> {
    let cols = checked_columns(ts)?;
    let mut fields = Vec::with_capacity(cols.len());
    let mut arrays: Vec<ArrayRef> = Vec::with_capacity(cols.len());
    for (name, c) in cols {
        let (ty, array): (DataType, ArrayRef) = match c {
            Column::F64(v) => (DataType::Float64, Arc::new(Float64Array::from(v.to_vec()))),
            Column::U32(v) => (DataType::UInt32, Arc::new(UInt32Array::from(v.to_vec()))),
            Column::Bool(v) => (DataType::Boolean, Arc::new(BooleanArray::from(v.to_vec()))),
            Column::Text(values, rows) => (
                DataType::Utf8,
                Arc::new(StringArray::from_iter_values(
                    rows.iter().map(|&i| values[i as usize].as_str()),
                )),
            ),
        };
        fields.push(Field::new(name, ty, false));
        arrays.push(array);
    }
    RecordBatch::try_new(Arc::new(Schema::new(fields)), arrays)
        .map_err(|e| OutputError::Parquet(e.to_string()))
}

/// The time series encoded as a Parquet file, in memory.
pub fn parquet_bytes(ts: &Timeseries) -> Result<Vec<u8>, OutputError> {
    let batch = to_record_batch(ts)?;
    let props = WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .set_created_by(format!("ema {}", env!("CARGO_PKG_VERSION")))
        .build();
    let pq = |e: parquet::errors::ParquetError| OutputError::Parquet(e.to_string());
    let mut buf = Vec::new();
    let mut writer = ArrowWriter::try_new(&mut buf, batch.schema(), Some(props)).map_err(pq)?;
    writer.write(&batch).map_err(pq)?;
    writer.close().map_err(pq)?;
    Ok(buf)
}

/// A column of a table of records (a campaign's runs, one row each).
#[derive(Debug, Clone, PartialEq)]
pub enum TableColumn {
    /// A float column; `None` is null.
    F64(Vec<Option<f64>>),
    /// An index or seed column.
    U64(Vec<u64>),
    /// A text column.
    Text(Vec<String>),
    /// A flag column.
    Bool(Vec<bool>),
}

/// A table of records encoded as a Parquet file, in memory (float columns
/// nullable, the others not).
pub fn table_parquet(cols: Vec<(String, TableColumn)>) -> Result<Vec<u8>, OutputError> {
    let mut fields = Vec::with_capacity(cols.len());
    let mut arrays: Vec<ArrayRef> = Vec::with_capacity(cols.len());
    for (name, c) in cols {
        let (ty, nullable, array): (DataType, bool, ArrayRef) = match c {
            TableColumn::F64(v) => (DataType::Float64, true, Arc::new(Float64Array::from(v))),
            TableColumn::U64(v) => (DataType::UInt64, false, Arc::new(UInt64Array::from(v))),
            TableColumn::Text(v) => (DataType::Utf8, false, Arc::new(StringArray::from(v))),
            TableColumn::Bool(v) => (DataType::Boolean, false, Arc::new(BooleanArray::from(v))),
        };
        fields.push(Field::new(name, ty, nullable));
        arrays.push(array);
    }
    let pq = |e: parquet::errors::ParquetError| OutputError::Parquet(e.to_string());
    let batch = RecordBatch::try_new(Arc::new(Schema::new(fields)), arrays)
        .map_err(|e| OutputError::Parquet(e.to_string()))?;
    let props = WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .set_created_by(format!("ema {}", env!("CARGO_PKG_VERSION")))
        .build();
    let mut buf = Vec::new();
    let mut writer = ArrowWriter::try_new(&mut buf, batch.schema(), Some(props)).map_err(pq)?;
    writer.write(&batch).map_err(pq)?;
    writer.close().map_err(pq)?;
    Ok(buf)
}

/// The time series as a record batch with a first column `run` (every row
/// `run`): one run of a campaign's file of kept series.
pub fn run_batch(ts: &Timeseries, run: u64) -> Result<RecordBatch, OutputError> {
    let b = to_record_batch(ts)?;
    let mut fields: Vec<Field> = vec![Field::new("run", DataType::UInt64, false)];
    fields.extend(b.schema().fields().iter().map(|f| f.as_ref().clone()));
    let mut arrays: Vec<ArrayRef> = vec![Arc::new(UInt64Array::from(vec![run; b.num_rows()]))];
    arrays.extend(b.columns().iter().cloned());
    RecordBatch::try_new(Arc::new(Schema::new(fields)), arrays)
        .map_err(|e| OutputError::Parquet(e.to_string()))
}

/// Record batches of one schema as a Parquet file, in memory (none: a file
/// of the one column `run` and no row).
pub fn batches_parquet(batches: &[RecordBatch]) -> Result<Vec<u8>, OutputError> {
    let pq = |e: parquet::errors::ParquetError| OutputError::Parquet(e.to_string());
    let schema = batches.first().map_or_else(
        || {
            Arc::new(Schema::new(vec![Field::new(
                "run",
                DataType::UInt64,
                false,
            )]))
        },
        RecordBatch::schema,
    );
    let props = WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .set_created_by(format!("ema {}", env!("CARGO_PKG_VERSION")))
        .build();
    let mut buf = Vec::new();
    let mut writer = ArrowWriter::try_new(&mut buf, schema, Some(props)).map_err(pq)?;
    for b in batches {
        writer.write(b).map_err(pq)?;
    }
    writer.close().map_err(pq)?;
    Ok(buf)
}

/// The record batches of a Parquet file's bytes.
pub fn parquet_batches(bytes: Vec<u8>) -> Result<Vec<RecordBatch>, OutputError> {
    parquet_table(bytes).map(|(_, batches)| batches)
}

/// The schema and the record batches of a Parquet file's bytes (the schema
/// even of a file without rows).
pub fn parquet_table(
    bytes: Vec<u8>,
) -> Result<(arrow_schema::SchemaRef, Vec<RecordBatch>), OutputError> {
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
    let pq = |e: parquet::errors::ParquetError| OutputError::Parquet(e.to_string());
    // The parquet crate panics on some damaged files (a negative column
    // length in a footer): a damaged file is an error like any other.
    std::panic::catch_unwind(move || {
        let builder =
            ParquetRecordBatchReaderBuilder::try_new(bytes::Bytes::from(bytes)).map_err(pq)?;
        let schema = builder.schema().clone();
        let batches = builder
            .build()
            .map_err(pq)?
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| OutputError::Parquet(e.to_string()))?;
        Ok((schema, batches))
    })
    .unwrap_or_else(|_| {
        Err(OutputError::Parquet(
            "the file is damaged (its reader gave up)".to_string(),
        ))
    })
}

/// Writes the time series to `path` as Parquet, atomically.
pub fn write_parquet(path: &Path, ts: &Timeseries) -> Result<(), OutputError> {
    let bytes = parquet_bytes(ts)?;
    write_atomic(path, |w| w.write_all(&bytes))?;
    Ok(())
}

fn csv_rows(w: &mut dyn Write, cols: &[(String, Column<'_>)], rows: usize) -> io::Result<()> {
    let header: Vec<&str> = cols.iter().map(|(n, _)| n.as_str()).collect();
    writeln!(w, "{}", header.join(","))?;
    for i in 0..rows {
        for (j, (_, c)) in cols.iter().enumerate() {
            if j > 0 {
                w.write_all(b",")?;
            }
            match c {
                Column::F64(v) => write!(w, "{}", v[i])?,
                Column::U32(v) => write!(w, "{}", v[i])?,
                Column::Bool(v) => w.write_all(if v[i] { b"1" } else { b"0" })?,
                Column::Text(values, rows) => w.write_all(values[rows[i] as usize].as_bytes())?,
            }
        }
        w.write_all(b"\n")?;
    }
    Ok(())
}

/// Writes the time series to `path` as CSV, atomically: a header of column
/// names, then one line per row; floats in Rust's shortest round-trip form,
/// flags 0/1.
pub fn write_csv(path: &Path, ts: &Timeseries) -> Result<(), OutputError> {
    let csv = csv_encoder(ts)?;
    write_atomic(path, csv)?;
    Ok(())
}

/// The time series' CSV file (as [`write_csv`] writes it), checked: a
/// function that writes it to any writer.
pub fn csv_encoder(
    ts: &Timeseries,
) -> Result<impl FnOnce(&mut dyn Write) -> io::Result<()> + '_, OutputError> {
    let cols = checked_columns(ts)?;
    Ok(move |w: &mut dyn Write| csv_rows(w, &cols, ts.len()))
}

/// Writes the time series to `path` in `format`, atomically.
pub fn write_timeseries(path: &Path, ts: &Timeseries, format: Format) -> Result<(), OutputError> {
    match format {
        Format::Parquet => write_parquet(path, ts),
        Format::Csv => write_csv(path, ts),
    }
}

/// A fault of the schedule with its specification.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FaultEntry {
    /// The specification (`open_coil:a@10.4`).
    pub spec: String,
    /// The fault.
    #[serde(flatten)]
    pub fault: Fault,
    /// Whether it fell within the run and changed something (a fault
    /// scheduled at or after the end of the run, or one that repeats an
    /// earlier one and so changes nothing, is listed, and not injected).
    pub injected: bool,
}

/// First flag time of each monitor, s (`null` when it did not rise), as
/// `<name>_s` in the lane's order (`olm_s`, `ilm_s`).
pub fn first_flags_json(flags: &[FirstFlag]) -> serde_json::Map<String, serde_json::Value> {
    flags
        .iter()
        .map(|f| (format!("{}_s", f.monitor), serde_json::json!(f.time_s)))
        .collect()
}

/// The content of `summary.json`: everything needed to know what a run
/// was and what it gave.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// The `ema` version that wrote it.
    pub ema_version: String,
    /// The test case preset, if one was used.
    pub case: Option<String>,
    /// The profile: `trainer` or the CSV file given.
    pub profile: String,
    /// Start times of the profile's manoeuvres, s.
    pub manoeuvre_starts_s: Vec<f64>,
    /// Simulated duration, s.
    pub duration_s: f64,
    /// The drive fidelity.
    pub fidelity: Fidelity,
    /// The seed of every random draw.
    pub seed: u64,
    /// The plant, control and monitor parameters as they were used.
    pub configuration: serde_json::Value,
    /// The text of the `--config` file as it was read (`null` without one):
    /// with the case, faults, profile, duration, fidelity and seed above,
    /// everything needed to run it again.
    pub config_toml: Option<String>,
    /// The fault schedule, in order of injection.
    pub faults: Vec<FaultEntry>,
    /// First flag time of each monitor, s: `<name>_s`, `null` when it did
    /// not rise ([`first_flags_json`]).
    pub first_flag: serde_json::Map<String, serde_json::Value>,
    /// The MON lane's mode changes, in time order: `{time_s, mode,
    /// isolation}`, the isolation in `--fault` syntax without times
    /// (`open_coil:b`; several joined by `+`; empty while none).
    pub mode_changes: Vec<ema_sim::ModeChange>,
    /// Wall time of the simulation, s.
    pub wall_s: f64,
    /// Simulated time over wall time.
    pub real_time_factor: f64,
    /// The run statistics as the simulation reported them.
    pub run: RunStats,
    /// The energy ledger over the run (each term in J, and the residual).
    pub energy_j: EnergyLedger,
}

/// What a run was, for its [`Summary`].
#[derive(Debug, Clone, Copy)]
pub struct RunDescription<'a> {
    /// The test case preset's name, if one was used.
    pub case: Option<&'a str>,
    /// `trainer` or the profile file.
    pub profile_name: &'a str,
    /// The profile.
    pub profile: &'a CommandProfile,
    /// Simulated duration, s.
    pub duration_s: f64,
    /// The drive fidelity.
    pub fidelity: Fidelity,
    /// The seed.
    pub seed: u64,
    /// The parameters as used.
    pub configuration: &'a serde_json::Value,
    /// The `--config` file's text, if one was given.
    pub config_toml: Option<&'a str>,
    /// The fault schedule.
    pub faults: &'a FaultSchedule,
}

impl Summary {
    /// The summary of a finished run.
    pub fn new<R>(run: &RunDescription<'_>, result: &SimResult<R>) -> Self {
        Summary {
            ema_version: env!("CARGO_PKG_VERSION").to_string(),
            case: run.case.map(str::to_string),
            profile: run.profile_name.to_string(),
            manoeuvre_starts_s: run.profile.manoeuvre_starts_s.clone(),
            duration_s: run.duration_s,
            fidelity: run.fidelity,
            seed: run.seed,
            configuration: run.configuration.clone(),
            config_toml: run.config_toml.map(str::to_string),
            faults: run
                .faults
                .faults()
                .iter()
                .enumerate()
                .map(|(i, f)| FaultEntry {
                    spec: f.to_string(),
                    fault: *f,
                    injected: f.time_s < run.duration_s && !run.faults.is_repeat(i),
                })
                .collect(),
            first_flag: first_flags_json(&result.first_flags),
            mode_changes: result.mode_changes.clone(),
            wall_s: result.stats.wall_s,
            real_time_factor: result.stats.real_time_factor,
            run: result.stats,
            energy_j: result.energy,
        }
    }
}

/// Writes `summary.json` (pretty-printed), atomically.
pub fn write_summary(path: &Path, summary: &Summary) -> Result<(), OutputError> {
    let text = serde_json::to_string_pretty(summary)?;
    write_atomic(path, |w| {
        w.write_all(text.as_bytes())?;
        w.write_all(b"\n")
    })?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_damaged_parquet_file_is_an_error_not_a_panic() {
        let bytes = table_parquet(vec![
            (
                "x".to_string(),
                TableColumn::F64(vec![Some(1.0), None, Some(3.0)]),
            ),
            ("n".to_string(), TableColumn::U64(vec![1, 2, 3])),
        ])
        .unwrap();
        let (schema, batches) = parquet_table(bytes.clone()).unwrap();
        assert_eq!(schema.fields().len(), 2);
        assert_eq!(batches[0].num_rows(), 3);
        // Every byte of the footer set to each of a few values: each read
        // gives a table or an error, never a panic out of the reader.
        let footer = bytes.len().saturating_sub(300);
        for at in footer..bytes.len() - 8 {
            for v in [0u8, 0x7f, 0x80, 0xff] {
                let mut damaged = bytes.clone();
                damaged[at] = v;
                let _ = parquet_table(damaged);
            }
        }
        assert!(parquet_table(vec![0; 16]).is_err());
    }
    use arrow_array::Array;
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

    fn synthetic(n: usize) -> Timeseries {
        let f = |k: f64| -> Vec<f64> { (0..n).map(|i| (i as f64 * 0.1 + k).sin() / 3.0).collect() };
        let names: Vec<&str> = ema_sim::SampleSeries::HEAD
            .iter()
            .chain(ema_sim::SampleSeries::TAIL)
            .copied()
            .collect();
        let mut ts = Timeseries::zeros(n, 0.004, &ema_sim::MonitorSetup::table1().info());
        for (k, m) in ts.monitors.iter_mut().enumerate() {
            let k = k as f64;
            if let Some(signal) = m.signals.first_mut() {
                signal.1 = f(1.1 + k * 0.2);
            }
            m.u = f(1.2 + k * 0.2);
            m.count = (0..n as u32)
                .map(|i| (i * (1 + 6 * k as u32)) % 41)
                .collect();
            m.flag = (0..n)
                .map(|i| if k == 0.0 { i > n / 2 } else { i % 3 == 0 })
                .collect();
        }
        for (k, name) in names.iter().enumerate().filter(|(_, n)| **n != "time_s") {
            *ts.samples.column_mut(name).expect("a column") = f(k as f64 * 0.1);
        }
        ts.mode_changes = vec![
            ema_sim::ModeChange {
                time_s: 0.004,
                mode: ema_monitor::Mode::FailOperative,
                isolation: ema_monitor::Isolation {
                    open_coil: [true, false, false],
                    ..ema_monitor::Isolation::NONE
                },
            },
            ema_sim::ModeChange {
                time_s: 0.012,
                mode: ema_monitor::Mode::FailSafe,
                isolation: ema_monitor::Isolation {
                    open_coil: [true, false, false],
                    short_coil: [false, false, true],
                    ..ema_monitor::Isolation::NONE
                },
            },
        ];
        // Values that must survive: a bad sample's residual, tiny and huge numbers.
        ts.monitors[0].u[1] = f64::NAN;
        ts.monitors[1].u[2] = f64::INFINITY;
        ts.samples.i_a_a[3] = 1e-300;
        ts.samples.i_b_a[3] = -1.234_567_890_123_456_7e200;
        ts.samples.theta_demand_rad[4] = 0.1 + 0.2;
        ts
    }

    const EXPECTED_HEADER: &str = "time_s,theta_demand_rad,theta_surface_rad,theta_rvdt1_rad,theta_rvdt2_rad,motor_speed_rad_s,\
i_a_a,i_b_a,i_c_a,supply_voltage_v,hinge_moment_nm,olm_theta_rad,olm_u,olm_count,olm_flag,\
ilm_theta_rad,ilm_u,ilm_count,ilm_flag,coil_u,coil_count,coil_flag,xcurrent_di_a_a,\
xcurrent_di_b_a,xcurrent_di_c_a,xcurrent_fresh,xcurrent_u,xcurrent_count,xcurrent_flag,\
transducer_rvdt1_sum_v,transducer_rvdt2_sum_v,transducer_resolver_sc,transducer_u,\
transducer_count,transducer_flag,xposition_theta1_rad,xposition_theta2_rad,\
xposition_theta_ref_rad,xposition_anchored,xposition_u,xposition_count,xposition_flag,\
supply_gain,supply_u,supply_count,supply_flag,psutemp_model_c,psutemp_fast_c,psutemp_u,\
psutemp_count,psutemp_flag,watchdog_u,watchdog_count,watchdog_flag,vdemand_u,vdemand_count,\
vdemand_flag,jam_u,jam_count,jam_flag,mode,isolation,theta_lever_rad,cs_a1_a,cs_b1_a,cs_c1_a,\
resolver_rad,i_a_demand_a,i_b_demand_a,i_c_demand_a,v_a_demand_v,v_b_demand_v,v_c_demand_v,\
cs_a2_a,cs_b2_a,cs_c2_a,vs_a_v,vs_b_v,vs_c_v,ts_c,rvdt2_va_v,rvdt2_vb_v,link_seq,link_con_alive,\
link_cs_a1_a,link_cs_b1_a,link_cs_c1_a,link_rvdt1_va_v,link_rvdt1_vb_v,link_resolver_sin,\
link_resolver_cos";

    /// Bitwise equality of float columns (NaN included).
    fn same_bits(a: &[f64], b: &[f64]) -> bool {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
    }

    #[test]
    fn parquet_reads_back_bit_identical() {
        let ts = synthetic(1234);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("timeseries.parquet");
        write_parquet(&path, &ts).unwrap();
        let file = std::fs::File::open(&path).unwrap();
        let reader = ParquetRecordBatchReaderBuilder::try_new(file)
            .unwrap()
            .build()
            .unwrap();
        let batches: Vec<RecordBatch> = reader.map(|b| b.unwrap()).collect();
        let batch = arrow_select_concat(&batches);
        let names: Vec<String> = batch
            .schema()
            .fields()
            .iter()
            .map(|f| f.name().clone())
            .collect();
        assert_eq!(names.join(","), EXPECTED_HEADER);
        assert_eq!(batch.num_rows(), ts.len());
        for (name, col) in columns(&ts) {
            let array = batch.column_by_name(&name).unwrap();
            assert_eq!(array.null_count(), 0);
            match col {
                Column::F64(v) => {
                    let a = array.as_any().downcast_ref::<Float64Array>().unwrap();
                    assert!(same_bits(a.values(), v), "{name}");
                }
                Column::U32(v) => {
                    let a = array.as_any().downcast_ref::<UInt32Array>().unwrap();
                    assert_eq!(a.values().as_ref(), v, "{name}");
                }
                Column::Bool(v) => {
                    let a = array.as_any().downcast_ref::<BooleanArray>().unwrap();
                    let got: Vec<bool> = (0..a.len()).map(|i| a.value(i)).collect();
                    assert_eq!(got, v, "{name}");
                }
                Column::Text(values, rows) => {
                    let a = array.as_any().downcast_ref::<StringArray>().unwrap();
                    for (k, &r) in rows.iter().enumerate() {
                        assert_eq!(a.value(k), values[r as usize], "{name}");
                    }
                }
            }
        }
    }

    /// The reader may split a file in several batches; join them per column.
    fn arrow_select_concat(batches: &[RecordBatch]) -> RecordBatch {
        if batches.len() == 1 {
            return batches[0].clone();
        }
        let schema = batches[0].schema();
        let mut arrays: Vec<ArrayRef> = Vec::new();
        for (j, f) in schema.fields().iter().enumerate() {
            let a: ArrayRef = match f.data_type() {
                DataType::Float64 => Arc::new(Float64Array::from_iter_values(
                    batches.iter().flat_map(|b| {
                        let c = b.column(j).as_any().downcast_ref::<Float64Array>().unwrap();
                        c.values().to_vec()
                    }),
                )),
                DataType::UInt32 => Arc::new(UInt32Array::from_iter_values(
                    batches.iter().flat_map(|b| {
                        let c = b.column(j).as_any().downcast_ref::<UInt32Array>().unwrap();
                        c.values().to_vec()
                    }),
                )),
                DataType::Utf8 => Arc::new(StringArray::from_iter_values(batches.iter().flat_map(
                    |b| {
                        let c = b.column(j).as_any().downcast_ref::<StringArray>().unwrap();
                        (0..c.len())
                            .map(|i| c.value(i).to_string())
                            .collect::<Vec<_>>()
                    },
                ))),
                _ => Arc::new(BooleanArray::from(
                    batches
                        .iter()
                        .flat_map(|b| {
                            let c = b.column(j).as_any().downcast_ref::<BooleanArray>().unwrap();
                            (0..c.len()).map(|i| c.value(i)).collect::<Vec<_>>()
                        })
                        .collect::<Vec<bool>>(),
                )),
            };
            arrays.push(a);
        }
        RecordBatch::try_new(schema, arrays).unwrap()
    }

    #[test]
    fn csv_round_trips() {
        let ts = synthetic(500);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("timeseries.csv");
        write_csv(&path, &ts).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some(EXPECTED_HEADER));
        let cols = columns(&ts);
        let mut n = 0;
        for (i, line) in lines.enumerate() {
            let fields: Vec<&str> = line.split(',').collect();
            assert_eq!(fields.len(), cols.len());
            for ((name, c), s) in cols.iter().zip(&fields) {
                match c {
                    Column::F64(v) => {
                        let x: f64 = s.parse().unwrap();
                        assert_eq!(x.to_bits(), v[i].to_bits(), "{name} row {i}: {s}");
                    }
                    Column::U32(v) => assert_eq!(s.parse::<u32>().unwrap(), v[i]),
                    Column::Bool(v) => assert_eq!(*s, if v[i] { "1" } else { "0" }),
                    Column::Text(values, rows) => assert_eq!(*s, values[rows[i] as usize]),
                }
            }
            n += 1;
        }
        assert_eq!(n, ts.len());
    }

    #[test]
    fn ragged_series_is_refused() {
        let mut ts = synthetic(10);
        ts.samples.hinge_moment_nm.pop();
        let e = to_record_batch(&ts).unwrap_err().to_string();
        assert_eq!(
            e,
            "column `hinge_moment_nm` has 9 rows where `time_s` has 10"
        );
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.csv");
        assert!(write_csv(&path, &ts).is_err());
        assert!(!path.exists());
    }

    #[test]
    fn summary_json_has_the_promised_keys() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("summary.json");
        let fault: Fault = "open_coil:a@10.4".parse().unwrap();
        let s = Summary {
            ema_version: "0.1.0".into(),
            case: Some("fm1".into()),
            profile: "trainer".into(),
            manoeuvre_starts_s: vec![0.0, 10.4, 20.8],
            duration_s: 31.2,
            fidelity: Fidelity::Averaged,
            seed: 7,
            configuration: serde_json::json!({"monitor": {"lat": 40}}),
            config_toml: Some("[monitor]\nlat = 40\n".into()),
            faults: vec![FaultEntry {
                spec: "open_coil:a@10.4".into(),
                fault,
                injected: true,
            }],
            first_flag: first_flags_json(&[
                FirstFlag {
                    monitor: "olm",
                    label: "OLM",
                    time_s: None,
                },
                FirstFlag {
                    monitor: "ilm",
                    label: "ILM",
                    time_s: Some(21.8),
                },
            ]),
            mode_changes: vec![ema_sim::ModeChange {
                time_s: 10.488,
                mode: ema_monitor::Mode::FailOperative,
                isolation: ema_monitor::Isolation {
                    short_coil: [false, true, false],
                    ..ema_monitor::Isolation::NONE
                },
            }],
            wall_s: 0.5,
            real_time_factor: 62.4,
            run: RunStats::default(),
            energy_j: EnergyLedger {
                supply_j: 10.0,
                residual_j: 0.01,
                ..EnergyLedger::default()
            },
        };
        write_summary(&path, &s).unwrap();
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        assert_eq!(v["seed"], 7);
        assert_eq!(v["fidelity"], "averaged");
        assert_eq!(v["faults"][0]["spec"], "open_coil:a@10.4");
        assert_eq!(v["faults"][0]["kind"], "open_coil");
        assert_eq!(v["faults"][0]["injected"], true);
        assert_eq!(v["config_toml"], "[monitor]\nlat = 40\n");
        assert_eq!(v["faults"][0]["phase"], "a");
        assert_eq!(v["faults"][0]["time_s"], 10.4);
        assert!(v["first_flag"]["olm_s"].is_null());
        assert_eq!(
            v["mode_changes"][0],
            serde_json::json!({"time_s": 10.488, "mode": "fail_operative", "isolation": "short_coil:b"})
        );
        assert_eq!(v["first_flag"]["ilm_s"], 21.8);
        assert_eq!(v["energy_j"]["supply_j"], 10.0);
        assert_eq!(v["energy_j"]["residual_j"], 0.01);
        assert_eq!(v["configuration"]["monitor"]["lat"], 40);
        assert_eq!(v["real_time_factor"], 62.4);
    }
}
