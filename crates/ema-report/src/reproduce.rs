//! `ema reproduce` end to end: the paper's five cases (run by
//! `ema-campaign`), their data, Table 1 and Table 2, the figures and the
//! report; and the five cases again under each variant of the
//! configuration (the other reading of eq. 11), for a Table 2 of each
//! (`table2_<variant>.csv`, `table2_<variant>.md`, and in the report).
//!
//! The campaign's output directory is one transaction
//! ([`ema_io::outdir`]): it is opened, locked and checked before any
//! simulation ([`OutLayout::prepare`]); each case's data is staged as soon
//! as the case finishes; only once every case has finished come
//! `table1.csv`, the figures, each variant's `table2_<variant>.md` and
//! `table2_<variant>.csv`, `table2.md`, `table2.csv` (last but one) and
//! `report.html` (last); and all of them are put in place together at the
//! commit, in that order, replacing the earlier run's set. A run that
//! fails or is interrupted leaves the earlier run's files as they were,
//! so no `table2.csv` of one run stands beside the data of another.

use std::error::Error;
use std::path::{Path, PathBuf};
use std::time::Instant;

use ema_campaign::campaign::{
    CampaignError, CampaignRuns, CaseContext, all_margins, run_cases, table2,
};
use ema_campaign::cases::Case;
use ema_campaign::family::DesignMap;
use ema_campaign::matrix::MatrixRow;
use ema_campaign::metrics::Table2Row;
use ema_io::fsio::FileError;
use ema_io::outdir::OutDir;
use ema_io::output::Format;
use ema_io::rundir;
use ema_sim::{CommandProfile, FaultSchedule, SimResult};
use rayon::prelude::*;

use crate::figures::{self, CaseRun, FigureError, FigureSpec, Normalisation};
use crate::report::{self, KeyDatum, Report, ReportFigure, ReportRun, ReportVariant, Table1};
use crate::{design_map, fault_matrix};

/// What the campaign needs to know besides the runs themselves.
#[derive(Debug, Clone, PartialEq)]
pub struct CampaignInfo {
    /// The `ema` version shown in the report.
    pub version: String,
    /// The exact command line shown in the report.
    pub command_line: String,
    /// What each case's `summary.json` says of the campaign.
    pub cases: CaseContext,
    /// The figures' normalisation.
    pub normalisation: Normalisation,
    /// Table 1 as used.
    pub table1: Table1,
    /// The actuator's key data.
    pub key_data: Vec<KeyDatum>,
    /// What the configuration's Table 2 is run under, as its heading says
    /// it (`speed_limit_reading = per_volt`).
    pub table2_under: String,
    /// The variants of the configuration the five cases are run again
    /// under, each for a Table 2 of its own.
    pub variants: Vec<Table2Variant>,
}

/// A variant of the campaign's configuration: the five cases run again
/// under it give a second Table 2 (the other reading of eq. 11).
#[derive(Debug, Clone, PartialEq)]
pub struct Table2Variant {
    /// Its name, in its files' names (`capped`: `table2_capped.csv`,
    /// `table2_capped.md`) and in messages: a plain lower-case word.
    pub name: &'static str,
    /// What its Table 2 is run under, as its heading says it
    /// (`speed_limit_reading = capped`).
    pub under: String,
    /// What the report says of it, under its heading.
    pub note: String,
}

impl CampaignInfo {
    /// The names of its variants, in order.
    pub fn variant_names(&self) -> Vec<&'static str> {
        self.variants.iter().map(|v| v.name).collect()
    }
}

/// Why `ema reproduce` stopped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReproduceError {
    /// A file or directory could not be written.
    #[error(transparent)]
    File(#[from] FileError),
    /// A case could not be run or its data written.
    #[error(transparent)]
    Campaign(#[from] CampaignError),
    /// A figure could not be drawn.
    #[error(transparent)]
    Figure(#[from] FigureError),
}

/// The design map's table (`ema reproduce --design-map`), in the output
/// directory.
pub const DESIGN_MAP_CSV: &str = "design_map.csv";

/// The detection and isolation matrix's table, in the output directory
/// (the same file `ema faults` writes).
pub const FAULT_MATRIX_CSV: &str = "fault_matrix.csv";

/// The campaign's sections beyond Table 2, each with files of its own.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Sections {
    /// The design map (`ema reproduce --design-map`): `design_map.csv`,
    /// `figures/design_map.svg`.
    pub design_map: bool,
    /// The detection and isolation matrix: `fault_matrix.csv`,
    /// `figures/fault_matrix.svg`.
    pub fault_matrix: bool,
}

/// What the sections hold, made before the campaign's cases run.
#[derive(Debug, Clone, Copy, Default)]
pub struct SectionData<'a> {
    /// The design map.
    pub design_map: Option<&'a DesignMap>,
    /// The detection and isolation matrix's rows.
    pub fault_matrix: Option<&'a [MatrixRow]>,
}

impl SectionData<'_> {
    /// The sections this data fills.
    pub fn sections(&self) -> Sections {
        Sections {
            design_map: self.design_map.is_some(),
            fault_matrix: self.fault_matrix.is_some(),
        }
    }
}

/// The output directory of a campaign and its parts.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutLayout {
    /// The output directory.
    pub root: PathBuf,
    /// The names of the configuration's variants, each with a Table 2 of
    /// its own ([`Table2Variant::name`]).
    pub variants: Vec<&'static str>,
    /// The sections the campaign writes files for.
    pub sections: Sections,
}

impl OutLayout {
    /// The layout of the directory `root`, for a campaign with the
    /// variants `variants` and the files of `sections`.
    pub fn new(root: &Path, variants: &[&'static str], sections: Sections) -> Self {
        OutLayout {
            root: root.to_path_buf(),
            variants: variants.to_vec(),
            sections,
        }
    }

    /// Every file a campaign with the variants `variants` and the
    /// sections `sections` writes, relative to the directory, in the order
    /// they are put in place: each case's time series and summary,
    /// `table1.csv`, the figures (then `figures/design_map.svg` and
    /// `design_map.csv`, `figures/fault_matrix.svg` and
    /// `fault_matrix.csv`), each variant's `table2_<variant>.md` and
    /// `table2_<variant>.csv`, `table2.md`, `table2.csv`, `report.html`.
    pub fn outputs(variants: &[&'static str], sections: Sections) -> Vec<PathBuf> {
        let mut files: Vec<PathBuf> = Case::ALL
            .iter()
            .flat_map(|&c| rundir::run_outputs(&Self::case_rel_dir(c), Format::Parquet))
            .collect();
        files.push("table1.csv".into());
        files.extend(
            FigureSpec::all()
                .into_iter()
                .map(|f| Path::new("figures").join(f.file_name())),
        );
        if sections.design_map {
            files.push(Path::new("figures").join(design_map::FILE_NAME));
            files.push(DESIGN_MAP_CSV.into());
        }
        if sections.fault_matrix {
            files.push(Path::new("figures").join(fault_matrix::FILE_NAME));
            files.push(FAULT_MATRIX_CSV.into());
        }
        for v in variants {
            files.push(Self::table2_md_name(Some(v)).into());
            files.push(Self::table2_name(Some(v)).into());
        }
        files.extend(["table2.md", "table2.csv", "report.html"].map(PathBuf::from));
        files
    }

    /// Opens `root` as the output directory of a campaign with the
    /// variants `variants` and the files of `sections`
    /// ([`OutDir::open`] with [`OutLayout::outputs`]):
    /// every path checked before anything is created, the directory
    /// locked for the run (a second run into it is refused), what a dead
    /// run left finished or undone, the files of an earlier run checked
    /// against its manifest (a file that is not ema's in an output's place
    /// is refused), and the `data/<case>/` and `figures/` directories
    /// created and checked writable. Nothing of an earlier run is removed:
    /// the commit replaces the set. Call it before any simulation, so an
    /// unwritable directory, or a directory where a file is to be written,
    /// is reported first.
    ///
    /// `inputs` are the run's input files (flag and path, e.g. the
    /// `--config`): an output path that is one of them is refused.
    pub fn prepare(
        root: &Path,
        inputs: &[(&str, &Path)],
        variants: &[&'static str],
        sections: Sections,
    ) -> Result<(Self, OutDir), ReproduceError> {
        let out = OutDir::open(root, &Self::outputs(variants, sections), inputs)?;
        Ok((Self::new(root, variants, sections), out))
    }

    /// `data/<case>`, relative to the directory.
    pub fn case_rel_dir(case: Case) -> PathBuf {
        Path::new("data").join(case.as_str())
    }

    /// `data/<case>/`: what `ema simulate --case <case>` writes.
    pub fn case_dir(&self, case: Case) -> PathBuf {
        self.root.join("data").join(case.as_str())
    }

    /// `figures/`.
    pub fn figures_dir(&self) -> PathBuf {
        self.root.join("figures")
    }

    /// `table1.csv`.
    pub fn table1_path(&self) -> PathBuf {
        self.root.join("table1.csv")
    }

    /// `table2.csv`.
    pub fn table2_path(&self) -> PathBuf {
        self.root.join("table2.csv")
    }

    /// `table2.md`: Table 2 as a Markdown table.
    pub fn table2_md_path(&self) -> PathBuf {
        self.root.join("table2.md")
    }

    /// `table2_<variant>.csv`: the variant's Table 2, as `table2.csv`.
    pub fn variant_table2_path(&self, variant: &str) -> PathBuf {
        self.root.join(Self::table2_name(Some(variant)))
    }

    /// `table2_<variant>.md`: the variant's Table 2, as `table2.md`.
    pub fn variant_table2_md_path(&self, variant: &str) -> PathBuf {
        self.root.join(Self::table2_md_name(Some(variant)))
    }

    /// `table2.csv`, or `table2_<variant>.csv`.
    pub fn table2_name(variant: Option<&str>) -> String {
        variant.map_or_else(|| "table2.csv".to_string(), |v| format!("table2_{v}.csv"))
    }

    /// `table2.md`, or `table2_<variant>.md`.
    fn table2_md_name(variant: Option<&str>) -> String {
        variant.map_or_else(|| "table2.md".to_string(), |v| format!("table2_{v}.md"))
    }

    /// `report.html`.
    pub fn report_path(&self) -> PathBuf {
        self.root.join("report.html")
    }

    /// `design_map.csv`.
    pub fn design_map_csv_path(&self) -> PathBuf {
        self.root.join(DESIGN_MAP_CSV)
    }

    /// `figures/design_map.svg`.
    pub fn design_map_svg_path(&self) -> PathBuf {
        self.figures_dir().join(design_map::FILE_NAME)
    }

    /// `fault_matrix.csv`.
    pub fn fault_matrix_csv_path(&self) -> PathBuf {
        self.root.join(FAULT_MATRIX_CSV)
    }

    /// `figures/fault_matrix.svg`.
    pub fn fault_matrix_svg_path(&self) -> PathBuf {
        self.figures_dir().join(fault_matrix::FILE_NAME)
    }
}

/// What a finished campaign gives.
#[derive(Debug, Clone, PartialEq)]
pub struct CampaignOutcome {
    /// Table 2.
    pub rows: Vec<Table2Row>,
    /// Each variant's Table 2, by its name, in the order of
    /// [`CampaignInfo::variants`].
    pub variant_rows: Vec<(&'static str, Vec<Table2Row>)>,
    /// Per-case run statistics.
    pub runs: Vec<ReportRun>,
    /// Wall time of the whole campaign (runs and files), s.
    pub wall_s: f64,
    /// Wall time until every case had finished (and written its data), s.
    pub cases_wall_s: f64,
    /// Path of `table2.csv`.
    pub table2_path: PathBuf,
    /// Path of `report.html`.
    pub report_path: PathBuf,
}

/// Runs the five cases of the paper on `profile` (its whole length), and
/// again under each of [`CampaignInfo::variants`], all in one batch (one
/// run per core), stages everything into `out` (the directory of `layout`,
/// as [`OutLayout::prepare`] gives them for the same variants) and commits
/// it (see the module doc for the order). `runner` runs one case: it is
/// given the variant (`None`: the configuration itself), the case, its
/// fault schedule and a progress callback (fraction done, 0..=1).
/// `progress` is told each run's progress. On an error nothing of this run
/// is put in place. The sections of `sections` (made already, and `out`
/// prepared for their files: the design map, the detection and isolation
/// matrix) are written too: each one's figure, its table and its section
/// of the report.
pub fn run_campaign<R, E>(
    info: &CampaignInfo,
    profile: &CommandProfile,
    layout: &OutLayout,
    out: OutDir,
    runner: R,
    progress: &(dyn Fn(Option<&'static str>, Case, f64) + Sync),
    sections: SectionData<'_>,
) -> Result<CampaignOutcome, ReproduceError>
where
    R: Fn(Option<&'static str>, Case, &FaultSchedule, &mut dyn FnMut(f64)) -> Result<SimResult, E>
        + Sync,
    E: Into<Box<dyn Error + Send + Sync>> + Send,
{
    let start = Instant::now();
    let CampaignRuns {
        cases: finished,
        variants,
    } = run_cases(
        &info.cases,
        profile,
        &out,
        &OutLayout::case_rel_dir,
        &info.variant_names(),
        runner,
        progress,
    )?;
    let write_text = |path: &Path, text: &str| -> Result<(), FileError> {
        let rel = path.strip_prefix(&layout.root).unwrap_or(path);
        out.stage(rel, |w| w.write_all(text.as_bytes()))
    };
    let cases_wall_s = start.elapsed().as_secs_f64();

    // Every case has finished: now the campaign's own files.
    let rows = table2(&finished, profile);
    let margins = all_margins(&finished);
    let runs: Vec<ReportRun> = finished
        .iter()
        .map(|f| ReportRun {
            case: f.case.as_str().to_string(),
            faults: f
                .schedule
                .faults()
                .iter()
                .map(ToString::to_string)
                .collect(),
            wall_s: f.result.stats.wall_s,
            real_time_factor: f.result.stats.real_time_factor,
            supply_j: f.result.energy.supply_j,
            residual_j: f.result.energy.residual_j,
        })
        .collect();
    let injections: Vec<(Case, Vec<f64>)> = finished
        .iter()
        .map(|f| (f.case, f.schedule.injection_times_s()))
        .collect();

    write_text(&layout.table1_path(), &report::table1_csv(&info.table1))?;

    let figures: Vec<Result<ReportFigure, ReproduceError>> = FigureSpec::all()
        .par_iter()
        .map(|&spec| {
            let case_runs: Vec<CaseRun<'_>> = spec
                .cases()
                .iter()
                .filter_map(|&c| {
                    let f = finished.iter().find(|f| f.case == c)?;
                    let inj = injections.iter().find(|(ic, _)| *ic == c)?;
                    Some(CaseRun {
                        case: c,
                        ts: &f.result.record,
                        injections_s: &inj.1,
                    })
                })
                .collect();
            let svg = figures::render(spec, &case_runs, &info.normalisation)?;
            write_text(&layout.figures_dir().join(spec.file_name()), &svg)?;
            Ok(ReportFigure {
                caption: spec.caption(),
                svg,
            })
        })
        .collect();
    let figures: Vec<ReportFigure> = figures.into_iter().collect::<Result<_, _>>()?;
    let design_map_html = match sections.design_map {
        Some(map) => {
            let svg = design_map::render(map)?;
            write_text(&layout.design_map_svg_path(), &svg)?;
            write_text(&layout.design_map_csv_path(), &map.csv())?;
            Some(design_map::section_html(map, &svg))
        }
        None => None,
    };
    let fault_matrix_html = match sections.fault_matrix {
        Some(rows) => {
            let run = format!(
                "{} fidelity, seed {}",
                info.cases.fidelity.as_str(),
                info.cases.seed
            );
            let svg = fault_matrix::render(rows, &run);
            write_text(&layout.fault_matrix_svg_path(), &svg)?;
            write_text(
                &layout.fault_matrix_csv_path(),
                &ema_campaign::matrix::matrix_csv(rows),
            )?;
            Some(fault_matrix::section_html(rows, &svg))
        }
        None => None,
    };

    let variant_rows: Vec<(&'static str, Vec<Table2Row>)> = variants
        .iter()
        .map(|(name, runs)| (*name, table2(runs, profile)))
        .collect();
    for (name, rows) in &variant_rows {
        write_text(
            &layout.variant_table2_md_path(name),
            &report::table2_markdown(rows),
        )?;
        write_text(&layout.variant_table2_path(name), &report::table2_csv(rows))?;
    }
    write_text(&layout.table2_md_path(), &report::table2_markdown(&rows))?;
    write_text(&layout.table2_path(), &report::table2_csv(&rows))?;
    let report_variants: Vec<ReportVariant<'_>> = info
        .variants
        .iter()
        .filter_map(|v| {
            let (_, rows) = variant_rows.iter().find(|(name, _)| *name == v.name)?;
            Some(ReportVariant {
                under: &v.under,
                note: &v.note,
                table2: rows,
            })
        })
        .collect();
    let wall_s = start.elapsed().as_secs_f64();
    let html = report::report_html(&Report {
        version: &info.version,
        command_line: &info.command_line,
        fidelity: info.cases.fidelity.as_str(),
        seed: info.cases.seed,
        table1: &info.table1,
        table2_under: &info.table2_under,
        table2: &rows,
        variants: &report_variants,
        margins: &margins,
        key_data: &info.key_data,
        normalisation: &info.normalisation,
        figures: &figures,
        runs: &runs,
        campaign_wall_s: wall_s,
        design_map_html: design_map_html.as_deref(),
        fault_matrix_html: fault_matrix_html.as_deref(),
    });
    write_text(&layout.report_path(), &html)?;
    out.commit()?;
    Ok(CampaignOutcome {
        rows,
        variant_rows,
        runs,
        wall_s,
        cases_wall_s,
        table2_path: layout.table2_path(),
        report_path: layout.report_path(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use ema_sim::{Fidelity, Timeseries};
    use std::sync::Mutex;

    /// A synthetic run: the flags of the faulted cases rise at fixed
    /// latencies after the last injection, and the ILM alone sees FM3.
    fn synthetic(case: Case, schedule: &FaultSchedule, n: usize) -> SimResult {
        synthetic_as(None, case, schedule, n)
    }

    /// [`synthetic`], but under the variant `capped` neither monitor sees
    /// FM4.
    fn synthetic_as(
        variant: Option<&str>,
        case: Case,
        schedule: &FaultSchedule,
        n: usize,
    ) -> SimResult {
        let time_s: Vec<f64> = (0..n).map(|k| k as f64 * 0.004).collect();
        let last = schedule.injection_times_s().last().copied();
        let flag_at = |delay: Option<f64>| -> Vec<bool> {
            time_s
                .iter()
                .map(|&t| matches!((last, delay), (Some(l), Some(d)) if t >= l + d))
                .collect()
        };
        let (olm, ilm) = match case {
            Case::Normal => (None, None),
            Case::Fm1 => (Some(1.0), Some(0.96)),
            Case::Fm2 => (Some(0.1), Some(0.1)),
            Case::Fm3 => (None, Some(0.5)),
            Case::Fm4 if variant == Some("capped") => (None, None),
            Case::Fm4 => (Some(0.3), Some(0.2)),
        };
        let mut ts = Timeseries::zeros(n, 0.004, &ema_sim::MonitorSetup::paper().info());
        for (m, (delay, base)) in ts.monitors.iter_mut().zip([(olm, 3), (ilm, 1)]) {
            m.flag = flag_at(delay);
            m.count = m.flag.iter().map(|&f| if f { 40 } else { base }).collect();
        }
        SimResult {
            record: ts,
            ..SimResult::default()
        }
    }

    fn info() -> CampaignInfo {
        CampaignInfo {
            version: "0.1.0".into(),
            command_line: "ema reproduce".into(),
            cases: CaseContext {
                profile_name: "trainer".into(),
                fidelity: Fidelity::Averaged,
                seed: 0,
                configuration: serde_json::json!({}),
                config_toml: None,
            },
            normalisation: Normalisation {
                theta_sat_rad: 0.524,
                motor_speed_ref_rad_s: 83.8,
                current_ref_a: 4.0,
                hinge_moment_ref_nm: 30.0,
                hinge_moment_ref_name: "stall torque".into(),
                hinge_moment_ref_short: "H(theta_sat)",
            },
            table1: crate::report::Table1 {
                monitors: ema_campaign::metrics::MonitorId::PAPER.to_vec(),
                rows: vec![],
            },
            key_data: vec![],
            table2_under: "speed_limit_reading = per_volt".into(),
            variants: vec![Table2Variant {
                name: "capped",
                under: "speed_limit_reading = capped".into(),
                note: "The other reading.".into(),
            }],
        }
    }

    /// [`info`] without its variant.
    fn info_alone() -> CampaignInfo {
        CampaignInfo {
            variants: Vec::new(),
            ..info()
        }
    }

    fn profile() -> CommandProfile {
        CommandProfile {
            time_s: vec![0.0, 31.2],
            theta_demand_rad: vec![0.0, 0.0],
            manoeuvre_starts_s: vec![0.0, 10.4, 20.8],
        }
    }

    #[test]
    fn campaign_writes_everything_table2_and_report_last() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path().join("report");
        let (layout, out) =
            OutLayout::prepare(&root, &[], &["capped"], Sections::default()).unwrap();
        let seen = Mutex::new(Vec::new());
        let outcome = run_campaign(
            &info(),
            &profile(),
            &layout,
            out,
            |variant, case, schedule, tick| {
                tick(0.5);
                Ok::<_, std::io::Error>(synthetic_as(variant, case, schedule, 7801))
            },
            &|variant, case, f| seen.lock().unwrap().push((variant, case, f)),
            SectionData::default(),
        )
        .unwrap();
        assert_eq!(outcome.rows.len(), 14);
        assert_eq!(outcome.variant_rows.len(), 1);
        assert_eq!(outcome.variant_rows[0].0, "capped");
        assert_eq!(outcome.variant_rows[0].1.len(), 14);
        assert!(
            seen.lock()
                .unwrap()
                .contains(&(Some("capped"), Case::Fm4, 1.0))
        );
        for case in Case::ALL {
            let d = layout.case_dir(case);
            assert!(d.join("timeseries.parquet").is_file());
            let s: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap())
                    .unwrap();
            assert_eq!(s["case"], case.as_str());
            assert_eq!(
                s["faults"].as_array().unwrap().len(),
                case.fault_specs().len()
            );
            assert!(seen.lock().unwrap().contains(&(None, case, 1.0)));
        }
        let t2 = std::fs::read_to_string(root.join("table2.csv")).unwrap();
        assert!(
            t2.contains("fm1_2nd,olm,true,1.000,1.000,1.04,0.075"),
            "{t2}"
        );
        assert!(t2.contains("fm3,olm,false,,,,0.075"));
        assert!(t2.contains("fm4,olm,true,0.300,0.300,0.29,0.075"), "{t2}");
        // The variant's Table 2: its own files, the same layout.
        let capped = std::fs::read_to_string(layout.variant_table2_path("capped")).unwrap();
        assert_eq!(
            layout.variant_table2_path("capped"),
            root.join("table2_capped.csv")
        );
        assert!(capped.starts_with(crate::report::TABLE2_HEADER), "{capped}");
        assert!(capped.contains("fm4,olm,false,,,0.29,0.075"), "{capped}");
        assert_eq!(
            capped
                .replace("fm4,olm,false,,,0.29", "fm4,olm,true,0.300,0.300,0.29")
                .replace("fm4,ilm,false,,,0.2", "fm4,ilm,true,0.200,0.200,0.2"),
            t2
        );
        let capped_md = std::fs::read_to_string(layout.variant_table2_md_path("capped")).unwrap();
        assert_eq!(capped_md.lines().count(), 4, "{capped_md}");
        assert!(capped_md.contains("| n.d.* (0.29 s) |"), "{capped_md}");
        let md = std::fs::read_to_string(layout.table2_md_path()).unwrap();
        let md_lines: Vec<&str> = md.lines().collect();
        assert_eq!(md_lines.len(), 4, "{md}");
        assert_eq!(
            md_lines[0],
            "| monitor | FM1 1st | FM1 2nd | FM2 1st | FM2 2nd | FM3 | FM4 |"
        );
        assert!(md_lines[2].starts_with("| OLM | "), "{md}");
        assert!(md_lines[3].starts_with("| ILM | "), "{md}");
        assert!(md_lines[2].contains("| 1.00 s (1.04 s) |"), "{md}");
        assert!(root.join("table1.csv").is_file());
        assert_eq!(std::fs::read_dir(layout.figures_dir()).unwrap().count(), 9);
        let mtime = |p: PathBuf| std::fs::metadata(p).unwrap().modified().unwrap();
        let report = mtime(layout.report_path());
        let table2 = mtime(layout.table2_path());
        assert!(report >= table2);
        assert!(mtime(layout.table2_md_path()) <= table2);
        assert!(mtime(layout.variant_table2_path("capped")) <= mtime(layout.table2_md_path()));
        for spec in FigureSpec::all() {
            assert!(mtime(layout.figures_dir().join(spec.file_name())) <= table2);
        }
        let html = std::fs::read_to_string(layout.report_path()).unwrap();
        assert_eq!(html.matches("<figure><svg").count(), 9);
        assert!(html.contains(
            "<h2>Table 2: fault detection latency (speed_limit_reading = per_volt)</h2>"
        ));
        let second = html
            .find(
                "<h2>Table 2 (speed_limit_reading = capped)</h2><p>The other reading.</p>\n<table>",
            )
            .expect("the second Table 2");
        assert!(html.find("<h2>The paper's pattern</h2>").unwrap() < second);
        assert!(html[second..].contains("The paper's pattern: 5 of 6 criteria met; not met: FM4"));
        // No temporary or staged file left behind: beside the outputs, the
        // lock and the manifest only.
        let mut names: Vec<String> = std::fs::read_dir(&root)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(
            names,
            [
                ".ema-lock",
                ".ema-manifest",
                "data",
                "figures",
                "report.html",
                "table1.csv",
                "table2.csv",
                "table2.md",
                "table2_capped.csv",
                "table2_capped.md"
            ]
        );
        for case in Case::ALL {
            assert_eq!(std::fs::read_dir(layout.case_dir(case)).unwrap().count(), 2);
        }
    }

    /// A second campaign into the directory replaces the first's set as a
    /// whole; a failed one leaves it as it was; a file of the user's in an
    /// output's place is refused before anything runs.
    #[test]
    fn a_second_campaign_replaces_the_set_and_a_failed_one_leaves_it() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path().join("report");
        let campaign = |n: usize, fail: Option<Case>| {
            let (layout, out) = OutLayout::prepare(&root, &[], &[], Sections::default())?;
            run_campaign(
                &info_alone(),
                &profile(),
                &layout,
                out,
                |_, case, schedule, _| {
                    if Some(case) == fail {
                        Err(std::io::Error::other("diverged"))
                    } else {
                        Ok(synthetic(case, schedule, n))
                    }
                },
                &|_, _, _| {},
                SectionData::default(),
            )
        };
        campaign(100, None).unwrap();
        let layout = OutLayout::new(&root, &[], Sections::default());
        let parquet =
            |case: Case| std::fs::read(layout.case_dir(case).join("timeseries.parquet")).unwrap();
        let first: Vec<Vec<u8>> = Case::ALL.iter().map(|&c| parquet(c)).collect();
        let table2 = std::fs::read_to_string(layout.table2_path()).unwrap();
        // Fails in its last case: every case's data, and the tables, are
        // the first run's.
        let e = campaign(200, Some(Case::Fm4)).unwrap_err();
        assert_eq!(e.to_string(), "case fm4");
        let after: Vec<Vec<u8>> = Case::ALL.iter().map(|&c| parquet(c)).collect();
        assert_eq!(after, first);
        assert_eq!(
            std::fs::read_to_string(layout.table2_path()).unwrap(),
            table2
        );
        campaign(200, None).unwrap();
        let second: Vec<Vec<u8>> = Case::ALL.iter().map(|&c| parquet(c)).collect();
        assert!(second.iter().zip(&first).all(|(a, b)| a != b));
        // The user's own file in a case's data directory.
        std::fs::remove_file(layout.case_dir(Case::Fm1).join("summary.json")).unwrap();
        std::fs::write(layout.case_dir(Case::Fm1).join("summary.json"), "{}").unwrap();
        let e = OutLayout::prepare(&root, &[], &[], Sections::default()).unwrap_err();
        let ReproduceError::File(e) = e else {
            panic!("{e}")
        };
        assert_eq!(e.path, layout.case_dir(Case::Fm1).join("summary.json"));
        assert_eq!(
            std::fs::read_to_string(layout.case_dir(Case::Fm1).join("summary.json")).unwrap(),
            "{}"
        );
    }

    /// With a design map, its figure, its table and its report section
    /// are in the set; a later campaign without one removes them with the
    /// rest of the earlier set.
    #[test]
    fn a_design_map_is_written_with_the_set_and_goes_with_it() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path().join("report");
        let map = crate::design_map::test_map();
        let campaign = |with: Option<&DesignMap>| {
            let data = SectionData {
                design_map: with,
                fault_matrix: None,
            };
            let (layout, out) = OutLayout::prepare(&root, &[], &[], data.sections()).unwrap();
            run_campaign(
                &info_alone(),
                &profile(),
                &layout,
                out,
                |_, case, schedule, _| Ok::<_, std::io::Error>(synthetic(case, schedule, 100)),
                &|_, _, _| {},
                data,
            )
            .unwrap();
            layout
        };
        let layout = campaign(Some(&map));
        let csv = std::fs::read_to_string(layout.design_map_csv_path()).unwrap();
        assert_eq!(csv, map.csv());
        let svg = std::fs::read_to_string(layout.design_map_svg_path()).unwrap();
        assert!(svg.contains("no margin"));
        let html = std::fs::read_to_string(layout.report_path()).unwrap();
        assert!(html.contains("<h2>The design family</h2>"));
        assert_eq!(html.matches("<figure><svg").count(), 10);
        let layout = campaign(None);
        assert!(!layout.design_map_csv_path().exists());
        assert!(!layout.design_map_svg_path().exists());
        let html = std::fs::read_to_string(layout.report_path()).unwrap();
        assert!(!html.contains("The design family"));
        assert_eq!(std::fs::read_dir(layout.figures_dir()).unwrap().count(), 9);
    }

    /// With the detection and isolation matrix, its figure, its table
    /// (as `ema faults` writes it) and its report section are in the set.
    #[test]
    fn a_fault_matrix_is_written_with_the_set() {
        use ema_campaign::matrix::{MatrixRow, matrix_csv};
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path().join("report");
        let rows = [MatrixRow {
            fault: Some(ema_sim::FaultKind::Jam),
            ptm_latency_s: Some(0.05),
            isolated_as: "jam".into(),
            isolation_latency_s: Some(0.04),
            final_mode: ema_monitor::Mode::FailSafe,
            correct: true,
            monitors: vec![("olm", Some(0.05)), ("jam", Some(0.04))],
            tolerated: false,
            indistinguishable: false,
        }];
        let data = SectionData {
            design_map: None,
            fault_matrix: Some(&rows),
        };
        let (layout, out) = OutLayout::prepare(&root, &[], &[], data.sections()).unwrap();
        run_campaign(
            &info_alone(),
            &profile(),
            &layout,
            out,
            |_, case, schedule, _| Ok::<_, std::io::Error>(synthetic(case, schedule, 100)),
            &|_, _, _| {},
            data,
        )
        .unwrap();
        let csv = std::fs::read_to_string(layout.fault_matrix_csv_path()).unwrap();
        assert_eq!(csv, matrix_csv(&rows));
        let svg = std::fs::read_to_string(layout.fault_matrix_svg_path()).unwrap();
        assert!(svg.contains(">jam<"), "{svg}");
        let html = std::fs::read_to_string(layout.report_path()).unwrap();
        assert!(html.contains("<h2>The detection and isolation matrix</h2>"));
        assert!(
            html.contains("of 1 faults, 1 isolated as themselves"),
            "{html}"
        );
    }

    #[test]
    fn a_failed_case_writes_no_table2() {
        // A case under the configuration, and one under the variant: the
        // message names the case and the variant.
        for (failing, message) in [(None, "case fm3"), (Some("capped"), "case fm3 (capped)")] {
            let dir = tempfile::tempdir().unwrap();
            let (layout, out) =
                OutLayout::prepare(dir.path(), &[], &["capped"], Sections::default()).unwrap();
            let err = run_campaign(
                &info(),
                &profile(),
                &layout,
                out,
                |variant, case, schedule, _| {
                    if case == Case::Fm3 && variant == failing {
                        Err(std::io::Error::other("diverged"))
                    } else {
                        Ok(synthetic(case, schedule, 100))
                    }
                },
                &|_, _, _| {},
                SectionData::default(),
            )
            .unwrap_err();
            // The case in the message, the cause as its source (printed
            // once, after it, by an error chain).
            assert_eq!(err.to_string(), message);
            let source = std::error::Error::source(&err).expect("the cause");
            assert_eq!(source.to_string(), "diverged");
            assert!(!layout.table2_path().exists());
            assert!(!layout.variant_table2_path("capped").exists());
            assert!(!layout.report_path().exists());
            // Nor any case's data, nor the directories the run made for it.
            for case in Case::ALL {
                assert!(!layout.case_dir(case).exists(), "{case:?}");
            }
            assert!(!layout.figures_dir().exists());
        }
    }

    #[test]
    fn unwritable_out_is_refused_before_running() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("a-file");
        std::fs::write(&file, "x").unwrap();
        let err = OutLayout::prepare(&file.join("sub"), &[], &["capped"], Sections::default())
            .unwrap_err()
            .to_string();
        assert!(err.contains("a-file"), "{err}");
    }
}
