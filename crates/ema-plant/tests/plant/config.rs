//! Configuration from TOML: defaults, overrides, unknown keys, bad values.

use ema_plant::{ConfigError, PlantConfig, PlantParams};

fn parse(text: &str) -> Result<PlantConfig, String> {
    toml::from_str::<PlantConfig>(text).map_err(|e| e.to_string())
}

fn resolve(text: &str) -> Result<PlantParams, ConfigError> {
    parse(text).expect("parses").resolve()
}

#[test]
fn empty_config_is_the_reference_actuator() {
    assert_eq!(resolve("").unwrap(), PlantParams::default());
    PlantParams::default().validate().unwrap();
}

#[test]
fn a_value_given_replaces_only_that_value() {
    let p = resolve("[motor]\nr_phase_ohm = 2.5\n[sensors.rvdt2]\nbias = 1e-3\n").unwrap();
    let d = PlantParams::default();
    assert_eq!(p.motor.r_phase_ohm, 2.5);
    assert_eq!(p.motor.l_phase_h, d.motor.l_phase_h);
    assert_eq!(p.sensors.rvdt2.bias, 1e-3);
    assert_eq!(p.sensors.rvdt2.noise_std, d.sensors.rvdt2.noise_std);
    assert_eq!(p.sensors.rvdt1, d.sensors.rvdt1);
}

#[test]
fn unknown_keys_are_rejected_at_every_level() {
    for (text, key) in [
        ("bogus = 1\n", "bogus"),
        ("[motr]\nr_phase_ohm = 1\n", "motr"),
        ("[motor]\nr_phase = 1\n", "r_phase"),
        ("[sensors.rvdt3]\nbias = 0\n", "rvdt3"),
        ("[sensors.rvdt2]\nbais = 0\n", "bais"),
        ("[solver]\nstep = 1e-6\n", "step"),
    ] {
        let e = parse(text).expect_err(text);
        assert!(e.contains(key), "{text}: {e}");
    }
}

#[test]
fn bad_values_are_rejected_naming_the_key() {
    for (text, key) in [
        ("[motor]\nr_phase_ohm = -1.0\n", "plant.motor.r_phase_ohm"),
        ("[motor]\npole_pairs = 0\n", "plant.motor.pole_pairs"),
        ("[motor]\nl_phase_h = nan\n", "plant.motor.l_phase_h"),
        ("[drive]\ndead_time_s = 1e-3\n", "plant.drive.dead_time_s"),
        (
            "[gearbox]\nefficiency_driving = 1.5\n",
            "plant.gearbox.efficiency_driving",
        ),
        (
            "[structure]\nfreeplay_half_width_rad = -1e-4\n",
            "plant.structure.freeplay_half_width_rad",
        ),
        (
            "[aero]\ndynamic_pressure_pa = inf\n",
            "plant.aero.dynamic_pressure_pa",
        ),
        (
            "[sensors.cs_b2]\nnoise_std = -0.1\n",
            "plant.sensors.cs_b2.noise_std",
        ),
        (
            "[sensors.resolver]\nrange = 0.0\n",
            "plant.sensors.resolver.range",
        ),
        (
            "[thermal]\ncapacitance_j_per_k = 0\n",
            "plant.thermal.capacitance_j_per_k",
        ),
        (
            "[supply]\nnominal_voltage_v = 0\n",
            "plant.supply.nominal_voltage_v",
        ),
    ] {
        let e = resolve(text).expect_err(text);
        assert_eq!(e.key, key, "{text}: {e}");
        assert!(
            e.to_string().contains(key) && e.to_string().contains("expected"),
            "{e}"
        );
    }
}

#[test]
fn an_unstable_substep_is_rejected() {
    // 200 us puts the smoothed gearbox loss beyond the stability limit.
    let e = resolve("[solver]\nmax_substep_s = 200e-6\n").unwrap_err();
    assert_eq!(e.key, "plant.solver.max_substep_s");
    assert!(e.expected.contains("scheme"), "{e}");
    let e = resolve("[solver]\nscheme = \"rk4\"\nmax_substep_s = 200e-6\n").unwrap_err();
    assert!(e.expected.contains("Rk4"), "{e}");
    // RK4's larger stability region accepts 90 us, Heun's does not (its
    // bound is about 72 us for the reference winding).
    assert!(resolve("[solver]\nscheme = \"rk4\"\nmax_substep_s = 90e-6\n").is_ok());
    assert!(resolve("[solver]\nscheme = \"heun\"\nmax_substep_s = 90e-6\n").is_err());
    // A stiffer end stop at the default sub-step, too.
    let e = resolve("[structure]\nstop_stiffness_nm_per_rad = 1e12\n").unwrap_err();
    assert_eq!(e.key, "plant.solver.max_substep_s");
    // A thermal time constant of 1 ms: named, with the element.
    let e =
        resolve("[thermal]\ncapacitance_j_per_k = 1e-3\nresistance_k_per_w = 1e-3\n").unwrap_err();
    assert!(e.expected.contains("plant.thermal"), "{e}");
}

/// A value so far out of range that a derived stiffness is no number is
/// named at its own key, not as a sub-step "at most NaN s" (a gear ratio
/// of 1e-200 made the end stops' stiffness 0/0).
#[test]
fn a_value_out_of_physical_size_is_named_not_the_substep() {
    let e = resolve("[gearbox]\nratio = 1e-200\n").unwrap_err();
    assert_eq!(e.key, "plant.gearbox.ratio", "{e}");
    assert!(e.expected.contains("[0.001, 1e5]"), "{e}");
    let e = resolve("[structure]\nstop_stiffness_nm_per_rad = 1e308\n").unwrap_err();
    assert_eq!(e.key, "plant.structure", "{e}");
    assert!(!e.to_string().contains("NaN s"), "{e}");
    assert!(e.expected.contains("no finite stiffness"), "{e}");
}

/// A winding too resistive to start the motor against its friction is
/// named as such (not as a solver step it makes meaningless).
#[test]
fn a_winding_that_cannot_start_the_motor_is_named() {
    for r in ["1e4", "1e5", "1e300"] {
        let e = resolve(&format!("[motor]\nr_phase_ohm = {r}\n")).unwrap_err();
        assert_eq!(e.key, "plant.motor.r_phase_ohm", "{e}");
        assert!(
            e.expected.contains("must exceed the Coulomb friction"),
            "{e}"
        );
    }
    // 1 kOhm still starts it (stall torque 0.0136 N m against 0.005 N m).
    assert!(resolve("[motor]\nr_phase_ohm = 1e3\n").is_ok());
}

/// A supply voltage far below any actuator's is named at its own key (not
/// as a winding that cannot start the motor at that voltage), and no
/// message writes a number in hundreds of digits.
#[test]
fn a_tiny_supply_is_named_and_numbers_stay_short() {
    for v in ["1e-300", "0.5", "2e4"] {
        let e = resolve(&format!("[supply]\nnominal_voltage_v = {v}\n")).unwrap_err();
        assert_eq!(e.key, "plant.supply.nominal_voltage_v", "{e}");
        assert!(e.expected.contains("[1 V, 10 kV]"), "{e}");
    }
    assert!(resolve("[supply]\nnominal_voltage_v = 1\n").is_ok());
    for text in [
        "[supply]\nnominal_voltage_v = 1e-300\n",
        "[motor]\nr_phase_ohm = 1e300\n",
        "[motor]\nflux_linkage_wb = -1e308\n",
        "[structure]\nstop_stiffness_nm_per_rad = 1e308\n",
        "[solver]\nmax_substep_s = 1e-300\n",
    ] {
        let e = resolve(text).unwrap_err().to_string();
        assert!(e.len() < 400, "{text}: {} chars: {e}", e.len());
        assert!(!e.contains("00000000"), "{text}: {e}");
    }
}

#[test]
fn wrong_types_are_rejected() {
    let e = parse("[motor]\npole_pairs = 4.5\n").unwrap_err();
    assert!(e.contains("pole_pairs") || e.contains("integer"), "{e}");
    let e = parse("[sensors.resolver]\nwrap = 1\n").unwrap_err();
    assert!(e.contains("wrap") || e.contains("bool"), "{e}");
    let e = parse("[solver]\nscheme = \"euler\"\n").unwrap_err();
    assert!(e.contains("euler") || e.contains("heun"), "{e}");
}

/// Heun's scheme grows an oscillation a little each step: the first mode
/// may not grow by more than 1 % over the run. An aerodynamic spring that
/// rings it fast (at 5e9 Pa the run diverged) is refused for any run; an
/// undamped mode at the reference frequency is fine for the campaign's
/// 31.2 s and refused for a day; RK4 is not concerned.
#[test]
fn heun_may_not_grow_the_first_mode_over_the_run() {
    let stiff =
        resolve("[aero]\ndynamic_pressure_pa = 5e9\n[solver]\nmax_substep_s = 40e-6\n").unwrap();
    let e = stiff.check_first_mode_growth(0.5).unwrap_err();
    assert_eq!(e.key, "plant.solver.max_substep_s");
    assert!(e.expected.contains("first mode"), "{e}");
    let undamped = resolve(
        "[structure]\nfirst_mode_damping_nm_s_per_rad = 0\n[solver]\nmax_substep_s = 40e-6\n",
    )
    .unwrap();
    undamped.check_first_mode_growth(31.2).unwrap();
    let e = undamped.check_first_mode_growth(86_400.0).unwrap_err();
    assert!(e.expected.contains("for a run of 86400 s"), "{e}");
    PlantParams::default()
        .check_first_mode_growth(86_400.0)
        .unwrap();
    let rk4 = resolve("[aero]\ndynamic_pressure_pa = 5e9\n[solver]\nscheme = \"rk4\"\n");
    rk4.unwrap().check_first_mode_growth(86_400.0).unwrap();
}
