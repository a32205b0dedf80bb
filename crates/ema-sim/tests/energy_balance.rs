//! Energy balance over a closed-loop manoeuvre: the supply's energy equals
//! the losses plus the load work plus the change of stored energy to
//! better than 1 % (of the supply energy), in both fidelities.

mod common;
use common::*;
use ema_sim::Fidelity;

#[test]
fn energy_balances_within_1_percent() {
    let prof = normal_manoeuvre();
    for fid in [Fidelity::Averaged, Fidelity::Switching] {
        let r = run(&config(fid), &prof, prof.duration_s());
        let e = r.energy;
        let rel = e.residual_j / e.supply_j;
        println!(
            "{}: {e:?}\n  residual {:.3e} J = {:.2e} of the supply energy",
            fid.as_str(),
            e.residual_j,
            rel
        );
        assert!(e.supply_j > 0.1, "the manoeuvre draws energy");
        assert!(e.copper_j > 0.0 && e.friction_j > 0.0 && e.gearbox_j > 0.0);
        assert!(rel.abs() < 0.01);
    }
}
