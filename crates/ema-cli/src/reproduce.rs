//! `ema reproduce`.

/// Arguments of `ema reproduce`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `ema reproduce`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`ema reproduce` is not built yet")
}
