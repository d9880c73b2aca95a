//! `shaketable frf`.

/// Arguments of `shaketable frf`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Run `shaketable frf`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`shaketable frf` is not implemented yet")
}
