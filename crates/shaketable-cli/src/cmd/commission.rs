//! `shaketable commission`.

/// Arguments of `shaketable commission`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Run `shaketable commission`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`shaketable commission` is not implemented yet")
}
