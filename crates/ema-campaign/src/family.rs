//! The design family: is the paper's pattern a point or a region of
//! designs?
//!
//! A grid of actuators around the reference actuator (the fault-tolerant
//! design of `docs/actuator.md`: 0.05538 Wb, 0.28 H, the CON lane's rate
//! capped at Table 1's 1.047 rad/s), on two axes:
//!
//! - the voltage margin, set by the flux linkage
//!   (`plant.motor.flux_linkage_wb`, a factor of the reference
//!   actuator's): the nominal supply over the supply at which the no-load
//!   output speed just reaches the rated 1.047 rad/s
//!   ([`voltage_margin`]); about 1 for the earlier actuator without
//!   margin (`examples/no-voltage-margin.toml`, factor 1.467);
//! - the phase inductance `plant.motor.l_phase_h`.
//!
//! Each point's CON lane is designed for its plant (Table 1's poles and
//! acceleration, the rate capped at 1.047 rad/s), its solver sub-step is
//! the fault-tolerant design's 50 us or, where the winding is stiffer, the
//! plant's stability bound with a margin ([`design`]). Every point runs the
//! paper's five cases in averaged fidelity, measured as Table 2 is
//! ([`crate::cases::for_table2`]), keeping only the monitors' peaks
//! ([`ema_sim::WindowPeaks`]); all the runs (points x cases) are one batch
//! ([`crate::batch`]), and the map counts the criteria of the paper's
//! pattern each point meets ([`crate::metrics::pattern_checks`]).

use std::fmt::Write as _;

use ema_control::{ControlParams, DesignTargets};
use ema_plant::{MAX_STABILITY_FRACTION, PlantParams};
use ema_sim::{CommandProfile, Fidelity, MonitorSetup, PeakRecord, SimConfig, SimError};

use crate::batch::{BatchError, run_batch_collect};
use crate::cases::Case;
use crate::metrics::{PatternCheck, Table2Row, pattern_checks, table2_rows_from_peaks};

/// The rated output rate of every design of the family, rad/s (Table 1's
/// `omega_aSAT`): the CON lane caps the speed demand at it, and the
/// voltage margin is taken at it.
pub const RATED_RATE_RAD_S: f64 = 1.047;

/// The reference actuator's flux linkage, as a factor of its own: the
/// grid's centre.
pub const REFERENCE_FLUX_FACTOR: f64 = 1.0;

/// The reference actuator's phase inductance, H.
pub const REFERENCE_L_PHASE_H: f64 = 0.28;

/// The earlier actuator without voltage margin
/// (`examples/no-voltage-margin.toml`, 0.08124 Wb), as a factor of the
/// reference's flux linkage.
pub const NO_MARGIN_FLUX_FACTOR: f64 = 0.08124 / 0.05538;

/// The earlier actuator's phase inductance, H.
pub const NO_MARGIN_L_PHASE_H: f64 = 0.12;

/// The reference actuator's solver sub-step, s: every point's, unless its
/// plant needs a shorter one.
pub const REFERENCE_MAX_SUBSTEP_S: f64 = 50e-6;

/// A point's sub-step, where the base's is beyond its stability bound:
/// this fraction of the bound validation accepts.
const SUBSTEP_SAFETY: f64 = 0.9;

/// The short names of the pattern's six criteria, in the order of
/// [`pattern_checks`]: the 0/1 columns of `design_map.csv`.
pub const CRITERIA: [&str; 6] = [
    "normal_quiet",
    "fm1_second_only",
    "fm2_second_only",
    "short_faster",
    "fm3_ilm_only",
    "fm4_ilm_first",
];

/// The grid: every flux factor with every inductance.
#[derive(Debug, Clone, PartialEq)]
pub struct FamilyGrid {
    /// Flux linkages, as factors of the reference actuator's.
    pub flux_factors: Vec<f64>,
    /// Phase inductances, H.
    pub l_phase_h: Vec<f64>,
}

impl FamilyGrid {
    /// The map of `ema reproduce --design-map`: flux factors 0.8 to 1.467
    /// (the reference at 1.0, the earlier actuator without margin at
    /// 1.467), phase inductances 0.1 to 0.4 H (the reference's 0.28 H, the
    /// earlier 0.12 H): 36 points.
    pub fn standard() -> Self {
        FamilyGrid {
            flux_factors: vec![0.8, 0.9, 1.0, 1.15, 1.3, NO_MARGIN_FLUX_FACTOR],
            l_phase_h: vec![0.1, 0.12, 0.15, 0.2, 0.28, 0.4],
        }
    }

    /// The points, flux factor by flux factor, each with every inductance
    /// in order: `(flux factor, inductance)`.
    pub fn points(&self) -> Vec<(f64, f64)> {
        self.flux_factors
            .iter()
            .flat_map(|&f| self.l_phase_h.iter().map(move |&l| (f, l)))
            .collect()
    }
}

/// One design of the family, as built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DesignPoint {
    /// The flux linkage as a factor of the reference actuator's.
    pub flux_factor: f64,
    /// The flux linkage, Wb.
    pub flux_linkage_wb: f64,
    /// The phase inductance, H.
    pub l_phase_h: f64,
    /// The nominal supply over the supply at which the no-load output
    /// speed just reaches [`RATED_RATE_RAD_S`] ([`voltage_margin`]).
    pub voltage_margin: f64,
    /// The short-circuit current of a coil at speed, `lambda / L`, A.
    pub short_circuit_current_a: f64,
    /// The solver sub-step used, s.
    pub max_substep_s: f64,
}

/// One point of the map: the design, its Table 2 and the pattern's
/// criteria on it.
#[derive(Debug, Clone, PartialEq)]
pub struct PointResult {
    /// The design.
    pub design: DesignPoint,
    /// Its Table 2 (every case, every detector of the lane).
    pub rows: Vec<Table2Row>,
    /// The pattern's criteria, in the order of [`CRITERIA`].
    pub checks: Vec<PatternCheck>,
}

impl PointResult {
    /// How many of the six criteria the point meets.
    pub fn criteria_met(&self) -> usize {
        self.checks.iter().filter(|c| c.passed).count()
    }
}

/// The finished map.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignMap {
    /// The grid.
    pub grid: FamilyGrid,
    /// The seed of every run.
    pub seed: u64,
    /// One result per point, in the order of [`FamilyGrid::points`].
    pub points: Vec<PointResult>,
    /// Wall time of the batch, s.
    pub wall_s: f64,
}

/// Why the map could not be made.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FamilyError {
    /// A design of the grid is not a valid configuration.
    #[error("design map: the design at flux factor {flux_factor}, L = {l_phase_h} H")]
    Design {
        /// Its flux factor.
        flux_factor: f64,
        /// Its inductance, H.
        l_phase_h: f64,
        /// Why.
        #[source]
        source: SimError,
    },
    /// A run failed.
    #[error(
        "design map: case {case} of the design at flux factor {flux_factor}, L = {l_phase_h} H"
    )]
    Run {
        /// Its flux factor.
        flux_factor: f64,
        /// Its inductance, H.
        l_phase_h: f64,
        /// The case.
        case: &'static str,
        /// Why.
        #[source]
        source: SimError,
    },
}

/// A flux factor as the map's labels write it: at most three decimals,
/// no trailing zeros (`1.467`, `0.8`, `1`).
pub fn factor_label(f: f64) -> String {
    let s = format!("{f:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

/// The supply at which `plant`'s no-load output speed is `rate_rad_s`, V
/// (bisection on the plant's estimate, which grows with the supply);
/// infinite if no supply up to a thousand times the nominal reaches it.
pub fn supply_for_rate_v(plant: &PlantParams, rate_rad_s: f64) -> f64 {
    let speed = |v: f64| plant.no_load_speed_estimate_rad_s(v);
    let (mut lo, mut hi) = (0.0, plant.supply.nominal_voltage_v);
    while speed(hi) < rate_rad_s {
        lo = hi;
        hi *= 2.0;
        if hi > 1000.0 * plant.supply.nominal_voltage_v {
            return f64::INFINITY;
        }
    }
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if speed(mid) < rate_rad_s {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}

/// The voltage margin of `plant`: its nominal supply over the supply at
/// which its no-load output speed just reaches [`RATED_RATE_RAD_S`] (about
/// 1 for the earlier actuator, whose no-load speed at 28 V was Table 1's
/// 1.047 rad/s; above 1, the actuator keeps its rated rate on a sagging
/// bus).
pub fn voltage_margin(plant: &PlantParams) -> f64 {
    plant.supply.nominal_voltage_v / supply_for_rate_v(plant, RATED_RATE_RAD_S)
}

/// The design of the family at `flux_factor` (of the reference actuator's
/// flux linkage) and `l_phase_h`, with its configuration: the reference
/// actuator's plant with those two values and its
/// sub-step (shorter where the plant's stability bound needs it), its CON
/// lane designed for it with the rate capped at [`RATED_RATE_RAD_S`], the
/// Table 1 monitors, averaged fidelity, measured as Table 2 is.
pub fn design(
    flux_factor: f64,
    l_phase_h: f64,
    seed: u64,
) -> Result<(DesignPoint, SimConfig), SimError> {
    let mut plant = PlantParams::default();
    plant.motor.flux_linkage_wb *= flux_factor;
    plant.motor.l_phase_h = l_phase_h;
    let bound = plant.stiffness_bound_per_s();
    let stable_s = MAX_STABILITY_FRACTION * plant.solver.scheme.real_stability_limit() / bound;
    plant.solver.max_substep_s = if bound.is_finite() && bound > 0.0 {
        // Rounded down to 0.1 us, so the file says it plainly.
        REFERENCE_MAX_SUBSTEP_S.min((SUBSTEP_SAFETY * stable_s * 1e7).floor() / 1e7)
    } else {
        REFERENCE_MAX_SUBSTEP_S
    };
    plant.validate()?;
    let control = ControlParams::design(
        &ema_sim::design::plant_design(&plant),
        &DesignTargets {
            rate_limit_rad_s: RATED_RATE_RAD_S,
            ..DesignTargets::default()
        },
    )?;
    let point = DesignPoint {
        flux_factor,
        flux_linkage_wb: plant.motor.flux_linkage_wb,
        l_phase_h,
        voltage_margin: voltage_margin(&plant),
        short_circuit_current_a: plant.motor.flux_linkage_wb / l_phase_h,
        max_substep_s: plant.solver.max_substep_s,
    };
    let mut cfg = SimConfig {
        plant,
        control,
        monitor: MonitorSetup::default(),
        fidelity: Fidelity::Averaged,
        seed,
        fail_safe_on_detection: true,
    };
    crate::cases::for_table2(&mut cfg);
    cfg.validate()?;
    Ok((point, cfg))
}

/// Every design of `grid`, in the order of [`FamilyGrid::points`], each
/// checked for a run over the whole of `profile`: what [`run_family`]
/// runs, and what a caller checks before anything else.
pub fn designs(
    grid: &FamilyGrid,
    seed: u64,
    profile: &CommandProfile,
) -> Result<Vec<(DesignPoint, SimConfig)>, FamilyError> {
    grid.points()
        .into_iter()
        .map(|(f, l)| {
            design(f, l, seed)
                .and_then(|(d, cfg)| {
                    ema_sim::run_periods(&cfg, profile.duration_s())?;
                    Ok((d, cfg))
                })
                .map_err(|source| FamilyError::Design {
                    flux_factor: f,
                    l_phase_h: l,
                    source,
                })
        })
        .collect()
}

/// Runs the map of `grid` on `profile` (its whole length) with `seed`:
/// every point's five cases, all of them one batch on all cores, the
/// results in the grid's order whatever order the runs finish in.
/// `progress` is given each run's index (point by point, each point's
/// cases in the order of [`Case::ALL`]; [`map_runs`] of them) and the
/// fraction of it done.
pub fn run_family(
    grid: &FamilyGrid,
    seed: u64,
    profile: &CommandProfile,
    progress: &(dyn Fn(usize, f64) + Sync),
) -> Result<DesignMap, FamilyError> {
    let start = std::time::Instant::now();
    let designs = designs(grid, seed, profile)?;
    let duration_s = profile.duration_s();
    let runs: Vec<(usize, Case)> = (0..designs.len())
        .flat_map(|p| Case::ALL.map(|c| (p, c)))
        .collect();
    let peaks: Vec<PeakRecord> = run_batch_collect(
        &runs,
        |_, &(p, case), tick| {
            let schedule = case.schedule();
            let recorder = ema_sim::WindowPeaks::new(schedule.injection_times_s());
            ema_sim::simulate_with(
                &designs[p].1,
                profile,
                &schedule,
                duration_s,
                recorder,
                tick,
            )
            .map(|r| r.record)
        },
        |_, _| Ok::<_, std::convert::Infallible>(()),
        progress,
    )
    .map_err(|e| match e {
        BatchError::Run(i, source) => {
            let (p, case) = runs[i];
            FamilyError::Run {
                flux_factor: designs[p].0.flux_factor,
                l_phase_h: designs[p].0.l_phase_h,
                case: case.as_str(),
                source,
            }
        }
        BatchError::Reduce(_, never) => match never {},
    })?;
    let points = designs
        .iter()
        .enumerate()
        .map(|(p, (design, _))| {
            let rows: Vec<Table2Row> = Case::ALL
                .iter()
                .enumerate()
                .flat_map(|(k, &case)| {
                    table2_rows_from_peaks(case, &peaks[p * Case::ALL.len() + k], profile)
                })
                .collect();
            let checks = pattern_checks(&rows);
            PointResult {
                design: *design,
                rows,
                checks,
            }
        })
        .collect();
    Ok(DesignMap {
        grid: grid.clone(),
        seed,
        points,
        wall_s: start.elapsed().as_secs_f64(),
    })
}

/// The number of runs of the map of `grid`: five per point.
pub fn map_runs(grid: &FamilyGrid) -> usize {
    grid.flux_factors.len() * grid.l_phase_h.len() * Case::ALL.len()
}

/// The header of `design_map.csv`.
pub fn csv_header() -> String {
    let mut h = String::from(
        "flux_factor,flux_linkage_wb,l_phase_h,voltage_margin,short_circuit_current_a,\
max_substep_s,criteria_met",
    );
    for c in CRITERIA {
        h.push(',');
        h.push_str(c);
    }
    h
}

impl DesignMap {
    /// The point at `flux_factor` and `l_phase_h`, if the grid has it.
    pub fn point(&self, flux_factor: f64, l_phase_h: f64) -> Option<&PointResult> {
        let same = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1.0);
        self.points.iter().find(|p| {
            same(p.design.flux_factor, flux_factor) && same(p.design.l_phase_h, l_phase_h)
        })
    }

    /// `design_map.csv`: one row per point, in the grid's order.
    pub fn csv(&self) -> String {
        let mut s = csv_header();
        s.push('\n');
        for p in &self.points {
            let d = &p.design;
            let _ = write!(
                s,
                "{},{:.6},{},{:.3},{:.4},{:e},{}",
                d.flux_factor,
                d.flux_linkage_wb,
                d.l_phase_h,
                d.voltage_margin,
                d.short_circuit_current_a,
                d.max_substep_s,
                p.criteria_met()
            );
            for c in &p.checks {
                s.push_str(if c.passed { ",1" } else { ",0" });
            }
            s.push('\n');
        }
        s
    }

    /// The voltage margin of each flux factor's column, in the grid's
    /// order: the mean over its inductances (they differ by the friction
    /// current's inductive drop only, a fraction of a per cent).
    pub fn column_margins(&self) -> Vec<f64> {
        self.grid
            .flux_factors
            .iter()
            .map(|&f| {
                let m: Vec<f64> = self
                    .points
                    .iter()
                    .filter(|p| (p.design.flux_factor - f).abs() < 1e-12)
                    .map(|p| p.design.voltage_margin)
                    .collect();
                m.iter().sum::<f64>() / m.len().max(1) as f64
            })
            .collect()
    }

    /// The map as a Markdown table: one row per inductance (largest
    /// first), one column per voltage margin (smallest first), each cell
    /// the number of criteria met.
    pub fn markdown(&self) -> String {
        let margins = self.column_margins();
        let mut cols: Vec<usize> = (0..self.grid.flux_factors.len()).collect();
        cols.sort_by(|&a, &b| margins[a].total_cmp(&margins[b]));
        let mut rows: Vec<f64> = self.grid.l_phase_h.clone();
        rows.sort_by(|a, b| b.total_cmp(a));
        let mut s = String::from("| L [H] \\ voltage margin |");
        for &c in &cols {
            let _ = write!(
                s,
                " {:.2} (flux x{}) |",
                margins[c],
                factor_label(self.grid.flux_factors[c])
            );
        }
        s.push_str("\n|---|");
        for _ in &cols {
            s.push_str("---|");
        }
        s.push('\n');
        for l in rows {
            let _ = write!(s, "| {l} |");
            for &c in &cols {
                match self.point(self.grid.flux_factors[c], l) {
                    Some(p) => {
                        let _ = write!(s, " {} |", p.criteria_met());
                    }
                    None => s.push_str(" - |"),
                }
            }
            s.push('\n');
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_earlier_actuator_has_little_margin_and_the_reference_more() {
        let (earlier, _) = design(NO_MARGIN_FLUX_FACTOR, NO_MARGIN_L_PHASE_H, 0).unwrap();
        // The plant's estimate at 28 V is a little above Table 1's 1.047.
        let m = earlier.voltage_margin;
        assert!(m > 1.0 && m < 1.05, "{m}");
        assert!((earlier.flux_linkage_wb - 0.08124).abs() < 1e-9);
        let (r, cfg) = design(REFERENCE_FLUX_FACTOR, REFERENCE_L_PHASE_H, 0).unwrap();
        assert_eq!(cfg.plant, PlantParams::default());
        let v = supply_for_rate_v(&cfg.plant, RATED_RATE_RAD_S);
        // At no load: the requirement's 22 V is the supply for the rate
        // under the 1.9 N m design hinge moment.
        assert!(v > 18.0 && v < 22.0, "{v} V");
        assert!(
            (cfg.plant.no_load_speed_estimate_rad_s(v) - RATED_RATE_RAD_S).abs() < 1e-9,
            "the supply that just reaches the rate"
        );
        assert!((r.voltage_margin - 28.0 / v).abs() < 1e-12);
        assert!((r.short_circuit_current_a - 0.05538 / 0.28).abs() < 1e-9);
        assert_eq!(r.max_substep_s, REFERENCE_MAX_SUBSTEP_S);
        assert!(!cfg.fail_safe_on_detection, "measured as Table 2 is");
        assert_eq!(cfg.fidelity, Fidelity::Averaged);
        // Less flux, more margin.
        let (low, _) = design(0.8, 0.28, 0).unwrap();
        assert!(low.voltage_margin > r.voltage_margin);
    }

    #[test]
    fn every_point_of_the_standard_grid_is_a_valid_design() {
        let grid = FamilyGrid::standard();
        assert_eq!(grid.points().len(), 36);
        assert_eq!(map_runs(&grid), 180);
        for (f, l) in grid.points() {
            let (p, cfg) = design(f, l, 0).unwrap_or_else(|e| panic!("{f} {l}: {e}"));
            assert!(p.max_substep_s <= REFERENCE_MAX_SUBSTEP_S);
            assert!(cfg.plant.stability_margin() > 1.0);
        }
    }

    #[test]
    fn the_criteria_names_follow_the_pattern_checks() {
        let checks = pattern_checks(&[]);
        assert_eq!(checks.len(), CRITERIA.len());
        let starts = ["normal", "FM1", "FM2", "2nd coil", "FM3", "FM4"];
        for (c, s) in checks.iter().zip(starts) {
            assert!(c.criterion.starts_with(s), "{}", c.criterion);
        }
        assert_eq!(csv_header().split(',').count(), 7 + CRITERIA.len());
    }
}
