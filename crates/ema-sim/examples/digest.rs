//! Bitwise digest of a set of runs (both fidelities, four fault cases):
//! a refactoring of the hot path that must not change a single bit is
//! checked by comparing this output before and after.
//! `cargo run --release -p ema-sim --example digest -- [DEAD_TIME_S]`
use ema_sim::*;
use std::hash::{DefaultHasher, Hasher};
fn main() {
    let dead: f64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.0);
    let n = 3000usize;
    let time_s: Vec<f64> = (0..=n).map(|k| k as f64 * 1e-3).collect();
    let theta_demand_rad = time_s
        .iter()
        .map(|&t| {
            if t < 0.1 {
                0.0
            } else if t < 1.0 {
                0.3
            } else {
                -0.2
            }
        })
        .collect();
    let prof = CommandProfile {
        time_s,
        theta_demand_rad,
        manoeuvre_starts_s: vec![0.0],
    };
    for fid in [Fidelity::Averaged, Fidelity::Switching] {
        for case in 0..4 {
            let mut cfg = SimConfig::reference(fid, 7);
            cfg.plant.drive.dead_time_s = dead;
            let mut fs = FaultSchedule::new();
            match case {
                1 => {
                    fs.push(Fault {
                        time_s: 0.5,
                        kind: FaultKind::OpenCoil { phase: Phase::A },
                    });
                    fs.push(Fault {
                        time_s: 1.5,
                        kind: FaultKind::ShortCoil { phase: Phase::B },
                    });
                }
                2 => {
                    fs.push(Fault {
                        time_s: 0.5,
                        kind: FaultKind::Magnet { remaining: 0.6 },
                    });
                    fs.push(Fault {
                        time_s: 0.7,
                        kind: FaultKind::Supply { remaining: 0.7 },
                    });
                    fs.push(Fault {
                        time_s: 2.0,
                        kind: FaultKind::Jam,
                    });
                }
                3 => {
                    fs.push(Fault {
                        time_s: 0.3,
                        kind: FaultKind::ShortCoil { phase: Phase::C },
                    });
                    fs.push(Fault {
                        time_s: 0.4,
                        kind: FaultKind::SensorStuck {
                            sensor: SensorId::Resolver,
                        },
                    });
                }
                _ => {}
            }
            let r = simulate(&cfg, &prof, &fs, 3.0, &mut |_| {}).unwrap();
            let mut h = DefaultHasher::new();
            let t = &r.record;
            for v in [
                &t.samples.theta_lever_rad,
                &t.samples.theta_surface_rad,
                &t.samples.i_a_a,
                &t.samples.i_b_a,
                &t.samples.i_c_a,
                &t.samples.motor_speed_rad_s,
                &t.samples.supply_voltage_v,
                &t.samples.theta_rvdt1_rad,
                &t.monitor("olm").unwrap().u,
                &t.monitor("ilm").unwrap().u,
            ] {
                for x in v.iter() {
                    h.write_u64(x.to_bits());
                }
            }
            let e = &r.energy;
            let mut he = DefaultHasher::new();
            for x in e.terms_j() {
                he.write_u64(x.to_bits());
            }
            println!(
                "{} case{} {:016x} energy {:016x} last_lever {:.9e} supply_j {:.12e} resid {:.3e}",
                fid.as_str(),
                case,
                h.finish(),
                he.finish(),
                t.samples.theta_lever_rad.last().unwrap(),
                e.supply_j,
                e.residual_j
            );
        }
    }
}
