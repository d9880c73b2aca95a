//! `shaketable tune-sync`.

/// Arguments of `shaketable tune-sync`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Run `shaketable tune-sync`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`shaketable tune-sync` is not implemented yet")
}
