//! `shaketable control`.

/// Arguments of `shaketable control`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Run `shaketable control`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`shaketable control` is not implemented yet")
}
