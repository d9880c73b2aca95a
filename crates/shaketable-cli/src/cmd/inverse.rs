//! `shaketable inverse`.

/// Arguments of `shaketable inverse`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Run `shaketable inverse`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`shaketable inverse` is not implemented yet")
}
