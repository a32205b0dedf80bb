//! The detection and isolation matrix of `ema faults` as a figure
//! (`fault_matrix.svg`: faults against monitors, each cell the monitor's
//! latency from the injection, blank where it did not flag, then what was
//! isolated and the final mode) and as a section of a report
//! ([`ema_campaign::matrix`] runs it).
//!
//! The figure is a table drawn as SVG text and rectangles: nothing in it
//! needs axes or scales.

use std::fmt::Write as _;

use ema_campaign::matrix::{INJECTION_S, MatrixRow};
use ema_monitor::Mode;

use crate::report::html_escape;

/// The figure's file name.
pub const FILE_NAME: &str = "fault_matrix.svg";

const ROW_H: usize = 16;
const FAULT_W: usize = 190;
const CELL_W: usize = 62;
const ISOLATED_W: usize = 200;
const MODE_W: usize = 96;
const HEAD_H: usize = 52;

/// What the matrix shows, counted: faults isolated as themselves, as
/// another fault, detected but not isolated, not seen at all, and normal
/// operation's alarms (monitors that flagged without a fault).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct MatrixCounts {
    /// Faults isolated as themselves.
    pub isolated: usize,
    /// Faults isolated as another fault (or as more than themselves).
    pub misisolated: usize,
    /// Faults isolated as one these sensors cannot tell from them (a
    /// sensor stuck at its open reading, isolated as open).
    pub indistinguishable: usize,
    /// Faults a monitor flagged without any isolation.
    pub detected_only: usize,
    /// Faults no monitor flagged.
    pub unseen: usize,
    /// Monitors that flagged in normal operation.
    pub false_alarms: usize,
    /// Faults isolated as themselves, tolerated by the design, that still
    /// end in `fail_safe` (a PTM flagged before or after the isolation).
    pub tolerated_fail_safe: usize,
}

impl MatrixCounts {
    /// The counts as the terminal says them (`ema faults`, `ema
    /// reproduce`), `marks` adding the matrix's signs (`(*)`, `(=)`).
    #[must_use]
    pub fn sentence(&self, marks: bool) -> String {
        let (another, same) = if marks { (" (*)", " (=)") } else { ("", "") };
        format!(
            "{} isolated as themselves ({} tolerated yet ending in fail_safe), {} as another \
             fault{another}, {} as an indistinguishable one{same}, {} detected but not \
             isolated, {} unseen; {} monitor flags in normal operation",
            self.isolated,
            self.tolerated_fail_safe,
            self.misisolated,
            self.indistinguishable,
            self.detected_only,
            self.unseen,
            self.false_alarms
        )
    }

    /// The counts of `rows`.
    pub fn of(rows: &[MatrixRow]) -> Self {
        let mut c = Self::default();
        for r in rows {
            let flagged = r.monitors.iter().filter(|(_, l)| l.is_some()).count();
            match r.fault {
                None => c.false_alarms += flagged,
                Some(_) if r.correct => {
                    c.isolated += 1;
                    if r.tolerated && r.final_mode == Mode::FailSafe {
                        c.tolerated_fail_safe += 1;
                    }
                }
                Some(_) if r.indistinguishable => c.indistinguishable += 1,
                Some(_) if !r.isolated_as.is_empty() => c.misisolated += 1,
                Some(_) if flagged > 0 => c.detected_only += 1,
                Some(_) => c.unseen += 1,
            }
        }
        c
    }
}

/// A flag cell's fill: deeper the sooner the monitor flagged (within
/// 0.5 s, within 2 s, later); a flag without a fault (normal operation, or
/// before the injection) in red.
fn flag_fill(fault: bool, l: f64) -> &'static str {
    if !fault || l < 0.0 {
        "#f4a582"
    } else if l <= 0.5 {
        "#4393c3"
    } else if l <= 2.0 {
        "#92c5de"
    } else {
        "#d1e5f0"
    }
}

/// The figure, titled with `run` (what it was run on: `averaged
/// fidelity, seed 0`).
pub fn render(rows: &[MatrixRow], run: &str) -> String {
    let names: Vec<&str> = rows
        .first()
        .map(|r| r.monitors.iter().map(|(n, _)| *n).collect())
        .unwrap_or_default();
    let width = FAULT_W + CELL_W * names.len() + ISOLATED_W + MODE_W;
    let height = HEAD_H + ROW_H * rows.len() + 8 + ROW_H * 2;
    let mut s = String::new();
    let _ = write!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" height=\"{height}\" \
         viewBox=\"0 0 {width} {height}\" font-family=\"sans-serif\" font-size=\"11\">\n\
         <rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    );
    let text = |s: &mut String, x: usize, y: usize, anchor: &str, t: &str| {
        let _ = writeln!(
            s,
            "<text x=\"{x}\" y=\"{y}\" text-anchor=\"{anchor}\">{}</text>",
            html_escape(t)
        );
    };
    let _ = writeln!(
        s,
        "<text x=\"4\" y=\"14\" font-weight=\"bold\">Fault at {INJECTION_S} s ({}): each \
         monitor's first flag, s after the injection</text>",
        html_escape(run)
    );
    let y_head = HEAD_H - 6;
    text(&mut s, 4, y_head, "start", "fault");
    // Staggered, so that a name wider than its cell (`con_watchdog`)
    // overlaps neither its neighbours nor "isolated as".
    for (k, n) in names.iter().enumerate() {
        text(
            &mut s,
            FAULT_W + CELL_W * k + CELL_W / 2,
            y_head - 13 * (k % 2),
            "middle",
            n,
        );
    }
    let x_iso = FAULT_W + CELL_W * names.len();
    text(&mut s, x_iso + 4, y_head, "start", "isolated as");
    text(
        &mut s,
        x_iso + ISOLATED_W + 4,
        y_head,
        "start",
        "final mode",
    );
    for (i, r) in rows.iter().enumerate() {
        let y = HEAD_H + ROW_H * i;
        if i % 2 == 1 {
            let _ = writeln!(
                s,
                "<rect x=\"0\" y=\"{y}\" width=\"{width}\" height=\"{ROW_H}\" fill=\"#f4f4f4\"/>"
            );
        }
        let base = y + ROW_H - 4;
        text(&mut s, 4, base, "start", &r.fault_name());
        for (k, (_, l)) in r.monitors.iter().enumerate() {
            if let Some(l) = l {
                let x = FAULT_W + CELL_W * k;
                let fill = flag_fill(r.fault.is_some(), *l);
                let _ = writeln!(
                    s,
                    "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{fill}\"/>",
                    x + 1,
                    y + 1,
                    CELL_W - 2,
                    ROW_H - 2
                );
                text(&mut s, x + CELL_W / 2, base, "middle", &format!("{l:.3}"));
            }
        }
        let (mark, colour) = match (r.fault, r.correct) {
            (_, true) => ("", "#1a9850"),
            (Some(_), false) if r.indistinguishable => ("= ", "#b8860b"),
            (Some(_), false) if r.isolated_as.is_empty() => ("", "#777777"),
            _ => ("", "#d73027"),
        };
        let iso = if r.isolated_as.is_empty() {
            "-".to_string()
        } else {
            format!("{mark}{}", r.isolated_as)
        };
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{base}\" fill=\"{colour}\">{}</text>",
            x_iso + 4,
            html_escape(&iso)
        );
        let mode_colour = match r.final_mode {
            Mode::Normal => "#000000",
            Mode::FailOperative => "#b35806",
            Mode::FailSafe => "#b2182b",
        };
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{base}\" fill=\"{mode_colour}\">{}</text>",
            x_iso + ISOLATED_W + 4,
            r.final_mode.name()
        );
    }
    // The legend.
    let y = HEAD_H + ROW_H * rows.len() + ROW_H + 4;
    let mut x = 4;
    for (fill, label) in [
        ("#4393c3", "flag within 0.5 s"),
        ("#92c5de", "within 2 s"),
        ("#d1e5f0", "later"),
        ("#f4a582", "a flag without the fault"),
    ] {
        let _ = writeln!(
            s,
            "<rect x=\"{x}\" y=\"{}\" width=\"12\" height=\"10\" fill=\"{fill}\"/>",
            y - 9
        );
        text(&mut s, x + 16, y, "start", label);
        x += 150;
    }
    text(
        &mut s,
        x,
        y,
        "start",
        "isolated as: green the injected fault, red another, - none",
    );
    s.push_str("</svg>\n");
    s
}

/// The report's section: a heading, what the matrix counts, the figure.
pub fn section_html(rows: &[MatrixRow], svg: &str) -> String {
    let c = MatrixCounts::of(rows);
    let faults = rows.iter().filter(|r| r.fault.is_some()).count();
    format!(
        "<h2>The detection and isolation matrix</h2>\n<p>Every fault kind once, injected at \
         {INJECTION_S} s on the trainer profile (<code>ema faults</code>), one run each at the \
         campaign's seed and fidelity: of {faults} faults, {} isolated as themselves ({} of them \
         tolerated by the design yet ending in <code>fail_safe</code>: a PTM flagged too), {} \
         isolated as another fault, {} as one these sensors cannot tell from it (a sensor stuck at \
         its open reading, isolated as open; amber, marked =), {} detected but not isolated, {} seen by no monitor; {} \
         monitor flags in normal operation. Green: isolated as the injected fault; red: isolated \
         as another; grey: not isolated. A cell is the monitor's first flag, s after the \
         injection. Another injection time or seed can give another row: see the project's \
         isolation page.</p>\n<figure>{svg}</figure>\n",
        c.isolated,
        c.tolerated_fail_safe,
        c.misisolated,
        c.indistinguishable,
        c.detected_only,
        c.unseen,
        c.false_alarms
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use ema_sim::FaultKind;

    fn row(fault: Option<FaultKind>, isolated: &str, correct: bool, l: Option<f64>) -> MatrixRow {
        MatrixRow {
            fault,
            ptm_latency_s: None,
            isolated_as: isolated.into(),
            isolation_latency_s: l,
            final_mode: Mode::FailOperative,
            correct,
            monitors: vec![("olm", None), ("coil", l)],
            tolerated: true,
            indistinguishable: false,
        }
    }

    #[test]
    fn the_counts_and_the_figure() {
        let rows = [
            row(None, "", true, None),
            row(Some(FaultKind::Jam), "jam", true, Some(0.2)),
            row(Some(FaultKind::LinkLoss), "jam", false, Some(0.1)),
            row(Some(FaultKind::ConOutputError), "", false, Some(0.3)),
            row(Some(FaultKind::Jam), "", false, None),
            MatrixRow {
                indistinguishable: true,
                ..row(
                    Some(FaultKind::SensorStuck {
                        sensor: ema_sim::SensorId::CsA1,
                    }),
                    "sensor_open:cs_a1",
                    false,
                    Some(0.1),
                )
            },
        ];
        assert_eq!(
            MatrixCounts::of(&rows),
            MatrixCounts {
                isolated: 1,
                misisolated: 1,
                indistinguishable: 1,
                detected_only: 1,
                unseen: 1,
                false_alarms: 0,
                tolerated_fail_safe: 0,
            }
        );
        let svg = render(&rows, "averaged fidelity, seed 0");
        assert!(svg.starts_with("<svg") && svg.ends_with("</svg>\n"));
        assert!(svg.contains(">link_loss<") && svg.contains(">0.300<"));
        let html = section_html(&rows, &svg);
        assert!(
            html.contains("of 5 faults, 1 isolated as themselves"),
            "{html}"
        );
    }
}
