//! `ema simulate`.

/// Arguments of `ema simulate`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `ema simulate`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`ema simulate` is not built yet")
}
