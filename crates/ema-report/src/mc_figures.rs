//! The figures and the report section of a Monte Carlo campaign and of a
//! threshold tuning: the ROC (`roc.svg`), the detection probabilities with
//! their confidence intervals (`detection.svg`), the tuning sweep
//! (`tune.svg`), and the HTML of the campaign's report.

use std::fmt::Write as _;

use ema_campaign::montecarlo::{NORMAL, RocCurve, RunRecord, SummaryRow};
use ema_campaign::tune::TuneResult;
use plotters::prelude::*;

use crate::figures::FigureError;
use crate::report::html_escape;

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

fn fail(figure: &str) -> impl Fn(String) -> FigureError + '_ {
    move |message| FigureError {
        figure: figure.to_string(),
        message,
    }
}

/// The ROC curves of `curves` (the class `all` where there is one, else
/// each class) as an SVG: detection probability against false-alarm
/// probability per run as `u_th` varies, each detector's configured
/// threshold marked.
pub fn roc_svg(curves: &[RocCurve], caption: &str) -> Result<String, FigureError> {
    let show: Vec<&RocCurve> = if curves.iter().any(|c| c.class == "all") {
        curves.iter().filter(|c| c.class == "all").collect()
    } else {
        curves.iter().collect()
    };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (760, 560)).into_drawing_area();
        let draw = || -> Result<(), DrawingAreaErrorKind<std::io::Error>> {
            root.fill(&WHITE)?;
            let body = root.titled(caption, ("sans-serif", 16))?;
            let mut chart = ChartBuilder::on(&body)
                .margin(14)
                .x_label_area_size(48)
                .y_label_area_size(60)
                .build_cartesian_2d(-0.02f64..1.02f64, -0.02f64..1.02f64)?;
            chart
                .configure_mesh()
                .x_desc("false-alarm probability of a normal run")
                .y_desc("probability that a fault run flags")
                .label_style(("sans-serif", 13))
                .axis_desc_style(("sans-serif", 14))
                .draw()?;
            for (k, c) in show.iter().enumerate() {
                let colour = PALETTE[k % PALETTE.len()];
                let pts: Vec<(f64, f64)> = c
                    .points
                    .iter()
                    .map(|p| (p.p_false_alarm, p.p_detect))
                    .collect();
                chart
                    .draw_series(LineSeries::new(pts.clone(), colour.stroke_width(2)))?
                    .label(format!("{} on {}", c.monitor.to_uppercase(), c.class))
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
                    });
                chart.draw_series(pts.iter().map(|&p| Circle::new(p, 2, colour.filled())))?;
                if let Some(p) = c.points.iter().find(|p| p.u_th == c.u_th) {
                    chart.draw_series(std::iter::once(Cross::new(
                        (p.p_false_alarm, p.p_detect),
                        8,
                        BLACK.stroke_width(2),
                    )))?;
                    chart.draw_series(std::iter::once(Text::new(
                        format!("u_th {}", c.u_th),
                        (p.p_false_alarm + 0.02, p.p_detect - 0.04),
                        ("sans-serif", 12),
                    )))?;
                }
            }
            if show.is_empty() {
                chart.draw_series(std::iter::once(Text::new(
                    "no fault class in the campaign: no ROC",
                    (0.3, 0.5),
                    ("sans-serif", 16),
                )))?;
            } else {
                chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.9))
                    .border_style(BLACK)
                    .position(SeriesLabelPosition::LowerRight)
                    .label_font(("sans-serif", 13))
                    .draw()?;
            }
            root.present()
        };
        draw().map_err(|e| fail("roc.svg")(e.to_string()))?;
    }
    Ok(svg)
}

/// The detection probability of every fault class by each detector and
/// by any monitor, with its 95 % Clopper-Pearson interval, as an SVG.
pub fn detection_svg(rows: &[SummaryRow], detectors: &[String]) -> Result<String, FigureError> {
    let classes: Vec<&str> = {
        let mut v: Vec<&str> = Vec::new();
        for r in rows.iter().filter(|r| r.class != NORMAL) {
            if !v.contains(&r.class.as_str()) {
                v.push(&r.class);
            }
        }
        v
    };
    let mut series: Vec<String> = detectors.to_vec();
    series.push("any".into());
    let n = classes.len().max(1);
    let mut svg = String::new();
    {
        let root =
            SVGBackend::with_string(&mut svg, (160 + 110 * n as u32, 460)).into_drawing_area();
        let draw = || -> Result<(), DrawingAreaErrorKind<std::io::Error>> {
            root.fill(&WHITE)?;
            let body = root.titled(
                "Detection probability per fault class (95 % Clopper-Pearson interval)",
                ("sans-serif", 15),
            )?;
            let mut chart = ChartBuilder::on(&body)
                .margin(14)
                .x_label_area_size(40)
                .y_label_area_size(56)
                .build_cartesian_2d(-0.5f64..(n as f64 - 0.5), 0f64..1.05f64)?;
            let label = |x: &f64| {
                let k = x.round();
                if (x - k).abs() < 1e-6 && k >= 0.0 {
                    classes
                        .get(k as usize)
                        .map(|s| s.to_string())
                        .unwrap_or_default()
                } else {
                    String::new()
                }
            };
            chart
                .configure_mesh()
                .disable_x_mesh()
                .x_labels(n + 1)
                .x_label_formatter(&label)
                .y_desc("detection probability")
                .label_style(("sans-serif", 13))
                .axis_desc_style(("sans-serif", 14))
                .draw()?;
            let width = 0.7 / series.len() as f64;
            for (s, name) in series.iter().enumerate() {
                let colour = PALETTE[s % PALETTE.len()];
                let off = -0.35 + width * (s as f64 + 0.5);
                let pts: Vec<(f64, f64, f64, f64)> = classes
                    .iter()
                    .enumerate()
                    .filter_map(|(k, c)| {
                        rows.iter()
                            .find(|r| r.class == *c && &r.monitor == name)
                            .map(|r| (k as f64 + off, r.probability, r.ci95.0, r.ci95.1))
                    })
                    .collect();
                chart
                    .draw_series(pts.iter().map(|&(x, p, lo, hi)| {
                        ErrorBar::new_vertical(x, lo, p, hi, colour.filled(), 6)
                    }))?
                    .label(name.to_uppercase())
                    .legend(move |(x, y)| Circle::new((x + 8, y), 4, colour.filled()));
                chart.draw_series(
                    pts.iter()
                        .map(|&(x, p, _, _)| Circle::new((x, p), 4, colour.filled())),
                )?;
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.9))
                .border_style(BLACK)
                .position(SeriesLabelPosition::LowerLeft)
                .label_font(("sans-serif", 13))
                .draw()?;
            root.present()
        };
        draw().map_err(|e| fail("detection.svg")(e.to_string()))?;
    }
    Ok(svg)
}

/// The tuning sweep as an SVG: false alarms (top) and the worst jam
/// latency (bottom, the 100 ms criterion dashed) against `u_th` (log),
/// the chosen and the configured thresholds marked.
pub fn tune_svg(t: &TuneResult) -> Result<String, FigureError> {
    let (lo, hi) = t.rows.iter().fold((f64::INFINITY, 0.0f64), |(a, b), r| {
        (a.min(r.u_th), b.max(r.u_th))
    });
    if !(lo.is_finite() && hi > lo) {
        return Err(fail("tune.svg")("no threshold to draw".into()));
    }
    let fa_max = t
        .rows
        .iter()
        .map(|r| r.false_alarms)
        .max()
        .unwrap_or(0)
        .max(1) as f64;
    let lat_max = t
        .rows
        .iter()
        .filter_map(|r| r.worst_jam_latency_s)
        .fold(0.2f64, f64::max)
        .min(5.0);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (820, 640)).into_drawing_area();
        let draw = || -> Result<(), DrawingAreaErrorKind<std::io::Error>> {
            root.fill(&WHITE)?;
            let body = root.titled(
                &format!(
                    "{}: u_th against false alarms ({} normal runs) and jam latency ({} jams)",
                    t.monitor.to_uppercase(),
                    t.runs.0,
                    t.runs.1
                ),
                ("sans-serif", 15),
            )?;
            let (top, bottom) = body.split_vertically(300);
            let marks: Vec<(f64, &str, RGBColor)> = t
                .chosen
                .map(|c| (c, "chosen", PALETTE[2]))
                .into_iter()
                .chain(std::iter::once((
                    t.configured_u_th,
                    "configured",
                    PALETTE[1],
                )))
                .collect();
            let mut a = ChartBuilder::on(&top)
                .margin(12)
                .x_label_area_size(30)
                .y_label_area_size(60)
                .build_cartesian_2d((lo..hi).log_scale(), 0f64..fa_max * 1.1)?;
            a.configure_mesh()
                .y_desc("runs with a false alarm")
                .label_style(("sans-serif", 12))
                .axis_desc_style(("sans-serif", 13))
                .draw()?;
            a.draw_series(LineSeries::new(
                t.rows.iter().map(|r| (r.u_th, r.false_alarms as f64)),
                PALETTE[0].stroke_width(2),
            ))?;
            let mut b = ChartBuilder::on(&bottom)
                .margin(12)
                .x_label_area_size(44)
                .y_label_area_size(60)
                .build_cartesian_2d((lo..hi).log_scale(), 0f64..lat_max * 1.05)?;
            b.configure_mesh()
                .x_desc("u_th")
                .y_desc("worst jam latency, s")
                .label_style(("sans-serif", 12))
                .axis_desc_style(("sans-serif", 13))
                .draw()?;
            b.draw_series(LineSeries::new(
                t.rows
                    .iter()
                    .filter_map(|r| r.worst_jam_latency_s.map(|l| (r.u_th, l.min(lat_max)))),
                PALETTE[3].stroke_width(2),
            ))?;
            b.draw_series(DashedLineSeries::new(
                [(lo, 0.1), (hi, 0.1)],
                6,
                4,
                BLACK.stroke_width(1),
            ))?;
            for (u, name, colour) in marks {
                for (chart_top, y_max) in [(true, fa_max * 1.1), (false, lat_max * 1.05)] {
                    let line = [(u, 0.0), (u, y_max)];
                    if chart_top {
                        a.draw_series(LineSeries::new(line, colour.stroke_width(2)))?;
                        a.draw_series(std::iter::once(Text::new(
                            format!("{name} {}", short(u)),
                            (u, y_max * 0.92),
                            ("sans-serif", 12),
                        )))?;
                    } else {
                        b.draw_series(LineSeries::new(line, colour.stroke_width(2)))?;
                    }
                }
            }
            root.present()
        };
        draw().map_err(|e| fail("tune.svg")(e.to_string()))?;
    }
    Ok(svg)
}

fn short(x: f64) -> String {
    format!("{x:.3e}")
}

fn pct(x: f64) -> String {
    format!("{:.1} %", 100.0 * x)
}

fn secs(x: Option<f64>) -> String {
    x.map_or_else(|| "–".to_string(), |v| format!("{v:.3}"))
}

/// What the report says of the campaign besides its results.
#[derive(Debug, Clone, PartialEq)]
pub struct McReportInfo {
    /// The `ema` version.
    pub version: String,
    /// The command line that made it.
    pub command_line: String,
    /// One line on the campaign: runs, classes, seed, fidelity,
    /// configuration.
    pub campaign: String,
    /// The dispersed quantities, one line.
    pub dispersion: String,
}

/// The report of a Monte Carlo campaign: `report.html`.
pub fn report_html(
    info: &McReportInfo,
    summary: &[SummaryRow],
    detectors: &[String],
    records: &[RunRecord],
    roc_svg: &str,
    detection_svg: &str,
    kept_series: usize,
) -> String {
    let e = html_escape;
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
<title>ema montecarlo</title><style>{}</style></head><body>\n\
<h1>Monte Carlo campaign</h1><p>{}</p><p><code>{}</code> (ema {})</p>\
<p>Dispersed: {}.</p>",
        crate::report::CSS,
        e(&info.campaign),
        e(&info.command_line),
        e(&info.version),
        e(&info.dispersion)
    );
    let _ = write!(
        h,
        "<h2>False alarms and detections</h2><p>Per class and monitor: the runs it flagged \
(normal operation: a flag at any time, a false alarm; a fault: its first flag at or after the \
injection) with the exact 95 % Clopper-Pearson interval; for normal operation the one-sided 95 % \
upper bound of the false-alarm probability per run; the latency percentiles (nearest rank) from \
the injection. The PTMs are measured as Table 2 measures them: their flag does not engage the \
fail-safe mode. Every monitor's row is in <code>summary.csv</code>.</p>\
<table><tr><th>class</th><th>monitor</th><th>runs</th><th>flagged</th><th>probability \
[95 % CI]</th><th>upper 95 %</th><th>p50, s</th><th>p90, s</th><th>p99, s</th><th>max, s</th></tr>"
    );
    for r in summary
        .iter()
        .filter(|r| r.monitor == "any" || detectors.contains(&r.monitor))
    {
        let _ = write!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{} [{}, {}]</td><td>{}</td>\
<td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            e(&r.class),
            e(&r.monitor),
            r.runs,
            r.flagged,
            pct(r.probability),
            pct(r.ci95.0),
            pct(r.ci95.1),
            r.upper95.map_or_else(String::new, pct),
            secs(r.latency_s[0]),
            secs(r.latency_s[1]),
            secs(r.latency_s[2]),
            secs(r.latency_s[3]),
        );
    }
    h.push_str("</table>");
    let _ = write!(
        h,
        "<h2>ROC</h2><p>Detection probability (a fault run that flags at all) against \
false-alarm probability (a normal run that flags) as the PTMs' threshold <code>u_th</code> \
varies (the counter threshold fixed), computed from each run's recorded residual, not by \
re-simulating; the cross marks the configured threshold. The points \
are in <code>roc.csv</code>.</p><figure>{roc_svg}</figure>\
<h2>Detection per fault class</h2><figure>{detection_svg}</figure>"
    );
    let failed: Vec<&RunRecord> = records.iter().filter(|r| !r.met).collect();
    let _ = write!(
        h,
        "<h2>Runs that missed their expectation</h2><p>{} of {} runs (normal operation: any \
flag or isolation; a fault: a flag before it, or none after it). Their whole time series are \
in <code>failed_runs.parquet</code> (the first {} by index); any run replays alone with \
its command.</p><table><tr><th>run</th><th>class</th><th>fault</th><th>command</th></tr>",
        failed.len(),
        records.len(),
        kept_series
    );
    for r in failed.iter().take(30) {
        let _ = write!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td><code>{}</code></td></tr>",
            r.index,
            e(&r.class),
            e(&r.fault),
            e(&r.command)
        );
    }
    h.push_str("</table></body></html>\n");
    h
}
