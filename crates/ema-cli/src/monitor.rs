//! `ema monitor`.

/// Arguments of `ema monitor`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `ema monitor`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`ema monitor` is not built yet")
}
