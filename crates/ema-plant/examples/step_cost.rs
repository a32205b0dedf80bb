//! Runs many plant steps so that `perf stat` can count cycles per step
//! independently of the machine's load: `step_cost averaged|switching N`.
use ema_plant::{Bridge, EnergyLedger, PlantFaults, PlantParams, PlantState, step};
use std::hint::black_box;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mode = args.get(1).map_or("averaged", String::as_str);
    let n: usize = args
        .get(2)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1_000_000);
    let mut p = PlantParams::default();
    if args.get(3).map(String::as_str) == Some("rk4") {
        p.solver.scheme = ema_plant::Scheme::Rk4;
    }
    let f = PlantFaults::default();
    let mut s0 = PlantState::at_rest(&p, 0.2);
    s0.omega_m_rad_s = 50.0;
    s0.omega_s_rad_s = 50.0 / 80.0;
    s0.i_abc_a = [0.5, -0.2, -0.3];
    let mut s = s0;
    let mut ledger = EnergyLedger::default();
    let (b, dt) = match mode {
        "switching" => (
            [Bridge::Positive, Bridge::Freewheel, Bridge::Negative],
            3.85e-6,
        ),
        _ => (
            [
                Bridge::Averaged(0.42),
                Bridge::Averaged(-0.31),
                Bridge::Averaged(-0.11),
            ],
            50e-6,
        ),
    };
    for _ in 0..n {
        step(&p, &mut s, black_box(&b), &f, black_box(dt), &mut ledger);
        if s.theta_m_rad.abs() > 30.0 || s.i_abc_a[0].abs() > 5.0 {
            s = s0;
        }
    }
    println!("{}", black_box(s.theta_m_rad) + ledger.residual_j);
}
