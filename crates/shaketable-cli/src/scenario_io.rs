//! Loading a scenario file: TOML -> validated spec, plant parameters with overrides, the
//! controller parameter file, records and the reference, with errors that name file and field.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use shaketable::control::base_design::TableDescription;
use shaketable::experiment::params_file::ControllerParamsFile;
use shaketable::experiment::reference::{SignalSource, record_drive_samples};
use shaketable::experiment::scenario::{
    MAX_DURATION_S, ResolvedScenario, ScenarioInputs, ScenarioSpec, SignalSpec,
};
use shaketable::plant::PlantParams;
use shaketable::signals::drive::parse_drive_csv;
use shaketable::signals::record::parse_record;
use shaketable::types::Dof;

use crate::output::read_text;

/// A scenario ready to run: the library's [`ResolvedScenario`] (every field reads through) and
/// the file it came from.
#[derive(Debug, Clone)]
pub struct LoadedScenario {
    /// The scenario, resolved once.
    pub resolved: ResolvedScenario,
    /// Where the scenario came from (for messages); `<built-in>` for embedded ones.
    pub source: String,
}

impl std::ops::Deref for LoadedScenario {
    type Target = ResolvedScenario;
    fn deref(&self) -> &ResolvedScenario {
        &self.resolved
    }
}

impl std::ops::DerefMut for LoadedScenario {
    fn deref_mut(&mut self) -> &mut ResolvedScenario {
        &mut self.resolved
    }
}

/// The command-line flags that override a scenario file (`run`, `control`).
#[derive(Debug, Clone, Default, clap::Args)]
pub struct OverrideFlags {
    /// Override the scenario's duration, s (above 0, at most 100000; the memory of the run is
    /// limited by --max-memory-mb).
    #[arg(long, value_parser = crate::limits::positive_up_to(MAX_DURATION_S, "s"))]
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
            ..Overrides::default()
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
    /// The rig's tables, as its rig file describes them (`--rig`); None: the simulated plant's
    /// own description. The controllers are designed for them.
    pub tables: Option<Vec<TableDescription>>,
}

/// Read and prepare a scenario file.
pub fn load(path: &Path, overrides: &Overrides) -> anyhow::Result<LoadedScenario> {
    let text = read_text(path)?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    from_text(&text, &path.display().to_string(), &dir, overrides)
}

/// Prepare a scenario from TOML text; relative paths resolve against `dir`: the overrides are
/// written into the spec, the files it names are read (checked for memory), then the library
/// resolves it ([`ResolvedScenario::resolve`]).
pub fn from_text(
    text: &str,
    source: &str,
    dir: &Path,
    overrides: &Overrides,
) -> anyhow::Result<LoadedScenario> {
    let mut spec: ScenarioSpec = parse_toml(text).with_context(|| format!("{source}: invalid scenario"))?;
    if let Some(d) = overrides.duration_s {
        spec.duration_s = d;
    }
    if let Some(s) = overrides.seed {
        spec.seed = s;
    }
    spec.validate()
        .with_context(|| format!("{source}: invalid scenario"))?;
    let plant = plant_of(&spec, overrides.seed.is_some(), source)?;
    let params = match (&overrides.params, &spec.params) {
        _ if overrides.params_file.is_some() => overrides.params_file.clone().unwrap_or_default(),
        (Some(p), _) => load_params(p)?,
        (None, Some(rel)) => load_params(&dir.join(rel))?,
        (None, None) => ControllerParamsFile::default(),
    };
    let dt = plant.period;
    check_names(&spec, source)?;
    // The reference: per driven DOF a trajectory (position, velocity, acceleration), kept as
    // the reference's columns (`ReferenceSamples`); twice that for the signal generation's
    // working buffers. What a run records on top is checked by the command that runs it, with
    // its decimation (`record_every`).
    let driven = spec.references().len().max(1);
    let reference_bytes = (2 * driven * 3 * std::mem::size_of::<f64>()) as f64;
    crate::limits::check_memory(
        &format!(
            "{source}: a reference of {} s at {} s per period",
            spec.duration_s, dt
        ),
        spec.duration_s / dt * reference_bytes,
        "use a shorter duration_s (or --duration)",
    )?;
    let sources = load_sources(&spec, dir, dt, source)?;
    let table_drives = load_table_drives(&spec, dir, dt, source)?;
    let inputs = ScenarioInputs {
        params,
        sources,
        table_drives,
        tables: overrides.tables.clone(),
        seed_overridden: overrides.seed.is_some(),
    };
    let resolved = ResolvedScenario::resolve(spec, inputs)
        .map_err(|e| anyhow::Error::new(e).context(source.to_string()))?;
    for note in &resolved.notes {
        eprintln!("note: {note}");
    }
    Ok(LoadedScenario {
        resolved,
        source: source.to_string(),
    })
}

/// Read the per-table drive files of the scenario's `signal = "drive"` references with
/// `tables` (relative to `dir`), each checked for memory at controller period `dt`.
fn load_table_drives(
    spec: &ScenarioSpec,
    dir: &Path,
    dt: f64,
    source: &str,
) -> anyhow::Result<Vec<(Dof, Vec<SignalSource>)>> {
    let mut out = Vec::new();
    for (dof, signal) in spec.references() {
        let SignalSpec::Drive { tables, .. } = &signal else {
            continue;
        };
        if tables.is_empty() {
            continue;
        }
        let field = format!("{source}: reference.{}.tables", dof.name());
        let mut drives = Vec::with_capacity(tables.len());
        for file in tables {
            let path = dir.join(file);
            let text = read_text(&path).with_context(|| field.clone())?;
            let drive = parse_drive_csv(&text, &path.display().to_string()).with_context(|| field.clone())?;
            let seconds = (drive.len() - 1) as f64 * drive.dt;
            check_drive_memory(&path, seconds, seconds / dt + 1.0, dt)?;
            drives.push(SignalSource::Drive(drive));
        }
        out.push((dof, drives));
    }
    Ok(out)
}

/// A plant file: only a `[plant]` table, the same table a scenario holds.
#[derive(Debug, Default, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct PlantFile {
    #[serde(default)]
    plant: PlantParams,
}

/// The plant of a plant file or a scenario file, the one rule every command that takes either
/// (`plant-server`, `describe`, `tune-valves`) uses: a file whose only top-level key is `plant`
/// is a plant file (its `[plant]` table, over the defaults); any other file is read as a
/// scenario, every key checked, and its plant resolved as `run` resolves it
/// ([`ScenarioSpec::plant_params`]: `[plant]`, then the seed). `seed` overrides the seed either
/// way. No file: the paper's dual-table plant.
/// Refuse, for `command` (which plays one reference on every table: `tune-sync`, `iterate`), a
/// scenario that gives each table its own drive (`reference.<axis>.tables`), naming the field,
/// rather than play the common part alone without a word.
pub fn refuse_table_drives(scn: &LoadedScenario, command: &str) -> anyhow::Result<()> {
    let Some(axis) = scn
        .spec
        .references()
        .into_iter()
        .find(|(_, s)| matches!(s, SignalSpec::Drive { tables, .. } if !tables.is_empty()))
        .map(|(dof, _)| dof)
    else {
        return Ok(());
    };
    bail!(
        "{}: `reference.{}.tables` gives each table its own drive, and `{command}` plays one \
         reference on every table: play it with `run` or `control`, or give `{command}` a \
         scenario whose drive is its `file` alone",
        scn.source,
        axis.name()
    )
}

pub fn plant_source(path: Option<&Path>, seed: Option<u64>) -> anyhow::Result<PlantParams> {
    let Some(path) = path else {
        let mut p = PlantParams::default();
        if let Some(s) = seed {
            p.seed = s;
        }
        return Ok(p);
    };
    let source = path.display().to_string();
    let text = read_text(path)?;
    let table: toml::Table = parse_toml(&text).with_context(|| format!("{source}: invalid TOML"))?;
    if table.keys().all(|k| k == "plant") {
        let mut plant = parse_toml::<PlantFile>(&text)
            .with_context(|| format!("{source}: invalid plant file"))?
            .plant;
        if let Some(s) = seed {
            plant.seed = s;
        }
        plant
            .validate()
            .map_err(|e| anyhow::anyhow!("{source}: [plant]: {e}"))?;
        return Ok(plant);
    }
    let hint = "a plant file holds only a [plant] table; any other file is read as a scenario";
    let mut spec: ScenarioSpec =
        parse_toml(&text).with_context(|| format!("{source}: invalid scenario ({hint})"))?;
    if let Some(s) = seed {
        spec.seed = s;
    }
    spec.validate()
        .with_context(|| format!("{source}: invalid scenario ({hint})"))?;
    plant_of(&spec, seed.is_some(), &source)
}

/// The plant of a scenario ([`ScenarioSpec::plant_params`], the one place it is resolved),
/// errors prefixed with `source`.
pub fn plant_of(spec: &ScenarioSpec, seed_overridden: bool, source: &str) -> anyhow::Result<PlantParams> {
    spec.plant_params(seed_overridden)
        .map_err(|e| anyhow::anyhow!("{source}: {e}"))
}

/// Refuse `runs` recordings of `duration_s` on `plant` held at once above the memory limit
/// (the estimate is [`crate::limits::run_bytes`] per run; `what` names the request).
pub fn check_run_memory(
    what: &str,
    duration_s: f64,
    plant: &PlantParams,
    runs: usize,
    how: &str,
) -> anyhow::Result<()> {
    let samples = duration_s / plant.period;
    crate::limits::check_memory(
        what,
        runs.max(1) as f64 * crate::limits::run_bytes(samples, plant.period, plant.num_tables),
        how,
    )
}

/// A file-name-safe version of a variant name.
pub fn slug(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '-'
            }
        })
        .collect();
    s.trim_matches('-').to_string()
}

/// Read the files of the scenario's `signal = "record"` and `signal = "drive"` references
/// (paths relative to `dir`), each checked for memory at controller period `dt`.
pub fn load_sources(
    spec: &ScenarioSpec,
    dir: &Path,
    dt: f64,
    source: &str,
) -> anyhow::Result<Vec<(Dof, SignalSource)>> {
    let mut out = Vec::new();
    for (dof, signal) in spec.references() {
        let (SignalSpec::Record { file, .. } | SignalSpec::Drive { file, .. }) = &signal else {
            continue;
        };
        let path = dir.join(file);
        let field = format!("{source}: reference.{}.file", dof.name());
        let text = read_text(&path).with_context(|| field.clone())?;
        let name = path.display().to_string();
        let loaded = if let SignalSpec::Record { .. } = signal {
            let record = parse_record(&text, &name, None).with_context(|| field.clone())?;
            let samples = record_drive_samples(&record, &signal, dt).unwrap_or(f64::INFINITY);
            check_drive_memory(&path, record.duration(), samples, dt)?;
            SignalSource::Record(record)
        } else {
            let drive = parse_drive_csv(&text, &name).with_context(|| field.clone())?;
            let seconds = (drive.len() - 1) as f64 * drive.dt;
            check_drive_memory(&path, seconds, seconds / dt + 1.0, dt)?;
            SignalSource::Drive(drive)
        };
        out.push((dof, loaded));
    }
    Ok(out)
}

/// Refuse a drive of `samples` at `dt` from the file at `path` (`seconds` long as read) whose
/// making (about 16 vectors) would need more memory than the limit.
fn check_drive_memory(path: &Path, seconds: f64, samples: f64, dt: f64) -> anyhow::Result<()> {
    crate::limits::check_memory(
        &format!(
            "the drive of {} ({} s at {} s per period)",
            path.display(),
            shaketable::limits::num(seconds),
            shaketable::limits::num(dt)
        ),
        samples * 16.0 * 8.0,
        "use a shorter record",
    )
}

/// Refuse two variants whose CSV files would have the same name ([`slug`]).
fn check_names(spec: &ScenarioSpec, source: &str) -> anyhow::Result<()> {
    for (k, v) in spec.variants.iter().enumerate() {
        let file = slug(&v.name);
        if file.is_empty() {
            bail!(
                "{source}: variant[{k}].name `{}` has no letter or digit to name its CSV file",
                shaketable::limits::clip(&v.name)
            );
        }
        if let Some(j) = spec.variants[..k].iter().position(|w| slug(&w.name) == file) {
            bail!(
                "{source}: variant[{k}].name `{}` and variant[{j}].name `{}` would both write {file}.csv: rename one",
                shaketable::limits::clip(&v.name),
                shaketable::limits::clip(&spec.variants[j].name)
            );
        }
    }
    Ok(())
}

/// Read a controller parameter file.
pub fn load_params(path: &Path) -> anyhow::Result<ControllerParamsFile> {
    let text = read_text(path)?;
    parse_toml(&text).with_context(|| format!("{}: invalid parameter file", path.display()))
}

/// Parse TOML text into `T`, the error in a few words with its line and column (and never
/// more than a short excerpt of the text: [`shaketable::limits::toml_error_text`]).
pub fn parse_toml<T: serde::de::DeserializeOwned>(text: &str) -> anyhow::Result<T> {
    toml::from_str(text).map_err(|e| anyhow::anyhow!("{}", shaketable::limits::toml_error_text(text, &e)))
}

/// Write a controller parameter file.
pub fn save_params(path: &Path, params: &ControllerParamsFile) -> anyhow::Result<()> {
    let text = toml::to_string_pretty(params).context("cannot serialize the parameter file")?;
    crate::output::write_text(path, &text)
}

/// Write the `[sync]` gains of `params` into the parameter file at `path`: a new file is
/// written whole; in an existing one only the `[sync.smc]` / `[sync.asmc]` tables are
/// replaced, so its comments, its models and the rest of its layout stay as they were.
pub fn update_sync_gains(path: &Path, params: &ControllerParamsFile) -> anyhow::Result<()> {
    if !path.exists() {
        let text = toml::to_string(params).context("cannot serialize the parameter file")?;
        return crate::output::write_text(path, &text);
    }
    let text = read_text(path)?;
    let mut doc: toml_edit::DocumentMut = text
        .parse()
        .with_context(|| format!("{}: invalid parameter file", path.display()))?;
    let fresh: toml_edit::DocumentMut = toml::to_string(params)
        .context("cannot serialize the parameter file")?
        .parse()
        .context("cannot re-read the serialized parameter file")?;
    let Some(new_sync) = fresh.get("sync").and_then(|s| s.as_table()) else {
        return crate::output::write_text(path, &doc.to_string());
    };
    if !doc.contains_key("sync") {
        let mut table = toml_edit::Table::new();
        table.set_implicit(true);
        doc.insert("sync", toml_edit::Item::Table(table));
    }
    let sync = doc["sync"]
        .as_table_mut()
        .with_context(|| format!("{}: `sync` is not a table", path.display()))?;
    for (law, gains) in new_sync.iter() {
        let Some(new_gains) = gains.as_table() else {
            continue;
        };
        match sync.get_mut(law).and_then(|t| t.as_table_mut()) {
            // Keep the table's place and decoration (comments above it), replace its values.
            Some(old) => {
                old.clear();
                for (k, v) in new_gains.iter() {
                    old.insert(k, v.clone());
                }
            }
            None => {
                sync.insert(law, toml_edit::Item::Table(new_gains.clone()));
            }
        }
    }
    crate::output::write_text(path, &doc.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use shaketable::experiment::params_file::SyncGains;

    #[test]
    fn updating_the_sync_gains_keeps_the_files_comments_and_models() {
        let dir = std::env::temp_dir().join(format!("shaketable-params-edit-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("params.toml");
        let original = include_str!("../../../examples/tracking-params.toml");
        std::fs::write(&path, original).unwrap();
        let mut file: ControllerParamsFile = toml::from_str(original).unwrap();
        file.sync.asmc = Some(SyncGains {
            k: Some(0.5),
            beta: Some(0.25),
            eps: Some(0.125),
            tau: Some(0.75),
            ..SyncGains::default()
        });
        update_sync_gains(&path, &file).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        // Every comment line of the original is still there, the models too.
        for line in original.lines().filter(|l| l.trim_start().starts_with('#')) {
            assert!(text.contains(line), "lost: {line}");
        }
        let back: ControllerParamsFile = toml::from_str(&text).unwrap();
        assert_eq!(back.sync.asmc, file.sync.asmc);
        assert_eq!(back.sync.smc, file.sync.smc);
        assert_eq!(back.models, file.models);
        assert_eq!(back.observer, file.observer);
        // A new file is written whole.
        let fresh = dir.join("new.toml");
        update_sync_gains(&fresh, &file).unwrap();
        assert_eq!(load_params(&fresh).unwrap().sync.asmc, file.sync.asmc);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
