//! The design map of `ema reproduce --design-map`: the figure
//! (`figures/design_map.svg`, one cell per design, voltage margin on x,
//! phase inductance on y, the number of the paper's criteria met) and the
//! report's section ([`ema_campaign::family`] makes the map).

use std::fmt::Write as _;

use plotters::coord::ranged1d::SegmentValue;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use ema_campaign::family::{
    CRITERIA, DesignMap, NO_MARGIN_FLUX_FACTOR, NO_MARGIN_L_PHASE_H, REFERENCE_FLUX_FACTOR,
    REFERENCE_L_PHASE_H, factor_label,
};

use crate::figures::FigureError;
use crate::report::html_escape;

/// The figure's file name in `figures/`.
pub const FILE_NAME: &str = "design_map.svg";

/// The reference actuator (the fault-tolerant default) in the map.
pub const REFERENCE_POINT: (f64, f64) = (REFERENCE_FLUX_FACTOR, REFERENCE_L_PHASE_H);

/// The earlier actuator without voltage margin
/// (`examples/no-voltage-margin.toml`) in the map, with the family's rate
/// cap.
pub const NO_MARGIN_POINT: (f64, f64) = (NO_MARGIN_FLUX_FACTOR, NO_MARGIN_L_PHASE_H);

/// The figure's caption.
pub fn caption() -> String {
    "The design family: criteria of the paper's pattern met (of 6), averaged fidelity".to_string()
}

/// The cell colour of `met` criteria of 6: red (none) through yellow to
/// green (all).
fn cell_colour(met: usize) -> RGBColor {
    const STOPS: [(f64, [f64; 3]); 3] = [
        (0.0, [215.0, 48.0, 39.0]),
        (0.5, [254.0, 224.0, 139.0]),
        (1.0, [26.0, 152.0, 80.0]),
    ];
    let x = (met as f64 / CRITERIA.len() as f64).clamp(0.0, 1.0);
    let (a, b) = if x <= 0.5 {
        (STOPS[0], STOPS[1])
    } else {
        (STOPS[1], STOPS[2])
    };
    let w = (x - a.0) / (b.0 - a.0);
    let c = |k: usize| (a.1[k] + w * (b.1[k] - a.1[k])).round() as u8;
    RGBColor(c(0), c(1), c(2))
}

/// The columns (flux factors, by increasing voltage margin) and the rows
/// (inductances, increasing upwards) of the map.
fn axes(map: &DesignMap) -> (Vec<(f64, f64)>, Vec<f64>) {
    let margins = map.column_margins();
    let mut cols: Vec<(f64, f64)> = map.grid.flux_factors.iter().copied().zip(margins).collect();
    cols.sort_by(|a, b| a.1.total_cmp(&b.1));
    let mut rows = map.grid.l_phase_h.clone();
    rows.sort_by(f64::total_cmp);
    (cols, rows)
}

fn same(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9
}

/// Draws the map as an SVG document.
pub fn render(map: &DesignMap) -> Result<String, FigureError> {
    let fail = |message: String| FigureError {
        figure: FILE_NAME.to_string(),
        message,
    };
    let (cols, rows) = axes(map);
    if cols.is_empty() || rows.is_empty() {
        return Err(fail("no design to draw".to_string()));
    }
    let (nx, ny) = (cols.len() as u32, rows.len() as u32);
    let (w, h) = (220 + 120 * nx, 170 + 80 * ny);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        let draw = || -> Result<(), DrawingAreaErrorKind<_>> {
            root.fill(&WHITE)?;
            let body = root.titled(&caption(), ("sans-serif", 17))?;
            let mut chart = ChartBuilder::on(&body)
                .margin(12)
                .x_label_area_size(64)
                .y_label_area_size(90)
                .build_cartesian_2d(
                    // A segmented range `0..n` has the segments 0 to n.
                    (0..nx - 1).into_segmented(),
                    (0..ny - 1).into_segmented(),
                )?;
            let col_label = |v: &SegmentValue<u32>| match v {
                SegmentValue::CenterOf(i) => cols
                    .get(*i as usize)
                    .map(|(f, m)| format!("{m:.2} (flux x{})", factor_label(*f)))
                    .unwrap_or_default(),
                _ => String::new(),
            };
            let row_label = |v: &SegmentValue<u32>| match v {
                SegmentValue::CenterOf(j) => rows
                    .get(*j as usize)
                    .map(|l| format!("{l} H"))
                    .unwrap_or_default(),
                _ => String::new(),
            };
            chart
                .configure_mesh()
                .disable_mesh()
                .x_desc("voltage margin: nominal supply / supply for 1.047 rad/s at no load")
                .y_desc("phase inductance L")
                .x_labels(nx as usize)
                .y_labels(ny as usize)
                .x_label_formatter(&col_label)
                .y_label_formatter(&row_label)
                .label_style(("sans-serif", 14))
                .axis_desc_style(("sans-serif", 15))
                .draw()?;
            let centre = |size: u32| {
                TextStyle::from(("sans-serif", size).into_font())
                    .pos(Pos::new(HPos::Center, VPos::Center))
            };
            let mut marks = Vec::new();
            for (i, &(f, _)) in cols.iter().enumerate() {
                for (j, &l) in rows.iter().enumerate() {
                    let (i, j) = (i as u32, j as u32);
                    let corners = [
                        (SegmentValue::Exact(i), SegmentValue::Exact(j + 1)),
                        (SegmentValue::Exact(i + 1), SegmentValue::Exact(j)),
                    ];
                    let Some(p) = map.point(f, l) else {
                        chart.draw_series(std::iter::once(Rectangle::new(
                            corners,
                            RGBColor(230, 230, 230).filled(),
                        )))?;
                        continue;
                    };
                    let met = p.criteria_met();
                    chart.draw_series(std::iter::once(Rectangle::new(
                        corners.clone(),
                        cell_colour(met).filled(),
                    )))?;
                    chart.draw_series(std::iter::once(Rectangle::new(
                        corners.clone(),
                        WHITE.stroke_width(2),
                    )))?;
                    let mark = if same(f, REFERENCE_POINT.0) && same(l, REFERENCE_POINT.1) {
                        Some("reference")
                    } else if same(f, NO_MARGIN_POINT.0) && same(l, NO_MARGIN_POINT.1) {
                        Some("no margin")
                    } else {
                        None
                    };
                    chart.draw_series(std::iter::once(Text::new(
                        met.to_string(),
                        (SegmentValue::CenterOf(i), SegmentValue::CenterOf(j)),
                        centre(24),
                    )))?;
                    if let Some(name) = mark {
                        marks.push((i, j, corners, name));
                    }
                }
            }
            // Over every cell, so no neighbour's border hides a frame.
            for (i, j, corners, name) in marks {
                let (x, y) =
                    chart.backend_coord(&(SegmentValue::CenterOf(i), SegmentValue::CenterOf(j)));
                chart.draw_series(std::iter::once(Rectangle::new(
                    corners,
                    BLACK.stroke_width(4),
                )))?;
                root.draw(&Text::new(name, (x, y + 24), centre(13)))?;
            }
            root.present()
        };
        draw().map_err(|e| fail(e.to_string()))?;
    }
    Ok(svg)
}

/// The report's section: what the map is, the figure (`svg`, as
/// [`render`] drew it) and the map as a table.
pub fn section_html(map: &DesignMap, svg: &str) -> String {
    let e = html_escape;
    let mut h = String::new();
    let _ = writeln!(
        h,
        "<h2>The design family</h2><p>Is the paper's pattern a point or a region of designs? \
{} designs around the reference actuator (the fault-tolerant default): the flux linkage \
(a factor of the reference actuator's) sets the voltage margin, the nominal supply over the supply at \
which the no-load output speed just reaches the rated 1.047 rad/s; the phase inductance L is the other \
axis. Every design has its CON lane designed for it, the rate capped at 1.047 rad/s, and runs the \
five cases in averaged fidelity (seed {}, {} runs in {:.1} s). Each cell: how many of the pattern's \
six criteria the design meets. Framed: the reference actuator and the earlier one without voltage \
margin (<code>examples/no-voltage-margin.toml</code>, with the family's rate cap). The numbers per design and criterion are in <code>design_map.csv</code>.</p>",
        map.points.len(),
        map.seed,
        map.points.len() * ema_campaign::cases::Case::ALL.len(),
        map.wall_s
    );
    let s = svg
        .trim_start_matches(|c: char| c != '<')
        .trim_start_matches("<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(
        h,
        "<figure>{}<figcaption>{}</figcaption></figure>",
        s.trim(),
        e(&caption())
    );
    let (cols, rows) = axes(map);
    let _ = write!(h, "<table><tr><th class=\"l\">L [H] \\ voltage margin</th>");
    for (f, m) in &cols {
        let _ = write!(h, "<th>{m:.2} (flux x{})</th>", factor_label(*f));
    }
    h.push_str("</tr>\n");
    for &l in rows.iter().rev() {
        let _ = write!(h, "<tr><th class=\"l\">{l}</th>");
        for &(f, _) in &cols {
            match map.point(f, l) {
                Some(p) => {
                    let met = p.criteria_met();
                    let class = if met == CRITERIA.len() {
                        "ok"
                    } else if met + 1 >= CRITERIA.len() {
                        "na"
                    } else {
                        "bad"
                    };
                    let _ = write!(h, "<td class=\"{class}\">{met}</td>");
                }
                None => h.push_str("<td>-</td>"),
            }
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table>\n");
    h
}

/// A 3 x 2 map whose points meet 0..5 criteria (the pattern's checks on
/// no rows, every one failed, with the first k set passed).
#[cfg(test)]
pub(crate) fn test_map() -> DesignMap {
    use ema_campaign::family::{DesignPoint, FamilyGrid, PointResult};
    use ema_campaign::metrics::pattern_checks;
    {
        let grid = FamilyGrid {
            flux_factors: vec![1.0, NO_MARGIN_FLUX_FACTOR, 0.8],
            l_phase_h: vec![0.12, 0.28],
        };
        let points = grid
            .points()
            .into_iter()
            .enumerate()
            .map(|(k, (f, l))| {
                let mut checks = pattern_checks(&[]);
                for c in checks.iter_mut().take(k) {
                    c.passed = true;
                }
                PointResult {
                    design: DesignPoint {
                        flux_factor: f,
                        flux_linkage_wb: 0.05538 * f,
                        l_phase_h: l,
                        voltage_margin: 1.0 / f,
                        short_circuit_current_a: 0.05538 * f / l,
                        max_substep_s: 50e-6,
                    },
                    rows: vec![],
                    checks,
                }
            })
            .collect();
        DesignMap {
            grid,
            seed: 0,
            points,
            wall_s: 1.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map() -> DesignMap {
        test_map()
    }

    #[test]
    fn the_map_draws_every_cell_and_marks_both_designs() {
        let m = map();
        let svg = render(&m).unwrap();
        if let Some(dir) = std::env::var_os("EMA_FIGURE_DUMP") {
            std::fs::write(std::path::Path::new(&dir).join(FILE_NAME), &svg).unwrap();
        }
        assert!(svg.starts_with("<svg"));
        assert!(svg.contains("no margin") && svg.contains("reference"));
        assert!(svg.contains("voltage margin"));
        assert!(svg.contains("1.25 (flux x0.8)"), "columns by margin");
        assert!(svg.contains("0.28 H"));
        let html = section_html(&m, &svg);
        assert!(html.starts_with("<h2>The design family</h2>"));
        assert_eq!(html.matches("<figure><svg").count(), 1);
        // Rows from the largest inductance down, columns by margin.
        let first_row = html
            .lines()
            .find(|l| l.starts_with("<tr><th class=\"l\">0.28<"))
            .unwrap();
        // At 0.28 H: flux 1.467 (margin 0.68) is point 3, flux 1.0 point 1,
        // flux 0.8 point 5.
        assert!(
            first_row.ends_with(
                "<td class=\"bad\">3</td><td class=\"bad\">1</td><td class=\"na\">5</td></tr>"
            ),
            "{first_row}"
        );
    }

    #[test]
    fn colours_run_from_red_to_green() {
        assert_eq!(cell_colour(0), RGBColor(215, 48, 39));
        assert_eq!(cell_colour(3), RGBColor(254, 224, 139));
        assert_eq!(cell_colour(6), RGBColor(26, 152, 80));
    }
}
