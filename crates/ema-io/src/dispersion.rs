//! The dispersion model of a campaign: the `[dispersion]` section of the
//! configuration file.
//!
//! Each key names a quantity that varies from one actuator, one flight or
//! one sensor to the next; its value is the distribution of its deviation
//! from the configuration's value:
//!
//! ```toml
//! [dispersion]
//! manoeuvre = "generated"        # or "trainer": the command of every run
//! r_phase = { dist = "normal", sd = 0.03, min = -0.1, max = 0.1 }
//! supply_voltage = { dist = "uniform", min = -0.214, max = 0.036 }
//! rvdt_bias = { dist = "normal", sd = 5e-4, min = -1.5e-3, max = 1.5e-3 }
//! ```
//!
//! A physical parameter's deviation is relative (0.03 is 3 % more); a
//! sensor error's, the freeplay's and the ambient temperature's are in
//! their unit, added to the configuration's value. A sensor key draws one
//! value per sensor it names (`rvdt_bias`: RVDT1 and RVDT2, each its own
//! draw). `normal` draws `mean + sd * n` (mean 0 unless given) until the
//! value is within `[min, max]` (a truncated normal); `uniform` draws in
//! `[min, max]`. The draws themselves are the campaign's
//! (`ema_campaign::montecarlo`): this module is the schema, its checks and
//! the application of drawn values to a plant.
//!
//! Every key, field and value is checked, and an error names it
//! (`dispersion.r_phase.sd`). Each bound is applied alone to the
//! configured plant and the result validated, so a dispersion that can
//! draw a plant the model refuses (an efficiency above one) is refused
//! before any run.
//!
//! Without a `[dispersion]` section a campaign uses [`Dispersion::builtin`];
//! an empty section disperses nothing.

use ema_plant::{PlantParams, SensorId};

/// How a deviation is applied to its parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Apply {
    /// `value * (1 + x)`.
    Relative,
    /// `value + x`, in the parameter's unit.
    Offset,
}

/// One quantity the dispersion can vary.
#[derive(Debug, Clone, Copy)]
pub struct ParamSpec {
    /// Its key in `[dispersion]`.
    pub key: &'static str,
    /// What it is, for the documentation and the errors.
    pub what: &'static str,
    /// How a deviation applies.
    pub apply: Apply,
    /// The unit of an offset (empty for a relative deviation).
    pub unit: &'static str,
    /// The sensors it applies to, one draw each (empty: one draw).
    pub sensors: &'static [SensorId],
    /// Applies the deviation `x` to `plant` (for the sensor `sensor`, when
    /// the quantity is a sensor's).
    set: fn(&mut PlantParams, Option<SensorId>, f64),
}

fn rel(v: &mut f64, x: f64) {
    *v *= 1.0 + x;
}

const RVDTS: &[SensorId] = &[SensorId::Rvdt1, SensorId::Rvdt2];
const CURRENT_SENSORS: &[SensorId] = &[
    SensorId::CsA1,
    SensorId::CsB1,
    SensorId::CsC1,
    SensorId::CsA2,
    SensorId::CsB2,
    SensorId::CsC2,
];
const SVS: &[SensorId] = &[SensorId::Svs];

/// Every quantity `[dispersion]` can vary, in the order the draws are made.
pub const PARAMS: &[ParamSpec] = &[
    ParamSpec {
        key: "r_phase",
        what: "coil resistance",
        apply: Apply::Relative,
        unit: "",
        sensors: &[],
        set: |p, _, x| rel(&mut p.motor.r_phase_ohm, x),
    },
    ParamSpec {
        key: "l_phase",
        what: "coil inductance",
        apply: Apply::Relative,
        unit: "",
        sensors: &[],
        set: |p, _, x| rel(&mut p.motor.l_phase_h, x),
    },
    ParamSpec {
        key: "flux_linkage",
        what: "magnet flux linkage",
        apply: Apply::Relative,
        unit: "",
        sensors: &[],
        set: |p, _, x| rel(&mut p.motor.flux_linkage_wb, x),
    },
    ParamSpec {
        key: "j_rotor",
        what: "rotor inertia",
        apply: Apply::Relative,
        unit: "",
        sensors: &[],
        set: |p, _, x| rel(&mut p.motor.j_rotor_kg_m2, x),
    },
    ParamSpec {
        key: "j_surface",
        what: "surface inertia",
        apply: Apply::Relative,
        unit: "",
        sensors: &[],
        set: |p, _, x| rel(&mut p.structure.j_surface_kg_m2, x),
    },
    ParamSpec {
        key: "coulomb_friction",
        what: "motor Coulomb friction",
        apply: Apply::Relative,
        unit: "",
        sensors: &[],
        set: |p, _, x| rel(&mut p.motor.coulomb_friction_nm, x),
    },
    ParamSpec {
        key: "viscous_friction",
        what: "motor viscous friction",
        apply: Apply::Relative,
        unit: "",
        sensors: &[],
        set: |p, _, x| rel(&mut p.motor.viscous_friction_nm_s_per_rad, x),
    },
    ParamSpec {
        key: "gearbox_efficiency",
        what: "gearbox efficiency, driving and back-driven",
        apply: Apply::Relative,
        unit: "",
        sensors: &[],
        set: |p, _, x| {
            rel(&mut p.gearbox.efficiency_driving, x);
            rel(&mut p.gearbox.efficiency_backdriven, x);
        },
    },
    ParamSpec {
        key: "stiffness",
        what: "first-mode stiffness",
        apply: Apply::Relative,
        unit: "",
        sensors: &[],
        set: |p, _, x| rel(&mut p.structure.first_mode_stiffness_nm_per_rad, x),
    },
    ParamSpec {
        key: "freeplay",
        what: "hinge freeplay half-width (not below zero)",
        apply: Apply::Offset,
        unit: "rad",
        sensors: &[],
        set: |p, _, x| {
            let v = &mut p.structure.freeplay_half_width_rad;
            *v = (*v + x).max(0.0);
        },
    },
    ParamSpec {
        key: "hinge_gradient",
        what: "hinge-moment gradient (the load)",
        apply: Apply::Relative,
        unit: "",
        sensors: &[],
        set: |p, _, x| rel(&mut p.aero.dch_ddelta_per_rad, x),
    },
    ParamSpec {
        key: "supply_voltage",
        what: "supply voltage",
        apply: Apply::Relative,
        unit: "",
        sensors: &[],
        set: |p, _, x| rel(&mut p.supply.nominal_voltage_v, x),
    },
    ParamSpec {
        key: "ambient_temp",
        what: "ambient temperature of the PSU",
        apply: Apply::Offset,
        unit: "degC",
        sensors: &[],
        set: |p, _, x| p.thermal.ambient_temp_c += x,
    },
    ParamSpec {
        key: "rvdt_bias",
        what: "bias of each RVDT",
        apply: Apply::Offset,
        unit: "rad",
        sensors: RVDTS,
        set: |p, s, x| {
            if let Some(s) = s {
                p.sensors.get_mut(s).bias += x;
            }
        },
    },
    ParamSpec {
        key: "rvdt_drift",
        what: "drift of each RVDT",
        apply: Apply::Offset,
        unit: "rad/s",
        sensors: RVDTS,
        set: |p, s, x| {
            if let Some(s) = s {
                p.sensors.get_mut(s).drift_per_s += x;
            }
        },
    },
    ParamSpec {
        key: "rvdt_noise",
        what: "noise of each RVDT",
        apply: Apply::Relative,
        unit: "",
        sensors: RVDTS,
        set: |p, s, x| {
            if let Some(s) = s {
                rel(&mut p.sensors.get_mut(s).noise_std, x);
            }
        },
    },
    ParamSpec {
        key: "current_sensor_bias",
        what: "bias of each current sensor",
        apply: Apply::Offset,
        unit: "A",
        sensors: CURRENT_SENSORS,
        set: |p, s, x| {
            if let Some(s) = s {
                p.sensors.get_mut(s).bias += x;
            }
        },
    },
    ParamSpec {
        key: "svs_bias",
        what: "bias of the supply voltage sensor",
        apply: Apply::Offset,
        unit: "V",
        sensors: SVS,
        set: |p, s, x| {
            if let Some(s) = s {
                p.sensors.get_mut(s).bias += x;
            }
        },
    },
];

/// A distribution of a deviation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Distribution {
    /// `mean + sd * n`, redrawn until within `[min, max]`.
    Normal {
        /// The mean.
        mean: f64,
        /// The standard deviation (> 0).
        sd: f64,
        /// The lower bound.
        min: f64,
        /// The upper bound.
        max: f64,
    },
    /// Uniform in `[min, max]`.
    Uniform {
        /// The lower bound.
        min: f64,
        /// The upper bound.
        max: f64,
    },
}

impl Distribution {
    /// Its bounds, `(min, max)`.
    pub fn bounds(&self) -> (f64, f64) {
        match *self {
            Distribution::Normal { min, max, .. } | Distribution::Uniform { min, max } => {
                (min, max)
            }
        }
    }
}

/// The command every run of a campaign plays.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Manoeuvre {
    /// A manoeuvre drawn for each run from its seed (the campaign's
    /// generator): pull-ups, push-downs, sweeps and holds.
    Generated,
    /// The trainer profile, the same for every run.
    Trainer,
}

impl Manoeuvre {
    /// Its name in `[dispersion]`.
    pub fn as_str(self) -> &'static str {
        match self {
            Manoeuvre::Generated => "generated",
            Manoeuvre::Trainer => "trainer",
        }
    }
}

/// One dispersed quantity: what it is and how it is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Item {
    /// Index of the quantity in [`PARAMS`].
    pub param: usize,
    /// Its distribution.
    pub dist: Distribution,
}

/// The dispersion model, checked.
#[derive(Debug, Clone, PartialEq)]
pub struct Dispersion {
    /// The command of the runs.
    pub manoeuvre: Manoeuvre,
    /// The dispersed quantities, in [`PARAMS`] order.
    pub items: Vec<Item>,
}

/// One drawn value's place: the quantity and, for a sensor's, the sensor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Draw {
    /// Index of the item in [`Dispersion::items`].
    pub item: usize,
    /// The sensor, for a sensor's quantity.
    pub sensor: Option<SensorId>,
}

fn normal(sd: f64, bound: f64) -> Distribution {
    Distribution::Normal {
        mean: 0.0,
        sd,
        min: -bound,
        max: bound,
    }
}

fn uniform(min: f64, max: f64) -> Distribution {
    Distribution::Uniform { min, max }
}

impl Dispersion {
    /// The built-in model: manufacturing tolerances of a flight actuator
    /// (normal, bounded at three standard deviations), the loads and the
    /// supply of its flight envelope (uniform), sensor errors within the
    /// sensors' error budgets. `docs/montecarlo.md` gives the sources.
    pub fn builtin() -> Self {
        let table: [(&str, Distribution); 17] = [
            ("r_phase", normal(0.03, 0.09)),
            ("l_phase", normal(0.03, 0.09)),
            ("flux_linkage", normal(0.01, 0.03)),
            ("j_rotor", normal(0.03, 0.09)),
            ("j_surface", normal(0.05, 0.15)),
            ("coulomb_friction", uniform(-0.3, 0.3)),
            ("viscous_friction", uniform(-0.3, 0.3)),
            ("gearbox_efficiency", uniform(-0.05, 0.05)),
            ("stiffness", normal(0.05, 0.15)),
            ("freeplay", uniform(-0.1e-3, 0.1e-3)),
            ("hinge_gradient", uniform(-0.2, 0.2)),
            // MIL-STD-704F normal steady state of a 28 V bus: 22 to 29 V.
            (
                "supply_voltage",
                uniform(22.0 / 28.0 - 1.0, 29.0 / 28.0 - 1.0),
            ),
            ("ambient_temp", uniform(-30.0, 30.0)),
            ("rvdt_bias", normal(2.0e-4, 6.0e-4)),
            ("rvdt_noise", uniform(-0.2, 0.2)),
            ("current_sensor_bias", normal(2.0e-3, 6.0e-3)),
            ("svs_bias", normal(0.05, 0.15)),
        ];
        let items = table
            .iter()
            .map(|(key, dist)| Item {
                param: PARAMS
                    .iter()
                    .position(|p| p.key == *key)
                    .expect("a built-in key is a quantity"),
                dist: *dist,
            })
            .collect();
        Self {
            manoeuvre: Manoeuvre::Generated,
            items,
        }
    }

    /// Reads the `[dispersion]` table and checks it against `plant` (the
    /// configured plant the deviations apply to); an error names the key.
    pub fn from_table(table: &toml::Table, plant: &PlantParams) -> Result<Self, String> {
        let mut manoeuvre = Manoeuvre::Generated;
        let mut items: Vec<Item> = Vec::new();
        for (key, value) in table {
            if key == "manoeuvre" {
                manoeuvre = match value.as_str() {
                    Some("generated") => Manoeuvre::Generated,
                    Some("trainer") => Manoeuvre::Trainer,
                    _ => {
                        return Err(format!(
                            "key `dispersion.manoeuvre`: expected \"generated\" or \"trainer\", \
                             found {value}"
                        ));
                    }
                };
                continue;
            }
            let Some(param) = PARAMS.iter().position(|p| p.key == key) else {
                return Err(format!(
                    "unknown key `dispersion.{key}`: expected `manoeuvre` or one of {}",
                    PARAMS.iter().map(|p| p.key).collect::<Vec<_>>().join(", ")
                ));
            };
            let dist = distribution(key, value)?;
            items.push(Item { param, dist });
        }
        items.sort_by_key(|i| i.param);
        let d = Self { manoeuvre, items };
        d.check_bounds(plant)?;
        Ok(d)
    }

    /// Applies each bound alone to `plant` and validates the result.
    fn check_bounds(&self, plant: &PlantParams) -> Result<(), String> {
        for item in &self.items {
            let spec = &PARAMS[item.param];
            let (lo, hi) = item.dist.bounds();
            for x in [lo, hi] {
                if spec.apply == Apply::Relative && x <= -1.0 {
                    return Err(format!(
                        "key `dispersion.{}`: a relative deviation must be above -1 (the {} \
                         keeps its sign), found {x}",
                        spec.key, spec.what
                    ));
                }
                let mut p = plant.clone();
                let sensors: Vec<Option<SensorId>> = if spec.sensors.is_empty() {
                    vec![None]
                } else {
                    spec.sensors.iter().copied().map(Some).collect()
                };
                for s in sensors {
                    (spec.set)(&mut p, s, x);
                }
                p.validate().map_err(|e| {
                    format!(
                        "key `dispersion.{}`: at its bound {x} the plant is refused: {e}",
                        spec.key
                    )
                })?;
            }
        }
        Ok(())
    }

    /// The model in words, one entry a quantity (`r_phase: normal, mean 0,
    /// sd 0.03, in [-0.09, 0.09]`), the manoeuvre first: what a campaign's
    /// identity and report record of it.
    pub fn describe(&self) -> Vec<String> {
        let mut v = vec![format!("manoeuvre: {}", self.manoeuvre.as_str())];
        for item in &self.items {
            let key = PARAMS[item.param].key;
            v.push(match item.dist {
                Distribution::Normal { mean, sd, min, max } => {
                    format!("{key}: normal, mean {mean}, sd {sd}, in [{min}, {max}]")
                }
                Distribution::Uniform { min, max } => format!("{key}: uniform in [{min}, {max}]"),
            });
        }
        v
    }

    /// Every value a run draws, in order: one per quantity, one per
    /// sensor for a sensor's.
    pub fn draws(&self) -> Vec<Draw> {
        let mut v = Vec::new();
        for (i, item) in self.items.iter().enumerate() {
            let spec = &PARAMS[item.param];
            if spec.sensors.is_empty() {
                v.push(Draw {
                    item: i,
                    sensor: None,
                });
            } else {
                for &s in spec.sensors {
                    v.push(Draw {
                        item: i,
                        sensor: Some(s),
                    });
                }
            }
        }
        v
    }

    /// The name of each drawn value, as the campaign's records write it:
    /// `r_phase`, `rvdt_bias_rvdt1`.
    pub fn draw_names(&self) -> Vec<String> {
        self.draws()
            .iter()
            .map(|d| {
                let key = PARAMS[self.items[d.item].param].key;
                match d.sensor {
                    Some(s) => format!("{key}_{}", s.as_str()),
                    None => key.to_string(),
                }
            })
            .collect()
    }

    /// `plant` with the drawn deviations `values` (in [`Dispersion::draws`]
    /// order) applied.
    pub fn apply(&self, plant: &PlantParams, values: &[f64]) -> PlantParams {
        let mut p = plant.clone();
        for (d, &x) in self.draws().iter().zip(values) {
            (PARAMS[self.items[d.item].param].set)(&mut p, d.sensor, x);
        }
        p
    }
}

fn distribution(key: &str, value: &toml::Value) -> Result<Distribution, String> {
    let Some(t) = value.as_table() else {
        return Err(format!(
            "key `dispersion.{key}`: expected a table such as \
             {{ dist = \"normal\", sd = 0.03, min = -0.1, max = 0.1 }}, found {value}"
        ));
    };
    let num = |field: &str| -> Result<Option<f64>, String> {
        match t.get(field) {
            None => Ok(None),
            Some(v) => {
                let x = v
                    .as_float()
                    .or_else(|| v.as_integer().map(|i| i as f64))
                    .ok_or_else(|| {
                        format!("key `dispersion.{key}.{field}`: expected a number, found {v}")
                    })?;
                if !x.is_finite() {
                    return Err(format!(
                        "key `dispersion.{key}.{field}`: expected a finite number, found {x}"
                    ));
                }
                Ok(Some(x))
            }
        }
    };
    let need = |field: &str| -> Result<f64, String> {
        num(field)?.ok_or_else(|| format!("key `dispersion.{key}`: `{field}` is missing"))
    };
    let dist = t.get("dist").and_then(|v| v.as_str());
    let allowed: &[&str] = match dist {
        Some("normal") => &["dist", "mean", "sd", "min", "max"],
        Some("uniform") => &["dist", "min", "max"],
        _ => {
            return Err(format!(
                "key `dispersion.{key}.dist`: expected \"normal\" or \"uniform\", found {}",
                t.get("dist")
                    .map_or_else(|| "nothing".to_string(), |v| v.to_string())
            ));
        }
    };
    if let Some(extra) = t.keys().find(|k| !allowed.contains(&k.as_str())) {
        return Err(format!(
            "unknown key `dispersion.{key}.{extra}`: a {} distribution takes {}",
            dist.unwrap_or(""),
            allowed.join(", ")
        ));
    }
    let (min, max) = (need("min")?, need("max")?);
    if min > max {
        return Err(format!(
            "key `dispersion.{key}`: `min` ({min}) must not be above `max` ({max})"
        ));
    }
    Ok(match dist {
        Some("normal") => {
            let sd = need("sd")?;
            if sd <= 0.0 {
                return Err(format!(
                    "key `dispersion.{key}.sd`: expected a positive number, found {sd}"
                ));
            }
            let mean = num("mean")?.unwrap_or(0.0);
            if !(min..=max).contains(&mean) {
                return Err(format!(
                    "key `dispersion.{key}.mean`: {mean} must lie within [min, max] = \
                     [{min}, {max}]"
                ));
            }
            Distribution::Normal { mean, sd, min, max }
        }
        _ => Distribution::Uniform { min, max },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Dispersion, String> {
        let t: toml::Table = toml::from_str(text).unwrap();
        Dispersion::from_table(&t, &PlantParams::default())
    }

    proptest::proptest! {
        /// Any table of keys and values: a model or an error naming a
        /// `dispersion.` key, never a panic.
        #[test]
        fn any_section_is_a_model_or_an_error(
            key in "(r_phase|l_phase|freeplay|supply_voltage|rvdt_bias|manoeuvre|x)",
            dist in "(normal|uniform|cauchy)",
            sd in proptest::num::f64::ANY,
            min in proptest::num::f64::ANY,
            max in proptest::num::f64::ANY,
        ) {
            let mut t = toml::Table::new();
            let mut e = toml::Table::new();
            e.insert("dist".into(), toml::Value::String(dist));
            e.insert("sd".into(), toml::Value::Float(sd));
            e.insert("min".into(), toml::Value::Float(min));
            e.insert("max".into(), toml::Value::Float(max));
            t.insert(key, toml::Value::Table(e));
            match Dispersion::from_table(&t, &PlantParams::default()) {
                Ok(d) => {
                    for item in &d.items {
                        let (lo, hi) = item.dist.bounds();
                        proptest::prop_assert!(lo.is_finite() && hi.is_finite() && lo <= hi);
                    }
                }
                Err(m) => proptest::prop_assert!(m.contains("dispersion."), "{}", m),
            }
        }
    }

    #[test]
    fn the_builtin_model_is_valid_and_draws_per_sensor() {
        let d = Dispersion::builtin();
        d.check_bounds(&PlantParams::default()).unwrap();
        let names = d.draw_names();
        assert!(names.contains(&"rvdt_bias_rvdt1".to_string()));
        assert!(names.contains(&"current_sensor_bias_cs_c2".to_string()));
        assert_eq!(names.len(), d.draws().len());
        // 13 quantities of one draw; RVDT bias and noise twice each, six
        // current sensors, one SVS.
        assert_eq!(names.len(), 13 + 2 + 2 + 6 + 1);
    }

    #[test]
    fn applies_relative_and_offset_deviations() {
        let d = parse(
            "r_phase = { dist = \"uniform\", min = 0.1, max = 0.1 }\n\
             rvdt_bias = { dist = \"normal\", sd = 1e-4, min = -1e-3, max = 1e-3 }\n",
        )
        .unwrap();
        let base = PlantParams::default();
        let p = d.apply(&base, &[0.1, 1e-4, -2e-4]);
        assert!((p.motor.r_phase_ohm - base.motor.r_phase_ohm * 1.1).abs() < 1e-15);
        assert_eq!(p.sensors.rvdt1.bias, base.sensors.rvdt1.bias + 1e-4);
        assert_eq!(p.sensors.rvdt2.bias, base.sensors.rvdt2.bias - 2e-4);
        assert_eq!(p.motor.l_phase_h, base.motor.l_phase_h);
    }

    #[test]
    fn refuses_bad_entries_naming_the_key() {
        let cases = [
            (
                "r_phas = { dist = \"uniform\", min = 0, max = 1 }",
                "dispersion.r_phas",
            ),
            ("r_phase = 3", "dispersion.r_phase"),
            (
                "r_phase = { dist = \"gauss\", min = 0, max = 1 }",
                "dispersion.r_phase.dist",
            ),
            (
                "r_phase = { dist = \"normal\", min = 0, max = 1 }",
                "`sd` is missing",
            ),
            (
                "r_phase = { dist = \"normal\", sd = -1, min = 0, max = 1 }",
                "r_phase.sd",
            ),
            (
                "r_phase = { dist = \"uniform\", min = 1, max = 0 }",
                "must not be above",
            ),
            (
                "r_phase = { dist = \"uniform\", sd = 1, min = 0, max = 1 }",
                "r_phase.sd",
            ),
            (
                "r_phase = { dist = \"uniform\", min = -1, max = 0 }",
                "above -1",
            ),
            (
                "r_phase = { dist = \"uniform\", min = 0, max = nan }",
                "finite",
            ),
            (
                "gearbox_efficiency = { dist = \"uniform\", min = 0, max = 0.5 }",
                "refused",
            ),
            ("manoeuvre = \"random\"", "dispersion.manoeuvre"),
            (
                "r_phase = { dist = \"normal\", sd = 1, mean = 2, min = 0, max = 1 }",
                "mean",
            ),
        ];
        for (text, want) in cases {
            let e = parse(text).unwrap_err();
            assert!(e.contains(want), "{text}: {e}");
        }
        assert_eq!(parse("").unwrap().items.len(), 0);
        assert_eq!(
            parse("manoeuvre = \"trainer\"").unwrap().manoeuvre,
            Manoeuvre::Trainer
        );
    }
}
