//! `shaketable describe`: the rig file of a plant — what the gain design reads of each table
//! (`TableDescription`: layout, mass per DOF, static load, valve flow gains at null, oil-column
//! stiffness, areas), written from the simulated plant. A lab edits it to its measured values
//! and passes it to `run`, `commission` or `tune-sync` with `--plant HOST:PORT --rig FILE`.

use std::path::PathBuf;

use anyhow::Context;
use shaketable::plant::describe_tables;

use crate::output::{Format, print_json, write_text};
use crate::rig_args::RigFile;

/// Arguments of `shaketable describe`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Plant parameters (TOML, the `PlantParams` fields) or a scenario file (its `[plant]` table
    /// and seed are used), as for `plant-server`. Default: the paper's dual-table plant.
    pub config: Option<PathBuf>,
    /// Override the seed of the plant (spreads).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Write the rig file here (TOML, one `[[table]]` per table); stdout when absent.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Output format on stdout when there is no --out: TOML (text) or json.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

/// Run `shaketable describe`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if !matches!(args.format, Format::Text | Format::Json) {
        anyhow::bail!("--format: describe prints text (TOML) or json");
    }
    let params = crate::scenario_io::plant_source(args.config.as_deref(), args.seed)?;
    let file = RigFile {
        table: describe_tables(&params).context("invalid plant parameters")?,
    };
    let toml = format!(
        "# Rig file written by `shaketable describe`: what the gain design reads of each table.\n\
         # SI units: m, kg (kg m^2 for rotations), N, m/s per unit valve command, N/m, m^2, s.\n{}",
        toml::to_string(&file).context("cannot write the rig file")?
    );
    match (&args.out, args.format) {
        (Some(path), _) => {
            write_text(path, &toml)?;
            println!("wrote {}", path.display());
        }
        (None, Format::Json) => print_json(&file)?,
        (None, _) => print!("{toml}"),
    }
    Ok(())
}
