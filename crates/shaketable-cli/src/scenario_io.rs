//! Loading a scenario file: TOML -> validated spec, plant parameters with overrides, the
//! controller parameter file, records and the reference, with errors that name file and field.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use shaketable::control::dof_state::DofState;
use shaketable::experiment::params_file::ControllerParamsFile;
use shaketable::experiment::recording::decimation_for;
use shaketable::experiment::reference::{assemble, signal_trajectory};
use shaketable::experiment::scenario::{ScenarioSpec, SignalSpec};
use shaketable::plant::PlantParams;
use shaketable::signals::record::{Record, parse_record};
use shaketable::types::N_DOF;

use crate::output::read_text;

/// A scenario ready to run.
#[derive(Debug, Clone)]
pub struct LoadedScenario {
    /// The spec as read (after flag overrides).
    pub spec: ScenarioSpec,
    /// Where the scenario came from (for messages); `<built-in>` for embedded ones.
    pub source: String,
    /// Plant parameters: defaults, then the scenario's `[plant]` table, then the seed.
    pub plant: PlantParams,
    /// Tuned gains and identified models (empty when the scenario names no file).
    pub params: ControllerParamsFile,
    /// One reference sample per controller period, shared by every variant that plays it.
    pub reference: std::sync::Arc<[DofState]>,
    /// DOFs with a reference.
    pub tracked: [bool; N_DOF],
    /// Record every n-th sample (1: all): by default the smallest n that keeps the recordings of
    /// all variants within `RECORDING_BUDGET_BYTES` (`--record-every` sets it). The metrics
    /// always cover every sample.
    pub record_every: usize,
    /// Records loaded for `signal = "record"` references, by DOF index.
    pub records: Vec<(usize, Record)>,
}

/// The command-line flags that override a scenario file (`run`, `control`).
#[derive(Debug, Clone, Default, clap::Args)]
pub struct OverrideFlags {
    /// Override the scenario's duration, s.
    #[arg(long)]
    pub duration: Option<f64>,
    /// Override the scenario's seed (plant spreads, noise, random references; must match the
    /// plant server's for a like-for-like `control` run).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Controller parameter file (tuned sync gains, identified models) instead of the scenario's.
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Record every N-th sample in the CSV and plots (1..=1000000; the metrics always cover
    /// every sample). Default: 1, or the smallest N that keeps the recordings of all variants
    /// within 256 MiB for a long run (a note says so).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    pub record_every: Option<u64>,
}

impl OverrideFlags {
    /// Apply `--record-every` to a loaded scenario, or tell on stderr when the default
    /// decimated the recording.
    pub fn apply_recording(&self, scn: &mut LoadedScenario) {
        match self.record_every {
            Some(n) => scn.record_every = n as usize,
            None if scn.record_every > 1 => eprintln!(
                "note: recording every {}th sample to keep the recordings within 256 MiB (metrics use every sample; --record-every 1 keeps all)",
                scn.record_every
            ),
            None => {}
        }
    }
}

impl OverrideFlags {
    /// The overrides these flags ask for.
    pub fn overrides(&self) -> Overrides {
        Overrides {
            duration_s: self.duration,
            seed: self.seed,
            params: self.params.clone(),
            params_file: None,
        }
    }
}

/// Flag overrides of a scenario (`--duration`, `--seed`, `--params`).
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    pub duration_s: Option<f64>,
    pub seed: Option<u64>,
    pub params: Option<PathBuf>,
    /// An already loaded parameter file (takes precedence over `params`).
    pub params_file: Option<ControllerParamsFile>,
}

/// Read and prepare a scenario file.
pub fn load(path: &Path, overrides: &Overrides) -> anyhow::Result<LoadedScenario> {
    let text = read_text(path)?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    from_text(&text, &path.display().to_string(), &dir, overrides)
}

/// Prepare a scenario from TOML text; relative paths resolve against `dir`.
pub fn from_text(
    text: &str,
    source: &str,
    dir: &Path,
    overrides: &Overrides,
) -> anyhow::Result<LoadedScenario> {
    let mut spec = ScenarioSpec::from_toml(text).with_context(|| format!("{source}: invalid scenario"))?;
    if let Some(d) = overrides.duration_s {
        spec.duration_s = d;
    }
    if let Some(s) = overrides.seed {
        spec.seed = s;
    }
    spec.validate()
        .with_context(|| format!("{source}: invalid scenario"))?;
    let mut plant = match &spec.plant {
        Some(table) => toml::Value::Table(table.clone())
            .try_into::<PlantParams>()
            .with_context(|| format!("{source}: invalid [plant] table"))?,
        None => PlantParams::default(),
    };
    if overrides.seed.is_some() || spec.plant.as_ref().is_none_or(|t| !t.contains_key("seed")) {
        plant.seed = spec.seed;
    }
    plant
        .validate()
        .map_err(|e| anyhow::anyhow!("{source}: [plant]: {e}"))?;
    let params = match (&overrides.params, &spec.params) {
        _ if overrides.params_file.is_some() => overrides.params_file.clone().unwrap_or_default(),
        (Some(p), _) => load_params(p)?,
        (None, Some(rel)) => load_params(&dir.join(rel))?,
        (None, None) => ControllerParamsFile::default(),
    };
    let dt = plant.period;
    let n = (spec.duration_s / dt).round() as usize;
    if n < 2 {
        bail!(
            "{source}: duration_s = {} s is shorter than two controller periods",
            spec.duration_s
        );
    }
    let mut trajectories = Vec::new();
    let mut records = Vec::new();
    let mut tracked = [false; N_DOF];
    for (dof, signal) in spec.references() {
        let record = match &signal {
            SignalSpec::Record { file, .. } => {
                let path = dir.join(file);
                let text = read_text(&path).with_context(|| format!("{source}: reference.{}", dof.name()))?;
                let record = parse_record(&text, &path.display().to_string(), None)?;
                Some(record)
            }
            _ => None,
        };
        let t = signal_trajectory(dof, &signal, n, dt, spec.seed, record.as_ref())
            .with_context(|| format!("{source}: cannot build the reference"))?;
        tracked[dof.index()] = true;
        if let Some(r) = record {
            records.push((dof.index(), r));
        }
        trajectories.push((dof, t));
    }
    let reference: std::sync::Arc<[DofState]> = assemble(n, &trajectories).into();
    let record_every = decimation_for(reference.len(), plant.num_tables, spec.variants.len());
    Ok(LoadedScenario {
        spec,
        source: source.to_string(),
        plant,
        params,
        reference,
        tracked,
        records,
        record_every,
    })
}

/// Read a controller parameter file.
pub fn load_params(path: &Path) -> anyhow::Result<ControllerParamsFile> {
    let text = read_text(path)?;
    toml::from_str(&text).with_context(|| format!("{}: invalid parameter file", path.display()))
}

/// Write a controller parameter file.
pub fn save_params(path: &Path, params: &ControllerParamsFile) -> anyhow::Result<()> {
    let text = toml::to_string_pretty(params).context("cannot serialize the parameter file")?;
    crate::output::write_text(path, &text)
}
