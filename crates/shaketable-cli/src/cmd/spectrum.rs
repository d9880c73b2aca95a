//! `shaketable spectrum`.

/// Arguments of `shaketable spectrum`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Run `shaketable spectrum`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`shaketable spectrum` is not implemented yet")
}
