//! `shaketable design`.

/// Arguments of `shaketable design`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Run `shaketable design`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`shaketable design` is not implemented yet")
}
