//! The campaign's tables and report: `table1.csv`, `table2.csv`,
//! `table2.md`, Table 2 in the paper's layout for the terminal, and the
//! self-contained `report.html`.

use std::fmt::Write as _;

use crate::figures::Normalisation;
use ema_campaign::metrics::{
    Agreement, Margin, MonitorId, PatternCheck, Table2Case, Table2Row, pattern_checks,
};

/// One row of Table 1 (a monitor parameter as used).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ParamRow {
    /// Name, as the paper writes it (`theta_sat`, `u_th`).
    pub parameter: String,
    /// Unit (`rad`, `rad/s`, `-`).
    pub unit: String,
    /// The value each monitor of [`Table1::monitors`] uses (`None`: not
    /// applicable).
    pub values: Vec<Option<String>>,
    /// Where it comes from.
    pub derivation: String,
}

/// Table 1 as used: one column per monitor of the lane.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Table1 {
    /// The monitors, in the lane's order.
    pub monitors: Vec<MonitorId>,
    /// The rows.
    pub rows: Vec<ParamRow>,
}

/// One line of the actuator's key data shown in the report.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct KeyDatum {
    /// What it is.
    pub quantity: String,
    /// Its value, formatted.
    pub value: String,
    /// Its unit.
    pub unit: String,
}

/// A CSV field: quoted when it holds a comma, a quote or a line break.
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn opt_s(v: Option<f64>) -> String {
    v.map_or_else(String::new, |x| format!("{x:.3}"))
}

/// The header of `table2.csv`.
pub const TABLE2_HEADER: &str =
    "case,monitor,detected,latency_s,latency_from_injection_s,paper_latency_s,max_count_ratio";

/// `table2.csv`: one row per case and monitor. Latencies in s with three
/// decimals (the MON lane samples every 4 ms), empty when not detected; the
/// paper's value empty for "n.d.".
pub fn table2_csv(rows: &[Table2Row]) -> String {
    let mut s = String::from(TABLE2_HEADER);
    s.push('\n');
    for r in rows {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{:.3}",
            r.case.as_str(),
            r.monitor.as_str(),
            r.detected,
            opt_s(r.latency_s),
            opt_s(r.latency_from_injection_s),
            r.paper_latency_s
                .map_or_else(String::new, |x| format!("{x}")),
            r.max_count_ratio
        );
    }
    s
}

/// `table1.csv`: `parameter,unit,<monitor>...,derivation`, one column per
/// monitor of the lane (for the project's lane `parameter,unit,olm,ilm,
/// derivation`; empty: not applicable).
pub fn table1_csv(t: &Table1) -> String {
    let mut s = String::from("parameter,unit");
    for m in &t.monitors {
        s.push(',');
        s.push_str(m.name);
    }
    s.push_str(",derivation\n");
    for r in &t.rows {
        let _ = write!(s, "{},{}", csv_field(&r.parameter), csv_field(&r.unit));
        for v in &r.values {
            let _ = write!(s, ",{}", csv_field(v.as_deref().unwrap_or("")));
        }
        let _ = writeln!(s, ",{}", csv_field(&r.derivation));
    }
    s
}

/// The monitors of `rows`, in the order they first appear (the lane's).
fn monitors_of(rows: &[Table2Row]) -> Vec<MonitorId> {
    let mut out: Vec<MonitorId> = Vec::new();
    for r in rows {
        if !out.contains(&r.monitor) {
            out.push(r.monitor);
        }
    }
    out
}

/// The row of `rows` for a case and monitor.
fn find(rows: &[Table2Row], case: Table2Case, monitor: MonitorId) -> Option<&Table2Row> {
    rows.iter().find(|r| r.case == case && r.monitor == monitor)
}

/// The paper's cell for a row.
fn paper_text(r: &Table2Row) -> String {
    if !r.monitor.in_paper() {
        return "—".to_string();
    }
    r.paper_latency_s
        .map_or_else(|| "n.d.".to_string(), |l| format!("{l} s"))
}

/// Our cell of Table 2 next to the paper's, `ours (paper)`, with `*` after
/// ours where it differs from the paper (detection pattern, or latency
/// outside a factor of two); and whether it has that `*`.
fn table2_cell(r: &Table2Row) -> (String, bool) {
    let differs = !matches!(r.agreement(), Agreement::Agrees | Agreement::NotInPaper);
    let flag = if differs { "*" } else { "" };
    (
        format!("{}{flag} ({})", r.latency_text(), paper_text(r)),
        differs,
    )
}

/// Table 2 as a Markdown table (`table2.md`, and the README's results
/// table): columns FM1 1st/2nd, FM2 1st/2nd, FM3, FM4; rows OLM and ILM;
/// the cells as on the terminal ([`table2_terminal`]). Normal operation and
/// the legend are not in it.
pub fn table2_markdown(rows: &[Table2Row]) -> String {
    let cases = &Table2Case::ALL[1..];
    let mut s = String::from("| monitor |");
    for c in cases {
        let _ = write!(s, " {} |", c.label());
    }
    s.push_str("\n| --- |");
    for _ in cases {
        s.push_str(" --- |");
    }
    s.push('\n');
    for m in monitors_of(rows) {
        let _ = write!(s, "| {} |", m.label());
        for &c in cases {
            let cell = find(rows, c, m).map_or_else(|| "-".to_string(), |r| table2_cell(r).0);
            let _ = write!(s, " {cell} |");
        }
        s.push('\n');
    }
    s
}

/// Table 2 in the paper's layout, for the terminal: columns FM1 1st/2nd,
/// FM2 1st/2nd, FM3, FM4; rows OLM and ILM; each cell "ours (paper)", with
/// `*` where ours differs from the paper's (detection pattern, or latency
/// outside a factor of two); then the normal-operation line.
pub fn table2_terminal(rows: &[Table2Row]) -> String {
    table2_terminal_under(rows, "")
}

/// [`table2_terminal`], its title saying what the table is run under
/// (`Table 2 (speed_limit_reading = capped): ...`; nothing for an empty
/// `under`).
pub fn table2_terminal_under(rows: &[Table2Row], under: &str) -> String {
    const W: usize = 19;
    let cases = &Table2Case::ALL[1..];
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Table 2{}: detection latency from the start of the manoeuvre next to the fault, ours (paper)",
        if under.is_empty() {
            String::new()
        } else {
            format!(" ({under})")
        }
    );
    let _ = write!(s, "{:5}", "");
    for c in cases {
        let _ = write!(s, "{:>W$}", c.label());
    }
    s.push('\n');
    let mut any_flag = false;
    let mut any_latched = false;
    for m in monitors_of(rows) {
        let _ = write!(s, "{:5}", m.label());
        for &c in cases {
            let cell = match find(rows, c, m) {
                Some(r) => {
                    let (cell, differs) = table2_cell(r);
                    any_flag |= differs;
                    any_latched |= r.latched_before;
                    cell
                }
                None => "-".to_string(),
            };
            let _ = write!(s, "{cell:>W$}");
        }
        s.push('\n');
    }
    let normal: Vec<&Table2Row> = rows
        .iter()
        .filter(|r| r.case == Table2Case::Normal)
        .collect();
    if !normal.is_empty() {
        let _ = write!(s, "normal operation:");
        for r in normal {
            let limit = match r.monitor.paper_normal_count_bound() {
                Some(b) => format!("paper < {:.0} %", 100.0 * b),
                None => "not in the paper".to_string(),
            };
            let _ = write!(
                s,
                " {} {}, counter peak {:.0} % of lat ({limit});",
                r.monitor.label(),
                if r.detected {
                    any_flag = true;
                    "FALSE ALARM*"
                } else {
                    "no false alarm"
                },
                100.0 * r.max_count_ratio
            );
        }
        s.pop();
        s.push('\n');
    }
    if any_flag {
        let _ = writeln!(
            s,
            "* differs from the paper: detected/not detected, or latency outside a factor of two"
        );
    }
    if any_latched {
        let _ = writeln!(
            s,
            "latched: the flag rose at the first fault and stays raised (fail-safe), so it cannot rise again"
        );
    }
    let checks = pattern_checks(rows);
    let passed = checks.iter().filter(|c| c.passed).count();
    let _ = writeln!(
        s,
        "the paper's pattern: {passed} of {} criteria met",
        checks.len()
    );
    for c in checks.iter().filter(|c| !c.passed) {
        let _ = writeln!(s, "  not met: {} ({})", c.criterion, c.detail);
    }
    s
}

fn pattern_html(h: &mut String, checks: &[PatternCheck]) {
    let _ = writeln!(
        h,
        "<h2>The paper's pattern</h2><table><tr><th class=\"l\">the paper shows</th>\
<th class=\"l\">this run</th><th>met</th></tr>"
    );
    for c in checks {
        let _ = writeln!(
            h,
            "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"{}\">{}</td></tr>",
            html_escape(c.criterion),
            html_escape(&c.detail),
            if c.passed { "ok" } else { "bad" },
            if c.passed { "yes" } else { "no" }
        );
    }
    h.push_str("</table>\n");
}

/// Escapes text for HTML.
pub fn html_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// One figure of the report.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportFigure {
    /// Its caption.
    pub caption: String,
    /// Its SVG document.
    pub svg: String,
}

/// One case's run statistics in the report.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportRun {
    /// The case name.
    pub case: String,
    /// The fault specifications.
    pub faults: Vec<String>,
    /// Wall time, s.
    pub wall_s: f64,
    /// Real-time factor.
    pub real_time_factor: f64,
    /// Energy from the supply, J.
    pub supply_j: f64,
    /// Energy-balance residual, J.
    pub residual_j: f64,
}

/// A second Table 2 in the report: the five cases run again under a
/// variant of the configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportVariant<'a> {
    /// What it is run under, as its heading says it
    /// (`speed_limit_reading = capped`).
    pub under: &'a str,
    /// What the report says of it, under its heading.
    pub note: &'a str,
    /// Its Table 2 rows.
    pub table2: &'a [Table2Row],
}

/// Everything `report.html` shows.
#[derive(Debug, Clone, PartialEq)]
pub struct Report<'a> {
    /// The `ema` version.
    pub version: &'a str,
    /// The exact command line.
    pub command_line: &'a str,
    /// Fidelity name.
    pub fidelity: &'a str,
    /// Seed.
    pub seed: u64,
    /// Table 1 as used.
    pub table1: &'a Table1,
    /// What Table 2 is run under, as its heading says it
    /// (`speed_limit_reading = per_volt`; empty: nothing said).
    pub table2_under: &'a str,
    /// Table 2 rows.
    pub table2: &'a [Table2Row],
    /// The second Table 2s, after the first and its pattern.
    pub variants: &'a [ReportVariant<'a>],
    /// The margins of the Table 2 rows, in the same order.
    pub margins: &'a [Margin],
    /// The actuator's key data.
    pub key_data: &'a [KeyDatum],
    /// The figures' normalisation.
    pub normalisation: &'a Normalisation,
    /// The figures, in order.
    pub figures: &'a [ReportFigure],
    /// Run statistics per case.
    pub runs: &'a [ReportRun],
    /// Wall time of the whole campaign, s.
    pub campaign_wall_s: f64,
    /// The design family's section (`ema reproduce --design-map`:
    /// [`crate::design_map::section_html`]), after the pattern's.
    pub design_map_html: Option<&'a str>,
    /// The detection and isolation matrix's section (HTML, from
    /// [`crate::fault_matrix::section_html`]), after the design map's.
    pub fault_matrix_html: Option<&'a str>,
}

pub(crate) const CSS: &str = "body{font-family:sans-serif;max-width:1250px;margin:2em auto;padding:0 1em;color:#222}\
table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:4px 8px;text-align:right}\
th{background:#eee}td.l,th.l{text-align:left}td.bad{background:#fde2e1}td.ok{background:#e5f5e0}\
figure{margin:2em 0}figure svg{max-width:100%;height:auto}figcaption{font-style:italic;margin-top:.3em}\
code,pre{background:#f4f4f4;padding:2px 4px}pre{padding:8px;overflow-x:auto}";

/// ` (under)`, or nothing for an empty `under`.
fn under_text(under: &str) -> String {
    if under.is_empty() {
        String::new()
    } else {
        format!(" ({})", html_escape(under))
    }
}

/// Table 2 as an HTML table: ours beside the paper's, cell by cell.
fn table2_html(h: &mut String, rows: &[Table2Row]) {
    let e = html_escape;
    let _ = write!(h, "<table><tr><th class=\"l\">monitor</th>");
    let cases = &Table2Case::ALL[1..];
    for c in cases {
        let _ = write!(h, "<th colspan=\"2\">{}</th>", e(c.label()));
    }
    let _ = write!(h, "</tr><tr><th></th>");
    for _ in cases {
        let _ = write!(h, "<th>ours</th><th>paper</th>");
    }
    h.push_str("</tr>\n");
    for m in monitors_of(rows) {
        let _ = write!(h, "<tr><th class=\"l\">{}</th>", m.label());
        for &c in cases {
            match find(rows, c, m) {
                Some(row) => {
                    let class = match row.agreement() {
                        Agreement::Agrees => "ok",
                        Agreement::NotInPaper => "na",
                        _ => "bad",
                    };
                    let ours = match (row.detected, row.latency_s, row.latency_from_injection_s) {
                        (true, Some(l), Some(li)) => {
                            format!("{l:.2} s, from injection {li:.2} s")
                        }
                        _ => row.latency_text(),
                    };
                    let _ = write!(
                        h,
                        "<td class=\"{class}\">{}</td><td>{}</td>",
                        e(&ours),
                        e(&paper_text(row))
                    );
                }
                None => h.push_str("<td>-</td><td>-</td>"),
            }
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table>\n");
}

/// The second Table 2s: each under its heading, with its note, and the
/// paper's pattern in one line (and the criteria not met).
fn variants_html(h: &mut String, variants: &[ReportVariant<'_>]) {
    for v in variants {
        let _ = writeln!(
            h,
            "<h2>Table 2{}</h2><p>{}</p>",
            under_text(v.under),
            html_escape(v.note)
        );
        table2_html(h, v.table2);
        let checks = pattern_checks(v.table2);
        let _ = write!(
            h,
            "<p>The paper's pattern: {} of {} criteria met",
            checks.iter().filter(|c| c.passed).count(),
            checks.len()
        );
        let missed: Vec<String> = checks
            .iter()
            .filter(|c| !c.passed)
            .map(|c| format!("{} ({})", html_escape(c.criterion), html_escape(&c.detail)))
            .collect();
        if missed.is_empty() {
            h.push_str(".</p>\n");
        } else {
            let _ = writeln!(h, "; not met: {}.</p>", missed.join("; "));
        }
    }
}

/// The self-contained HTML report (figures inline, no network resources).
pub fn report_html(r: &Report<'_>) -> String {
    let e = html_escape;
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
<title>ema reproduce: Di Rito and Schettini (2018), Table 2 and Figures 5-13</title><style>{CSS}</style></head><body>\n"
    );
    let _ = writeln!(
        h,
        "<h1>Position-tracking monitors on the reference actuator: the paper's test campaign</h1>\
<p>Rerun of the test campaign of Di Rito and Schettini (2018): five cases (normal operation, FM1 open coils, \
FM2 short coils, FM3 magnet degradation, FM4 supply decrease) on the trainer profile, with the outer loop \
monitor (OLM) and the inner loop monitor (ILM) at the Table 1 parameters.</p>"
    );
    let _ = writeln!(
        h,
        "<p>Produced by <code>ema {}</code> with<br><code>{}</code><br>fidelity <b>{}</b>, seed {}, \
campaign wall time {:.2} s.</p>",
        e(r.version),
        e(r.command_line),
        e(r.fidelity),
        r.seed,
        r.campaign_wall_s
    );

    // Table 2.
    let _ = writeln!(
        h,
        "<h2>Table 2: fault detection latency{}</h2><p>Latency from the start of the manoeuvre next to the \
fault injection, as the paper measures it, then from the injection itself. n.d.: not detected. \
latched: the flag rose at the first fault and stays raised (the fail-safe mode), so it cannot rise again. \
Cells in red differ from the paper's: a detection where the paper has none or the reverse, or a latency \
outside a factor of two of the paper's.</p>",
        under_text(r.table2_under)
    );
    table2_html(&mut h, r.table2);
    pattern_html(&mut h, &pattern_checks(r.table2));
    variants_html(&mut h, r.variants);
    if let Some(section) = r.design_map_html {
        h.push_str(section);
    }
    if let Some(section) = r.fault_matrix_html {
        h.push_str(section);
    }
    // Normal operation and the margins behind each cell.
    let _ = writeln!(
        h,
        "<h2>Margins</h2><p>How close each monitor came to its thresholds. Before the first fault \
(over the whole run in normal operation): the counter peak as a fraction of <code>lat</code> (the \
paper: in normal operation below 40 % for the OLM and 30 % for the ILM, no false alarm) and the \
residual peak as a fraction of <code>u_th</code>. In the row's window (from its injection to the \
next one, or to the end): the residual and counter peaks. A residual above <code>u_th</code> \
raises the counter by 2 and a sample below lowers it by 1, so a residual peak above 100 % with a \
counter peak below 100 % is a near miss.</p>\
<table><tr><th class=\"l\">case</th><th class=\"l\">monitor</th><th>detected</th>\
<th>before: count / lat</th><th>before: u / u_th</th><th>window: u / u_th</th>\
<th>window: count / lat</th></tr>"
    );
    for row in r.table2 {
        let bad = row.case == Table2Case::Normal
            && (row.detected
                || row
                    .monitor
                    .paper_normal_count_bound()
                    .is_some_and(|b| row.max_count_ratio >= b));
        let m = r
            .margins
            .iter()
            .find(|m| m.case == row.case && m.monitor == row.monitor);
        let pct =
            |x: Option<f64>| x.map_or_else(|| "-".to_string(), |x| format!("{:.0} %", 100.0 * x));
        let _ = writeln!(
            h,
            "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{}</td><td class=\"{}\">{:.0} %</td>\
<td>{}</td><td>{}</td><td>{}</td></tr>",
            row.case.as_str(),
            row.monitor.as_str(),
            if row.latched_before {
                "latched".to_string()
            } else {
                row.detected.to_string()
            },
            if bad { "bad" } else { "ok" },
            100.0 * row.max_count_ratio,
            pct(m.map(|m| m.residual_before_ratio)),
            pct(m.map(|m| m.residual_window_ratio)),
            pct(m.map(|m| m.count_window_ratio)),
        );
    }
    h.push_str("</table>\n");

    // Table 1.
    let _ = write!(
        h,
        "<h2>Table 1: monitor parameters used</h2><table><tr><th class=\"l\">parameter</th>\
<th class=\"l\">unit</th>"
    );
    for m in &r.table1.monitors {
        let _ = write!(h, "<th>{}</th>", e(m.label()));
    }
    let _ = writeln!(h, "<th class=\"l\">derivation</th></tr>");
    for p in &r.table1.rows {
        let na = "not applicable";
        let _ = write!(
            h,
            "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td>",
            e(&p.parameter),
            e(&p.unit)
        );
        for v in &p.values {
            let _ = write!(h, "<td>{}</td>", e(v.as_deref().unwrap_or(na)));
        }
        let _ = writeln!(h, "<td class=\"l\">{}</td></tr>", e(&p.derivation));
    }
    h.push_str("</table>\n");

    // Key data.
    let _ = writeln!(
        h,
        "<h2>The reference actuator: key data</h2><table><tr><th class=\"l\">quantity</th><th>value</th>\
<th class=\"l\">unit</th></tr>"
    );
    for k in r.key_data {
        let _ = writeln!(
            h,
            "<tr><td class=\"l\">{}</td><td>{}</td><td class=\"l\">{}</td></tr>",
            e(&k.quantity),
            e(&k.value),
            e(&k.unit)
        );
    }
    h.push_str("</table>\n");

    // Figures.
    let n = r.normalisation;
    let _ = writeln!(
        h,
        "<h2>Figures 5-13</h2><p>Normalised as the paper plots them: position divided by the end stroke \
theta_sat = {:.3} rad; motor speed by the nominal no-load motor speed at the nominal supply, {:.2} rad/s; \
phase currents by the CON lane's current limit, {:.3} A; hinge moment by {}, {:.3} N m. Dashed vertical lines: \
fault injections. Residuals are clipped at three times the larger threshold.</p>",
        n.theta_sat_rad,
        n.motor_speed_ref_rad_s,
        n.current_ref_a,
        e(&n.hinge_moment_ref_name),
        n.hinge_moment_ref_nm
    );
    for f in r.figures {
        let svg = f
            .svg
            .trim_start_matches(|c: char| c != '<')
            .trim_start_matches("<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
        let _ = writeln!(
            h,
            "<figure>{}<figcaption>{}</figcaption></figure>",
            svg.trim(),
            e(&f.caption)
        );
    }

    // Runs.
    let _ = writeln!(
        h,
        "<h2>Runs</h2><table><tr><th class=\"l\">case</th><th class=\"l\">faults</th><th>wall time [s]</th>\
<th>real-time factor</th><th>supply energy [J]</th><th>energy residual [J]</th></tr>"
    );
    for run in r.runs {
        let _ = writeln!(
            h,
            "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{:.2}</td><td>{:.1}</td><td>{:.3}</td><td>{:.2e}</td></tr>",
            e(&run.case),
            e(&if run.faults.is_empty() {
                "none".to_string()
            } else {
                run.faults.join(", ")
            }),
            run.wall_s,
            run.real_time_factor,
            run.supply_j,
            run.residual_j
        );
    }
    h.push_str("</table>\n</body></html>\n");
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(case: Table2Case, monitor: MonitorId, latency: Option<f64>, ratio: f64) -> Table2Row {
        Table2Row {
            case,
            monitor,
            detected: latency.is_some(),
            flag_time_s: latency.map(|l| 20.8 + l),
            latency_s: latency,
            latency_from_injection_s: latency,
            paper_latency_s: case.paper_latency_s(monitor),
            max_count_ratio: ratio,
            latched_before: false,
            after_fail_safe: false,
        }
    }

    fn rows() -> Vec<Table2Row> {
        let lat = |c: Table2Case, m: MonitorId| match (c, m) {
            (Table2Case::Fm1Second, _) => Some(1.2),
            (Table2Case::Fm2Second, _) => Some(0.096),
            (Table2Case::Fm3, MonitorId::ILM) => Some(1.0),
            (Table2Case::Fm4, _) => Some(0.25),
            _ => None,
        };
        Table2Case::ALL
            .iter()
            .flat_map(|&c| MonitorId::PAPER.map(|m| row(c, m, lat(c, m), 0.15)))
            .collect()
    }

    #[test]
    fn table2_csv_format() {
        let s = table2_csv(&rows());
        let lines: Vec<&str> = s.lines().collect();
        assert_eq!(lines[0], TABLE2_HEADER);
        assert_eq!(lines.len(), 15);
        assert_eq!(lines[1], "normal,olm,false,,,,0.150");
        assert_eq!(lines[3], "fm1_1st,olm,false,,,,0.150");
        assert_eq!(lines[5], "fm1_2nd,olm,true,1.200,1.200,1.04,0.150");
        assert_eq!(lines[10], "fm2_2nd,ilm,true,0.096,0.096,0.1,0.150");
        assert_eq!(lines[11], "fm3,olm,false,,,,0.150");
        assert_eq!(lines[12], "fm3,ilm,true,1.000,1.000,0.41,0.150");
        assert_eq!(lines[14], "fm4,ilm,true,0.250,0.250,0.2,0.150");
    }

    #[test]
    fn table1_csv_quotes_commas() {
        let s = table1_csv(&Table1 {
            monitors: MonitorId::PAPER.to_vec(),
            rows: vec![ParamRow {
                parameter: "alpha_sat".into(),
                unit: "rad/s^2".into(),
                values: vec![None, Some("121.671".into())],
                derivation: "system data (acceleration at current limit, eq. 3)".into(),
            }],
        });
        assert_eq!(
            s,
            "parameter,unit,olm,ilm,derivation\nalpha_sat,rad/s^2,,121.671,\"system data (acceleration at current limit, eq. 3)\"\n"
        );
    }

    #[test]
    fn terminal_table_in_the_paper_layout() {
        let t = table2_terminal(&rows());
        assert!(t.starts_with("Table 2: detection latency"), "{t}");
        let under = table2_terminal_under(&rows(), "speed_limit_reading = capped");
        assert!(
            under.starts_with("Table 2 (speed_limit_reading = capped): detection latency"),
            "{under}"
        );
        assert_eq!(
            under.lines().skip(1).collect::<Vec<_>>(),
            t.lines().skip(1).collect::<Vec<_>>()
        );
        let lines: Vec<&str> = t.lines().collect();
        assert!(lines[1].contains("FM1 1st") && lines[1].contains("FM4"));
        assert!(lines[2].starts_with("OLM"));
        assert!(lines[2].contains("n.d. (n.d.)"));
        assert!(lines[2].contains("1.20 s (1.04 s)"));
        assert!(lines[2].contains("0.10 s (0.1 s)"));
        assert!(lines[3].starts_with("ILM"));
        // FM3 ILM: 1.0 s against 0.41 s is outside a factor of two.
        assert!(lines[3].contains("1.00 s* (0.41 s)"), "{}", lines[3]);
        assert!(lines[4].contains("OLM no false alarm, counter peak 15 % of lat (paper < 40 %)"));
        assert!(lines[5].starts_with("* differs"));
        // Latencies may differ from the paper's and the pattern still hold.
        assert_eq!(lines[6], "the paper's pattern: 6 of 6 criteria met");
        assert_eq!(lines.len(), 7);
        let mut bad = rows();
        bad.retain(|r| r.case != Table2Case::Fm3);
        let t = table2_terminal(&bad);
        assert!(t.contains("the paper's pattern: 5 of 6 criteria met\n  not met: FM3: detected by the ILM only (OLM missing, ILM missing)"), "{t}");
    }

    /// A monitor the paper does not have gets its own row, compared with
    /// nothing: "(—)", and no `*`.
    #[test]
    fn a_monitor_not_in_the_paper_is_compared_with_nothing() {
        let dem = MonitorId {
            name: "dem",
            label: "DEM",
        };
        let mut rows = rows();
        rows.push(row(Table2Case::Fm4, dem, Some(0.3), 0.1));
        rows.push(row(Table2Case::Fm3, dem, None, 0.1));
        let t = table2_terminal(&rows);
        let line = t.lines().find(|l| l.starts_with("DEM")).expect("a DEM row");
        assert!(
            line.contains("0.30 s (—)") && line.contains("n.d. (—)"),
            "{line}"
        );
        assert!(!line.contains('*'), "{line}");
        assert!(table2_markdown(&rows).contains("| DEM |"));
    }

    #[test]
    fn a_flag_latched_at_the_first_fault_shows_as_latched() {
        let mut rs = rows();
        for r in rs.iter_mut() {
            if r.monitor == MonitorId::ILM {
                match r.case {
                    Table2Case::Fm2First => {
                        r.detected = true;
                        r.latency_s = Some(0.16);
                    }
                    Table2Case::Fm2Second => {
                        r.detected = false;
                        r.latency_s = None;
                        r.latched_before = true;
                    }
                    _ => {}
                }
            }
        }
        let t = table2_terminal(&rs);
        let ilm = t.lines().find(|l| l.starts_with("ILM")).expect("ILM row");
        assert!(
            ilm.contains("0.16 s* (n.d.)") && ilm.contains("latched* (0.1 s)"),
            "{ilm}"
        );
        assert!(
            t.contains("\nlatched: the flag rose at the first fault"),
            "{t}"
        );
        // Without a latched row there is no legend line for it.
        assert!(!table2_terminal(&rows()).contains("latched"));
    }

    #[test]
    fn html_is_self_contained_and_flags_differences() {
        let n = Normalisation {
            theta_sat_rad: 0.524,
            motor_speed_ref_rad_s: 83.76,
            current_ref_a: 4.0,
            hinge_moment_ref_nm: 30.0,
            hinge_moment_ref_name: "the stall torque <at the output>".into(),
            hinge_moment_ref_short: "H(theta_sat)",
        };
        let figures = [ReportFigure {
            caption: "Figure 5".into(),
            svg: "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg width=\"10\"></svg>".into(),
        }];
        let rows = rows();
        // The variant: FM3 not seen.
        let capped: Vec<Table2Row> = rows
            .iter()
            .map(|r| match r.case {
                Table2Case::Fm3 => row(r.case, r.monitor, None, 0.15),
                _ => *r,
            })
            .collect();
        let margins: Vec<Margin> = rows
            .iter()
            .map(|r| Margin {
                case: r.case,
                monitor: r.monitor,
                residual_before_ratio: 0.25,
                residual_window_ratio: if r.detected { 3.5 } else { 0.96 },
                count_window_ratio: if r.detected { 1.0 } else { 0.05 },
            })
            .collect();
        let html = report_html(&Report {
            version: "0.1.0",
            command_line: "ema reproduce --out 'a b'",
            fidelity: "switching",
            seed: 0,
            table1: &Table1 {
                monitors: MonitorId::PAPER.to_vec(),
                rows: vec![],
            },
            table2_under: "speed_limit_reading = per_volt",
            table2: &rows,
            variants: &[ReportVariant {
                under: "speed_limit_reading = capped",
                note: "Read <capped>.",
                table2: &capped,
            }],
            margins: &margins,
            key_data: &[KeyDatum {
                quantity: "end stroke".into(),
                value: "0.524".into(),
                unit: "rad".into(),
            }],
            normalisation: &n,
            figures: &figures,
            runs: &[],
            campaign_wall_s: 4.2,
            design_map_html: Some("<h2>The design family</h2>\n"),
            fault_matrix_html: Some("<h2>The detection and isolation matrix</h2>\n"),
        });
        assert!(html.starts_with("<!DOCTYPE html>"));
        assert!(html.ends_with("</html>\n"));
        assert!(!html.contains("http://") && !html.contains("https://") && !html.contains("src="));
        assert!(html.contains("<figure><svg width=\"10\"></svg><figcaption>Figure 5</figcaption>"));
        assert!(!html.contains("<?xml"));
        assert!(html.contains("ema reproduce --out &#39;a b&#39;"));
        assert!(html.contains("the stall torque &lt;at the output&gt;"));
        assert!(
            html.contains("<td class=\"bad\">1.00 s, from injection 1.00 s</td><td>0.41 s</td>")
        );
        assert!(html.contains("<td class=\"ok\">0.10 s, from injection 0.10 s</td><td>0.1 s</td>"));
        assert!(html.contains("<h2>The paper's pattern</h2>"));
        assert!(html.contains("<h2>Margins</h2>"));
        let at = |needle: &str| html.find(needle).unwrap();
        assert!(at("<h2>The paper's pattern</h2>") < at("<h2>The design family</h2>"));
        assert!(at("<h2>The design family</h2>") < at("<h2>Margins</h2>"));
        assert!(
            html.contains("<td>25 %</td><td>96 %</td><td>5 %</td></tr>"),
            "a near miss's margins"
        );
        assert!(html.contains("FM3: detected by the ILM only</td><td class=\"l\">OLM n.d., ILM 1.00 s</td><td class=\"ok\">yes"));
        assert!(html.contains(
            "<h2>Table 2: fault detection latency (speed_limit_reading = per_volt)</h2>"
        ));
        // The second Table 2, after the first's pattern, before the margins.
        let second = html
            .find("<h2>Table 2 (speed_limit_reading = capped)</h2><p>Read &lt;capped&gt;.</p>")
            .expect("the second Table 2");
        assert!(html.find("<h2>The paper's pattern</h2>").unwrap() < second);
        assert!(second < html.find("<h2>Margins</h2>").unwrap());
        let tail = &html[second..];
        assert!(
            tail.contains("<td class=\"bad\">n.d.</td><td>0.41 s</td>"),
            "{tail}"
        );
        assert!(
            tail.contains(
                "<p>The paper's pattern: 5 of 6 criteria met; not met: FM3: detected by the ILM only (OLM n.d., ILM n.d.).</p>"
            ),
            "{tail}"
        );
    }
}
