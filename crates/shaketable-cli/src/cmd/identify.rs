//! `shaketable identify`.

/// Arguments of `shaketable identify`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Run `shaketable identify`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`shaketable identify` is not implemented yet")
}
