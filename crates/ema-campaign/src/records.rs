//! The runs of a Monte Carlo campaign as a table: `runs.csv` and
//! `runs.parquet` (one row a run), and back.
//!
//! The columns ([`Layout::header`]): `run`, `seed`, `class`, `fault`,
//! `fault_time_s`, one `d_<name>` per dispersed value (its deviation), for
//! each monitor `<m>_flag_s`, `<m>_latency_s`, `<m>_peak_u_pre`,
//! `<m>_peak_count_pre`, and for each detector `<m>_u_quiet_pre`,
//! `<m>_u_quiet`, `<m>_u_quiet_window`; then `isolated_as`,
//! `isolation_latency_s`, `final_mode`, `met` and `command`. No
//! wall-clock column: the same campaign writes the same bytes.
//!
//! A number is written as the shortest text that reads back as the same
//! `f64` (`inf` for infinity; empty for none), so a table read back
//! ([`Layout::parse_csv`]: what `--resume` and `--merge` do) is the
//! records exactly, and a merged campaign's files equal a single run's.

use ema_io::output::{OutputError, TableColumn, table_parquet};

use crate::montecarlo::{MonitorMeta, MonitorRecord, RunRecord, Thresholds, num};

/// The columns of a campaign's table: its dispersed values and monitors.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// The dispersed values' names.
    pub draws: Vec<String>,
    /// The monitors' names and whether each is a detector.
    pub monitors: Vec<(String, bool)>,
}

impl Layout {
    /// The layout of a campaign with the dispersed values `draws` and the
    /// monitors `infos`.
    pub fn new(draws: Vec<String>, infos: &[MonitorMeta]) -> Self {
        Self {
            draws,
            monitors: infos.iter().map(|m| (m.name.clone(), m.detector)).collect(),
        }
    }

    /// The column names, in order.
    pub fn header(&self) -> Vec<String> {
        let mut h: Vec<String> = ["run", "seed", "class", "fault", "fault_time_s"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        h.extend(self.draws.iter().map(|d| format!("d_{d}")));
        for (m, det) in &self.monitors {
            for s in ["flag_s", "latency_s", "peak_u_pre", "peak_count_pre"] {
                h.push(format!("{m}_{s}"));
            }
            if *det {
                for s in ["u_quiet_pre", "u_quiet", "u_quiet_window"] {
                    h.push(format!("{m}_{s}"));
                }
            }
        }
        for s in [
            "isolated_as",
            "isolation_latency_s",
            "final_mode",
            "met",
            "command",
        ] {
            h.push(s.to_string());
        }
        h
    }

    /// A record's cells, in [`Layout::header`] order.
    pub fn row(&self, r: &RunRecord) -> Vec<String> {
        let mut v = vec![
            r.index.to_string(),
            r.seed.to_string(),
            r.class.clone(),
            r.fault.clone(),
            num(r.fault_time_s),
        ];
        v.extend(r.dispersed.iter().map(|&x| num(Some(x))));
        for ((_, det), m) in self.monitors.iter().zip(&r.monitors) {
            v.push(num(m.flag_s));
            v.push(num(m.latency_s));
            v.push(num(Some(m.peak_u_pre)));
            v.push(m.peak_count_pre.to_string());
            if *det {
                let t = m.thresholds;
                v.push(num(t.map(|t| t.quiet_pre)));
                v.push(num(t.map(|t| t.quiet)));
                v.push(num(t.map(|t| t.quiet_window)));
            }
        }
        v.push(r.isolated_as.clone());
        v.push(num(r.isolation_latency_s));
        v.push(r.final_mode.clone());
        v.push(r.met.to_string());
        v.push(r.command.clone());
        v
    }

    /// The records as CSV text, with the header.
    pub fn csv(&self, records: &[RunRecord]) -> String {
        let mut w = csv::WriterBuilder::new().from_writer(Vec::new());
        // Writing to memory cannot fail.
        let _ = w.write_record(self.header());
        for r in records {
            let _ = w.write_record(self.row(r));
        }
        String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
    }

    /// The records as a Parquet file, typed (indices and seeds unsigned,
    /// numbers nullable floats, `met` a flag).
    pub fn parquet(&self, records: &[RunRecord]) -> Result<Vec<u8>, OutputError> {
        let header = self.header();
        let rows: Vec<Vec<String>> = records.iter().map(|r| self.row(r)).collect();
        let text_cols = ["class", "fault", "isolated_as", "final_mode", "command"];
        let cols = header
            .iter()
            .enumerate()
            .map(|(k, name)| {
                let cells = rows.iter().map(|r| r[k].as_str());
                let col = if name == "run" || name == "seed" {
                    TableColumn::U64(cells.map(|c| c.parse().unwrap_or(0)).collect())
                } else if name == "met" {
                    TableColumn::Bool(cells.map(|c| c == "true").collect())
                } else if text_cols.contains(&name.as_str()) {
                    TableColumn::Text(cells.map(str::to_string).collect())
                } else {
                    TableColumn::F64(cells.map(|c| parse_num(c).ok().flatten()).collect())
                };
                (name.clone(), col)
            })
            .collect();
        table_parquet(cols)
    }

    /// The records of a CSV text written by [`Layout::csv`]; `file` names
    /// it in errors, which give the line.
    pub fn parse_csv(&self, text: &str, file: &str) -> Result<Vec<RunRecord>, String> {
        let mut rd = csv::ReaderBuilder::new()
            .has_headers(true)
            .from_reader(text.as_bytes());
        let header: Vec<String> = rd
            .headers()
            .map_err(|e| format!("{file}: {e}"))?
            .iter()
            .map(str::to_string)
            .collect();
        if header != self.header() {
            return Err(format!(
                "{file}: its columns are not this campaign's (another dispersion or monitor list)"
            ));
        }
        let mut out = Vec::new();
        for (k, rec) in rd.records().enumerate() {
            let line = k + 2;
            let rec = rec.map_err(|e| format!("{file}, line {line}: {e}"))?;
            let cells: Vec<&str> = rec.iter().collect();
            out.push(
                self.parse_row(&cells)
                    .map_err(|e| format!("{file}, line {line}: {e}"))?,
            );
        }
        Ok(out)
    }

    fn parse_row(&self, c: &[&str]) -> Result<RunRecord, String> {
        let mut it = c.iter().copied();
        let mut next = || it.next().ok_or_else(|| "too few columns".to_string());
        let int = |s: &str| -> Result<u64, String> {
            s.parse()
                .map_err(|_| format!("expected a whole number, found `{s}`"))
        };
        let f = |s: &str| parse_num(s);
        let need = |s: &str| -> Result<f64, String> {
            parse_num(s)?.ok_or_else(|| "a number is missing".to_string())
        };
        let index = int(next()?)?;
        let seed = int(next()?)?;
        let class = next()?.to_string();
        let fault = next()?.to_string();
        let fault_time_s = f(next()?)?;
        let mut dispersed = Vec::with_capacity(self.draws.len());
        for _ in &self.draws {
            dispersed.push(need(next()?)?);
        }
        let mut monitors = Vec::with_capacity(self.monitors.len());
        for (_, det) in &self.monitors {
            let flag_s = f(next()?)?;
            let latency_s = f(next()?)?;
            let peak_u_pre = need(next()?)?;
            let peak_count_pre: u16 = next()?
                .parse()
                .map_err(|_| "expected a counter value".to_string())?;
            let thresholds = if *det {
                let (a, b, w) = (f(next()?)?, f(next()?)?, f(next()?)?);
                match (a, b, w) {
                    (Some(quiet_pre), Some(quiet), Some(quiet_window)) => Some(Thresholds {
                        quiet_pre,
                        quiet,
                        quiet_window,
                    }),
                    _ => None,
                }
            } else {
                None
            };
            monitors.push(MonitorRecord {
                flag_s,
                latency_s,
                peak_u_pre,
                peak_count_pre,
                thresholds,
            });
        }
        let isolated_as = next()?.to_string();
        let isolation_latency_s = f(next()?)?;
        let final_mode = next()?.to_string();
        let met = match next()? {
            "true" => true,
            "false" => false,
            s => return Err(format!("`met`: expected true or false, found `{s}`")),
        };
        let command = next()?.to_string();
        Ok(RunRecord {
            index,
            seed,
            class,
            fault,
            fault_time_s,
            dispersed,
            monitors,
            isolated_as,
            isolation_latency_s,
            final_mode,
            met,
            command,
        })
    }
}

/// A number as [`num`] writes it.
fn parse_num(s: &str) -> Result<Option<f64>, String> {
    if s.is_empty() {
        return Ok(None);
    }
    match s.parse::<f64>() {
        Ok(x) if !x.is_nan() => Ok(Some(x)),
        _ => Err(format!("expected a number, found `{s}`")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(i: u64) -> RunRecord {
        RunRecord {
            index: i,
            seed: 0xdead_beef_0000 + i,
            class: "open_coil".into(),
            fault: "open_coil:b".into(),
            fault_time_s: Some(12.345),
            dispersed: vec![0.1 / 3.0, -1e-4],
            monitors: vec![
                MonitorRecord {
                    flag_s: Some(12.5),
                    latency_s: Some(12.5 - 12.345),
                    peak_u_pre: 0.0012345678901234,
                    peak_count_pre: 7,
                    thresholds: Some(Thresholds {
                        quiet_pre: 0.001,
                        quiet: f64::INFINITY,
                        quiet_window: 0.0,
                    }),
                },
                MonitorRecord {
                    flag_s: None,
                    latency_s: None,
                    peak_u_pre: 0.0,
                    peak_count_pre: 0,
                    thresholds: None,
                },
            ],
            isolated_as: "open_coil:b".into(),
            isolation_latency_s: Some(0.2),
            final_mode: "fail_operative".into(),
            met: true,
            command: "ema simulate --seed 1, \"quoted\"".into(),
        }
    }

    proptest::proptest! {
        /// Hostile text (a shard's `runs.csv` is input to `--merge`): an
        /// error or records, never a panic; a table written back reads the
        /// same.
        #[test]
        fn any_text_parses_or_is_refused(body in "[0-9a-z,.\"\n -]{0,400}") {
            let layout = Layout {
                draws: vec!["r_phase".into()],
                monitors: vec![("olm".into(), true), ("coil".into(), false)],
            };
            let text = format!("{}\n{body}", layout.header().join(","));
            if let Ok(recs) = layout.parse_csv(&text, "runs.csv") {
                let again = layout.csv(&recs);
                proptest::prop_assert_eq!(layout.parse_csv(&again, "runs.csv").unwrap(), recs);
            }
        }
    }

    #[test]
    fn records_round_trip_exactly() {
        let layout = Layout {
            draws: vec!["r_phase".into(), "rvdt_bias_rvdt1".into()],
            monitors: vec![("olm".into(), true), ("coil".into(), false)],
        };
        let recs: Vec<RunRecord> = (0..5).map(record).collect();
        let text = layout.csv(&recs);
        assert!(text.starts_with("run,seed,class,fault,fault_time_s,d_r_phase,"));
        let back = layout.parse_csv(&text, "runs.csv").unwrap();
        assert_eq!(back, recs);
        assert_eq!(layout.csv(&back), text);
        assert!(!layout.parquet(&recs).unwrap().is_empty());
        // Another layout's table is refused; a bad cell names its line.
        let other = Layout {
            draws: vec![],
            monitors: layout.monitors.clone(),
        };
        assert!(
            other
                .parse_csv(&text, "x.csv")
                .unwrap_err()
                .contains("not this campaign")
        );
        let bad = text.replacen("12.345", "twelve", 1);
        let e = layout.parse_csv(&bad, "x.csv").unwrap_err();
        assert!(e.contains("x.csv, line 2") && e.contains("twelve"), "{e}");
    }
}
