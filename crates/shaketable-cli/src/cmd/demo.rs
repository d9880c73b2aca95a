//! `shaketable demo`.

/// Arguments of `shaketable demo`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Run `shaketable demo`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`shaketable demo` is not implemented yet")
}
