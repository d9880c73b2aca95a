//! `shaketable plant-server`.

/// Arguments of `shaketable plant-server`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Run `shaketable plant-server`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`shaketable plant-server` is not implemented yet")
}
