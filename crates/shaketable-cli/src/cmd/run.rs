//! `shaketable run`.

/// Arguments of `shaketable run`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Run `shaketable run`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`shaketable run` is not implemented yet")
}
