//! What the campaign's integration tests share.

use ema_campaign::cases::Case;
use ema_io::profile::trainer;
use ema_sim::{Fidelity, SimConfig, SimResult, simulate};

/// One case of the campaign on `cfg`, over the whole trainer profile.
#[allow(dead_code)] // not every test crate runs a case this way
pub fn run(cfg: &SimConfig, case: Case) -> SimResult {
    let profile = trainer();
    let mut cfg = cfg.clone();
    ema_campaign::cases::for_table2(&mut cfg);
    simulate(
        &cfg,
        &profile,
        &case.schedule(),
        profile.duration_s(),
        &mut |_| {},
    )
    .expect("the reference campaign runs")
}

/// A configuration shipped in `examples/`, loaded as a user's `--config`.
#[allow(dead_code)] // not every test crate loads an example
pub fn example_config(name: &str, fidelity: Fidelity) -> SimConfig {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name);
    ema_io::load::load_config(&path, fidelity, 0).expect("the shipped example configuration loads")
}
