//! `shaketable drive`.

/// Arguments of `shaketable drive`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Run `shaketable drive`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`shaketable drive` is not implemented yet")
}
