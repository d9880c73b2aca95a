//! `shaketable tune-valves`.

/// Arguments of `shaketable tune-valves`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Run `shaketable tune-valves`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`shaketable tune-valves` is not implemented yet")
}
