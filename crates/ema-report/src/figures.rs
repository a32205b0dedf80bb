//! SVG figures in the spirit of the paper's Figures 5-13: for each set of
//! cases (normal; FM1 and FM2; FM3 and FM4), the actuator position and motor
//! speed, the motor currents and aerodynamic load, and the PTM residuals and
//! fault-state counters, in normalised quantities, with fault times marked.

use plotters::coord::Shift;
use plotters::prelude::*;
use serde::Serialize;

use ema_campaign::cases::Case;
use ema_sim::Timeseries;

/// The references the figures divide by (the paper plots normalised
/// quantities; the report and `docs/campaign.md` state these).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Normalisation {
    /// Position reference: the end stroke `theta_sat`, rad.
    pub theta_sat_rad: f64,
    /// Motor-speed reference: the nominal no-load motor speed at the nominal
    /// supply, rad/s.
    pub motor_speed_ref_rad_s: f64,
    /// Current reference: the CON lane's current limit, A.
    pub current_ref_a: f64,
    /// Hinge-moment reference, N m.
    pub hinge_moment_ref_nm: f64,
    /// What the hinge-moment reference is (e.g. "the actuator's stall
    /// torque at the output").
    pub hinge_moment_ref_name: String,
    /// The same in a few characters, for an axis label (`H(theta_sat)`).
    pub hinge_moment_ref_short: &'static str,
}

/// One case's run, as a figure draws it.
#[derive(Debug, Clone, Copy)]
pub struct CaseRun<'a> {
    /// The case.
    pub case: Case,
    /// Its time series.
    pub ts: &'a Timeseries,
    /// Its fault injection times, s.
    pub injections_s: &'a [f64],
}

/// The three kinds of figure of each set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FigureKind {
    /// Actuator position (demand and surface) and motor speed (Figures 5, 8, 11).
    PositionSpeed,
    /// Motor phase currents and aerodynamic load (Figures 6, 9, 12).
    CurrentLoad,
    /// PTM residuals with thresholds, and counters with `lat` (Figures 7, 10, 13).
    Monitors,
}

impl FigureKind {
    /// All kinds, in the paper's order.
    pub const ALL: [FigureKind; 3] = [
        FigureKind::PositionSpeed,
        FigureKind::CurrentLoad,
        FigureKind::Monitors,
    ];

    fn slug(self) -> &'static str {
        match self {
            FigureKind::PositionSpeed => "position_speed",
            FigureKind::CurrentLoad => "current_load",
            FigureKind::Monitors => "ptm",
        }
    }

    fn what(self) -> &'static str {
        match self {
            FigureKind::PositionSpeed => "actuator position and motor speed",
            FigureKind::CurrentLoad => "motor current and aerodynamic load",
            FigureKind::Monitors => {
                "PTM residuals and fault-state counters (a flag latches at lat)"
            }
        }
    }
}

/// The sets of cases plotted together, as in the paper.
pub const FIGURE_SETS: [(&str, &[Case]); 3] = [
    ("normal", &[Case::Normal]),
    ("fm1_fm2", &[Case::Fm1, Case::Fm2]),
    ("fm3_fm4", &[Case::Fm3, Case::Fm4]),
];

/// A figure to draw: which set, which kind, and its number in the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FigureSpec {
    /// Index in [`FIGURE_SETS`].
    pub set: usize,
    /// The kind.
    pub kind: FigureKind,
}

impl FigureSpec {
    /// All nine figures, in the paper's order (Figures 5 to 13).
    pub fn all() -> Vec<FigureSpec> {
        (0..FIGURE_SETS.len())
            .flat_map(|set| {
                FigureKind::ALL
                    .into_iter()
                    .map(move |kind| FigureSpec { set, kind })
            })
            .collect()
    }

    /// The paper's figure number this one corresponds to (5-13).
    pub fn paper_number(self) -> usize {
        let k = FigureKind::ALL
            .iter()
            .position(|&k| k == self.kind)
            .unwrap_or(0);
        5 + 3 * self.set + k
    }

    /// The file name (`fm1_fm2_ptm.svg`).
    pub fn file_name(self) -> String {
        format!("{}_{}.svg", FIGURE_SETS[self.set].0, self.kind.slug())
    }

    /// The cases it shows.
    pub fn cases(self) -> &'static [Case] {
        FIGURE_SETS[self.set].1
    }

    /// Its caption.
    pub fn caption(self) -> String {
        let cases = match self.set {
            0 => "normal operation",
            1 => "FM1 and FM2 (1st fault at 10.4 s, 2nd at 20.8 s)",
            _ => "FM3 and FM4 (fault at 10.4 s)",
        };
        format!(
            "After the paper's Figure {}: {}, {}",
            self.paper_number(),
            self.kind.what(),
            cases
        )
    }
}

/// A figure could not be drawn.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("figure {figure}: {message}")]
pub struct FigureError {
    /// The figure's file name.
    pub figure: String,
    /// What went wrong.
    pub message: String,
}

/// Buckets of the min/max decimation: a figure keeps the extremes of every
/// bucket, so spikes survive while the SVG stays small.
const BUCKETS: usize = 700;

/// `(t, scale * v)` decimated to the min and max of each bucket, in time
/// order, with non-finite values dropped and values clamped to `clamp`.
fn decimate(t: &[f64], v: &[f64], scale: f64, clamp: (f64, f64)) -> Vec<(f64, f64)> {
    let n = t.len().min(v.len());
    let per = n.div_ceil(BUCKETS).max(1);
    let mut out = Vec::with_capacity(2 * BUCKETS + 2);
    let mut i = 0;
    while i < n {
        let end = (i + per).min(n);
        let (mut lo, mut hi): (Option<usize>, Option<usize>) = (None, None);
        for j in i..end {
            if !v[j].is_finite() {
                continue;
            }
            if lo.is_none_or(|k| v[j] < v[k]) {
                lo = Some(j);
            }
            if hi.is_none_or(|k| v[j] > v[k]) {
                hi = Some(j);
            }
        }
        let mut push = |j: usize| out.push((t[j], (scale * v[j]).clamp(clamp.0, clamp.1)));
        match (lo, hi) {
            (Some(a), Some(b)) if a == b => push(a),
            (Some(a), Some(b)) => {
                push(a.min(b));
                push(a.max(b));
            }
            _ => {}
        }
        i = end;
    }
    out
}

struct Series {
    label: String,
    color: RGBColor,
    dashed: bool,
    /// Stroke width of a solid line, px (dashed lines are 2).
    width: u32,
    points: Vec<(f64, f64)>,
}

struct Panel {
    title: String,
    y_label: String,
    y_range: (f64, f64),
    /// Decimals of the y tick labels.
    y_decimals: usize,
    series: Vec<Series>,
    markers_s: Vec<f64>,
}

const DEMAND: RGBColor = RGBColor(0, 0, 0);
const C_BLUE: RGBColor = RGBColor(31, 119, 180);
const C_RED: RGBColor = RGBColor(214, 39, 40);
const C_GREEN: RGBColor = RGBColor(44, 160, 44);
const C_PURPLE: RGBColor = RGBColor(148, 103, 189);
/// The monitors' colours, in the lane's order (the OLM blue, the ILM red).
const MONITOR_COLOURS: [RGBColor; 6] = [
    C_BLUE,
    C_RED,
    C_GREEN,
    C_PURPLE,
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];
const C_MARKER: RGBColor = RGBColor(120, 120, 120);

/// A range that covers `series` (at least `min_span` wide), padded by 8 %.
fn auto_range(series: &[Series], min_span: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in series {
        for &(_, y) in &s.points {
            lo = lo.min(y);
            hi = hi.max(y);
        }
    }
    if !lo.is_finite() || !hi.is_finite() {
        return (-min_span / 2.0, min_span / 2.0);
    }
    if hi - lo < min_span {
        let mid = 0.5 * (hi + lo);
        lo = mid - min_span / 2.0;
        hi = mid + min_span / 2.0;
    }
    let pad = 0.08 * (hi - lo);
    (lo - pad, hi + pad)
}

fn line(label: &str, color: RGBColor, dashed: bool, points: Vec<(f64, f64)>) -> Series {
    Series {
        label: label.to_string(),
        color,
        dashed,
        width: 1,
        points,
    }
}

/// `x` to three significant digits, without trailing zeros (`85.8`,
/// `1.12`, `0.524`, `0.012`).
fn three_significant(x: f64) -> String {
    format!("{x:.2e}")
        .parse::<f64>()
        .map_or_else(|_| x.to_string(), |r| r.to_string())
}

/// The panels of one case: two rows (one per quantity) of the figure.
fn panels(kind: FigureKind, run: &CaseRun<'_>, norm: &Normalisation) -> [Panel; 2] {
    let ts = run.ts;
    let t = ts.time_s();
    let t_end = t.last().copied().unwrap_or(0.0);
    let free = (f64::NEG_INFINITY, f64::INFINITY);
    let pct = |v: &[f64], reference: f64| decimate(t, v, 100.0 / reference, free);
    let name = case_label(run.case);
    let mk = |title: &str,
              y_label: &str,
              series: Vec<Series>,
              y_range: Option<(f64, f64)>,
              min_span: f64| {
        let y_range = y_range.unwrap_or_else(|| auto_range(&series, min_span));
        Panel {
            title: format!("{name}: {title}"),
            y_label: y_label.to_string(),
            y_range,
            y_decimals: if y_range.1 - y_range.0 < 0.1 { 3 } else { 0 },
            series,
            markers_s: run.injections_s.to_vec(),
        }
    };
    // Each normalised axis names its reference, so a figure read alone
    // gives its numbers back.
    let of = |what: &str, which: &str, reference: f64, unit: &str| {
        format!(
            "{what} [% of {which} {} {unit}]",
            three_significant(reference)
        )
    };
    match kind {
        FigureKind::PositionSpeed => [
            mk(
                "position",
                &of("position", "theta_sat", norm.theta_sat_rad, "rad"),
                vec![
                    line(
                        "demand",
                        DEMAND,
                        true,
                        pct(&ts.samples.theta_demand_rad, norm.theta_sat_rad),
                    ),
                    line(
                        "surface",
                        C_BLUE,
                        false,
                        pct(&ts.samples.theta_surface_rad, norm.theta_sat_rad),
                    ),
                ],
                None,
                20.0,
            ),
            mk(
                "motor speed",
                &of(
                    "motor speed",
                    "no-load",
                    norm.motor_speed_ref_rad_s,
                    "rad/s",
                ),
                vec![line(
                    "motor speed",
                    C_BLUE,
                    false,
                    pct(&ts.samples.motor_speed_rad_s, norm.motor_speed_ref_rad_s),
                )],
                None,
                20.0,
            ),
        ],
        FigureKind::CurrentLoad => [
            mk(
                "motor current",
                &of("phase current", "limit", norm.current_ref_a, "A"),
                vec![
                    line(
                        "i_a",
                        C_RED,
                        false,
                        pct(&ts.samples.i_a_a, norm.current_ref_a),
                    ),
                    line(
                        "i_b",
                        C_GREEN,
                        false,
                        pct(&ts.samples.i_b_a, norm.current_ref_a),
                    ),
                    line(
                        "i_c",
                        C_BLUE,
                        false,
                        pct(&ts.samples.i_c_a, norm.current_ref_a),
                    ),
                ],
                None,
                20.0,
            ),
            mk(
                "aerodynamic load",
                &of(
                    "hinge moment",
                    norm.hinge_moment_ref_short,
                    norm.hinge_moment_ref_nm,
                    "N m",
                ),
                vec![line(
                    "hinge moment",
                    C_PURPLE,
                    false,
                    pct(&ts.samples.hinge_moment_nm, norm.hinge_moment_ref_nm),
                )],
                None,
                10.0,
            ),
        ],
        FigureKind::Monitors => {
            // Residuals are drawn up to 3 u_th (clipped above: after a detection they grow without bound).
            let u_max = 3.0 * ts.monitors.iter().map(|m| m.u_th).fold(0.0, f64::max);
            let clip = (0.0, u_max);
            let flat = |y: f64| vec![(0.0, y), (t_end, y)];
            let lat = f64::from(ts.monitors.iter().map(|m| m.lat).max().unwrap_or(1));
            let counts = |c: &[u32]| {
                let v: Vec<f64> = c.iter().map(|&x| f64::from(x)).collect();
                decimate(t, &v, 1.0, free)
            };
            let colour = |k: usize| MONITOR_COLOURS[k % MONITOR_COLOURS.len()];
            let monitors = ts.monitors.iter().enumerate();
            let residuals = monitors
                .clone()
                .map(|(k, m)| {
                    line(
                        &format!("{} u", m.label),
                        colour(k),
                        false,
                        decimate(t, &m.u, 1.0, clip),
                    )
                })
                .chain(monitors.clone().map(|(k, m)| {
                    line(&format!("{} u_th", m.label), colour(k), true, flat(m.u_th))
                }))
                .collect();
            let counters = monitors
                .map(|(k, m)| {
                    line(
                        &format!("{} count", m.label),
                        colour(k),
                        false,
                        counts(&m.count),
                    )
                })
                .chain(std::iter::once(line("lat", DEMAND, true, flat(lat))))
                .collect();
            [
                mk(
                    "PTM residuals",
                    &format!("residual u [-], clipped at {}", three_significant(u_max)),
                    residuals,
                    Some((0.0, u_max * 1.02)),
                    0.0,
                ),
                mk(
                    "fault-state counters",
                    "counter [-]",
                    counters,
                    Some((0.0, 1.15 * lat)),
                    0.0,
                ),
            ]
        }
    }
}

/// The case's name as the figures write it.
pub fn case_label(case: Case) -> &'static str {
    match case {
        Case::Normal => "Normal operation",
        Case::Fm1 => "FM1",
        Case::Fm2 => "FM2",
        Case::Fm3 => "FM3",
        Case::Fm4 => "FM4",
    }
}

/// One legend entry: its label and how its sample line is drawn (2 px
/// wide, so a thin series still shows its colour).
struct LegendEntry<'a> {
    label: &'a str,
    color: RGBColor,
    dashed: bool,
}

/// Margin around each panel, pixels.
const PANEL_MARGIN: i32 = 8;
/// Width of the y-axis label area, pixels.
const Y_LABEL_AREA: i32 = 70;
/// Height of the panel title, pixels.
const TITLE_H: i32 = 26;
/// Height of one legend row, pixels.
const LEGEND_ROW_H: i32 = 18;
/// Length of a legend entry's sample line, and the gaps after it and
/// after its label, pixels.
const LEGEND_SAMPLE: i32 = 18;
const LEGEND_GAP: i32 = 6;
const LEGEND_SPACING: i32 = 18;

/// Draws one panel: its title, then its legend in rows above the plot (so
/// no legend box covers the data, which spans the whole time axis), then
/// the plot.
fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    t_end: f64,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (y0, y1) = panel.y_range;
    let mut entries = Vec::new();
    if !panel.markers_s.is_empty() {
        entries.push(LegendEntry {
            label: "fault injection",
            color: C_MARKER,
            dashed: true,
        });
    }
    for s in &panel.series {
        entries.push(LegendEntry {
            label: s.label.as_str(),
            color: s.color,
            dashed: s.dashed,
        });
    }

    // Lay the legend out in rows from the plot's left edge to the panel's
    // right edge, each entry a sample line and its label.
    let legend_font: TextStyle<'_> = ("sans-serif", 14).into_font().into();
    let (w, _) = area.dim_in_pixel();
    let (x_first, x_last) = (PANEL_MARGIN + Y_LABEL_AREA, w as i32 - PANEL_MARGIN);
    let mut rows: Vec<Vec<(i32, &LegendEntry<'_>)>> = Vec::new();
    let mut row = Vec::new();
    let mut x = x_first;
    for e in &entries {
        let (tw, _) = area.estimate_text_size(e.label, &legend_font)?;
        let ew = LEGEND_SAMPLE + LEGEND_GAP + tw as i32;
        if x + ew > x_last && !row.is_empty() {
            rows.push(std::mem::take(&mut row));
            x = x_first;
        }
        row.push((x, e));
        x += ew + LEGEND_SPACING;
    }
    rows.push(row);
    let legend_h = rows.len() as i32 * LEGEND_ROW_H + 4;
    let (head, plot) = area.split_vertically(PANEL_MARGIN + TITLE_H + legend_h);

    let title_font: TextStyle<'_> = ("sans-serif", 20).into_font().into();
    let (tw, _) = head.estimate_text_size(&panel.title, &title_font)?;
    head.draw(&Text::new(
        panel.title.as_str(),
        ((w as i32 - tw as i32) / 2, PANEL_MARGIN),
        title_font,
    ))?;
    for (r, row) in rows.iter().enumerate() {
        let y = PANEL_MARGIN + TITLE_H + r as i32 * LEGEND_ROW_H + LEGEND_ROW_H / 2;
        for &(x, e) in row {
            let style = e.color.stroke_width(2);
            if e.dashed {
                // A dashed line shows as two dashes.
                head.draw(&PathElement::new(vec![(x, y), (x + 7, y)], style))?;
                head.draw(&PathElement::new(
                    vec![(x + 11, y), (x + LEGEND_SAMPLE, y)],
                    style,
                ))?;
            } else {
                head.draw(&PathElement::new(
                    vec![(x, y), (x + LEGEND_SAMPLE, y)],
                    style,
                ))?;
            }
            head.draw(&Text::new(
                e.label,
                (x + LEGEND_SAMPLE + LEGEND_GAP, y - 8),
                legend_font.clone(),
            ))?;
        }
    }

    let mut chart = ChartBuilder::on(&plot)
        .margin(PANEL_MARGIN as u32)
        .margin_top(0)
        .x_label_area_size(44)
        .y_label_area_size(Y_LABEL_AREA as u32)
        .build_cartesian_2d(0.0..t_end.max(1e-3), y0..y1)?;
    chart
        .configure_mesh()
        .x_desc("time [s]")
        .y_desc(panel.y_label.as_str())
        .x_labels(8)
        .y_labels(7)
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_label_formatter(&|y| format!("{y:.*}", panel.y_decimals))
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 16))
        .light_line_style(RGBColor(244, 244, 244))
        .draw()?;
    for &t in &panel.markers_s {
        chart.draw_series(DashedLineSeries::new(
            vec![(t, y0), (t, y1)],
            6,
            4,
            C_MARKER.stroke_width(2),
        ))?;
    }
    for s in &panel.series {
        let style = s.color.stroke_width(if s.dashed { 2 } else { s.width });
        if s.dashed {
            chart.draw_series(DashedLineSeries::new(s.points.iter().copied(), 8, 5, style))?;
        } else {
            chart.draw_series(LineSeries::new(s.points.iter().copied(), style))?;
        }
    }
    Ok(())
}

/// Draws one figure as an SVG document. `runs` are the runs of the
/// figure's cases, in the order of [`FigureSpec::cases`] (one column each).
pub fn render(
    spec: FigureSpec,
    runs: &[CaseRun<'_>],
    norm: &Normalisation,
) -> Result<String, FigureError> {
    let fail = |message: String| FigureError {
        figure: spec.file_name(),
        message,
    };
    if runs.is_empty() {
        return Err(fail("no run to draw".to_string()));
    }
    let t_end = runs
        .iter()
        .filter_map(|r| r.ts.time_s().last().copied())
        .fold(0.0, f64::max);
    let cols = runs.len();
    let (w, h) = if cols == 1 {
        (900, 660)
    } else {
        (600 * cols as u32, 660)
    };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        let draw = || -> Result<(), DrawingAreaErrorKind<_>> {
            root.fill(&WHITE)?;
            let body = root.titled(&spec.caption(), ("sans-serif", 19))?;
            let grid = body.split_evenly((2, cols));
            for (c, run) in runs.iter().enumerate() {
                let [top, bottom] = panels(spec.kind, run, norm);
                draw_panel(&grid[c], &top, t_end)?;
                draw_panel(&grid[cols + c], &bottom, t_end)?;
            }
            root.present()
        };
        draw().map_err(|e| fail(e.to_string()))?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn synthetic(n: usize, flag_at: usize) -> Timeseries {
        let time_s: Vec<f64> = (0..n).map(|k| k as f64 * 0.004).collect();
        let wave =
            |a: f64, f: f64| -> Vec<f64> { time_s.iter().map(|&t| a * (f * t).sin()).collect() };
        let mut ts = Timeseries::zeros(n, 0.004, &ema_sim::MonitorSetup::paper().info());
        let samples = &mut ts.samples;
        samples.theta_demand_rad = wave(0.15, 1.0);
        samples.theta_surface_rad = wave(0.149, 1.0);
        samples.theta_lever_rad = wave(0.15, 1.0);
        samples.theta_rvdt1_rad = wave(0.15, 1.0);
        samples.theta_rvdt2_rad = wave(0.15, 1.0);
        samples.motor_speed_rad_s = wave(60.0, 1.0);
        samples.i_a_a = wave(2.0, 300.0);
        samples.i_b_a = wave(2.0, 301.0);
        samples.i_c_a = wave(2.0, 302.0);
        samples.supply_voltage_v = vec![28.0; n];
        samples.hinge_moment_nm = wave(3.0, 1.0);
        let monitors = &mut ts.monitors;
        let olm = &mut monitors[0];
        olm.signals[0].1 = wave(0.15, 1.0);
        olm.u = (0..n)
            .map(|k| {
                if k == 5 {
                    f64::NAN
                } else {
                    0.001 + k as f64 * 1e-6
                }
            })
            .collect();
        olm.count = (0..n as u32)
            .map(|k| if k as usize >= flag_at { 40 } else { k % 9 })
            .collect();
        olm.flag = (0..n).map(|k| k >= flag_at).collect();
        let ilm = &mut monitors[1];
        ilm.signals[0].1 = wave(0.15, 1.0);
        ilm.u = vec![0.0005; n];
        ilm.count = vec![0; n];
        ilm.flag = vec![false; n];
        ts
    }

    fn norm() -> Normalisation {
        Normalisation {
            theta_sat_rad: 0.524,
            motor_speed_ref_rad_s: 83.76,
            current_ref_a: 4.0,
            hinge_moment_ref_nm: 30.0,
            hinge_moment_ref_name: "stall torque".into(),
            hinge_moment_ref_short: "H(theta_sat)",
        }
    }

    #[test]
    fn decimation_keeps_extremes_in_order() {
        let t: Vec<f64> = (0..10_000).map(|k| k as f64).collect();
        let mut v = vec![0.0; 10_000];
        v[1234] = 5.0;
        v[8000] = -7.0;
        v[9000] = f64::NAN;
        let d = decimate(&t, &v, 2.0, (-10.0, 8.0));
        assert!(d.len() <= 2 * BUCKETS);
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0));
        assert!(d.contains(&(1234.0, 8.0))); // clamped
        assert!(d.contains(&(8000.0, -10.0)));
        assert!(d.iter().all(|p| p.1.is_finite()));
    }

    #[test]
    fn figures_render_with_labels_legends_and_markers() {
        let a = synthetic(7801, 5000);
        let b = synthetic(7801, 7801);
        let inj = [10.4, 20.8];
        let runs = [
            CaseRun {
                case: Case::Fm1,
                ts: &a,
                injections_s: &inj,
            },
            CaseRun {
                case: Case::Fm2,
                ts: &b,
                injections_s: &inj,
            },
        ];
        for kind in FigureKind::ALL {
            let spec = FigureSpec { set: 1, kind };
            let svg = render(spec, &runs, &norm()).unwrap();
            if let Some(dir) = std::env::var_os("EMA_FIGURE_DUMP") {
                std::fs::write(std::path::Path::new(&dir).join(spec.file_name()), &svg).unwrap();
            }
            assert!(svg.starts_with("<svg"), "{}", &svg[..50]);
            assert!(svg.contains("time [s]"));
            assert!(svg.contains("fault injection"));
            assert!(svg.contains("FM1: ") && svg.contains("FM2: "));
            assert!(svg.contains(&format!("Figure {}", spec.paper_number())));
            assert!(svg.len() < 600_000, "{} bytes", svg.len());
            match kind {
                FigureKind::PositionSpeed => {
                    assert!(svg.contains("% of theta_sat") && svg.contains("demand"))
                }
                FigureKind::CurrentLoad => {
                    assert!(svg.contains("i_b") && svg.contains("hinge moment"))
                }
                FigureKind::Monitors => {
                    assert!(svg.contains("ILM u_th") && svg.contains("\nlat\n"))
                }
            }
        }
        assert!(
            render(
                FigureSpec {
                    set: 0,
                    kind: FigureKind::Monitors
                },
                &[],
                &norm()
            )
            .is_err()
        );
    }

    #[test]
    fn figure_specs_follow_the_paper() {
        let all = FigureSpec::all();
        assert_eq!(all.len(), 9);
        let numbers: Vec<usize> = all.iter().map(|s| s.paper_number()).collect();
        assert_eq!(numbers, (5..=13).collect::<Vec<_>>());
        assert_eq!(all[0].file_name(), "normal_position_speed.svg");
        assert_eq!(all[5].file_name(), "fm1_fm2_ptm.svg");
        assert_eq!(all[8].cases(), &[Case::Fm3, Case::Fm4]);
    }
}
