//! The resolved scenario: a scenario spec (overrides already written into it) and the files its
//! caller has read, turned in one place into everything a test plays — the plant, the
//! controller period and sample counts, the settle samples, the interlock limits, the reference
//! and each table's offsets from it, and one controller set-up per variant — resolved and
//! validated once. Every command and procedure takes it; none computes these again.
//!
//! The library reads no file: the caller reads the parameter file, the records and drives and a
//! rig's description and hands them in as [`ScenarioInputs`].

use std::sync::Arc;

use crate::control::base_design::TableDescription;
use crate::control::closed_loop::ClosedLoopSetup;
use crate::control::interlock::InterlockParams;
use crate::control::reference_samples::ReferenceSamples;
use crate::plant::PlantParams;
use crate::signals::record::Record;
use crate::signals::trajectory::Trajectory;
use crate::types::{Dof, DofVec, N_DOF};

use super::super::drive_check::{self, DriveLimitError, DriveLimits};
use super::super::params_file::{ControllerParamsFile, ObserverChoice};
use super::super::recording::decimation_for;
use super::super::reference::{ReferenceError, SignalSource, build_reference, signal_trajectory};
use super::variant::{VariantError, observer_choice, setup_for};
use super::{ScenarioError, ScenarioSpec, SignalSpec, VariantSpec};

/// What the caller has read for a scenario (the library does no file I/O).
#[derive(Debug, Clone, Default)]
pub struct ScenarioInputs {
    /// Tuned gains and identified models (the scenario's `params` file, a `--params` file, or
    /// empty).
    pub params: ControllerParamsFile,
    /// The files of the `signal = "record"` and `signal = "drive"` references, by DOF.
    pub sources: Vec<(Dof, SignalSource)>,
    /// The drives of a `signal = "drive"` reference with `tables`, by DOF: one drive
    /// ([`SignalSource::Drive`]) per file of `tables`, in its order.
    pub table_drives: Vec<(Dof, Vec<SignalSource>)>,
    /// The rig's tables as its description says (a rig file); None: the simulated plant's own
    /// description ([`crate::plant::describe_tables`]).
    pub tables: Option<Vec<TableDescription>>,
    /// A `--seed` flag was written into the spec's `seed` (it then wins over `[plant].seed`:
    /// [`ScenarioSpec::plant_params`]).
    pub seed_overridden: bool,
}

/// Errors resolving a scenario; the caller prefixes the file's name.
#[derive(Debug, thiserror::Error)]
pub enum ResolveError {
    /// A field of the spec ([`ScenarioSpec::validate`]).
    #[error("invalid scenario")]
    Invalid(#[source] ScenarioError),
    /// The `[plant]` table ([`ScenarioSpec::plant_params`]).
    #[error("{0}")]
    Plant(ScenarioError),
    /// The plant cannot describe its tables.
    #[error("invalid plant parameters: {0}")]
    Tables(String),
    /// The run is shorter than two controller periods.
    #[error("duration_s = {0} s is shorter than two controller periods")]
    TooShort(f64),
    /// The reference cannot be built (a signal, a record, a drive over a table limit).
    #[error("cannot build the reference")]
    Reference(#[source] ReferenceError),
    /// A `tables` list that does not name one file per table.
    #[error("reference.{dof}.tables: {files} drive files for {tables} tables (one per table)")]
    TableCount {
        dof: &'static str,
        files: usize,
        tables: usize,
    },
    /// A table's own drive cannot be brought to the controller period.
    #[error("reference.{dof}.tables")]
    TableDrive {
        dof: &'static str,
        #[source]
        source: ReferenceError,
    },
    /// A table's own drive over that table's limits.
    #[error("the drive of table {table}")]
    TableLimits {
        /// From 1.
        table: usize,
        #[source]
        source: DriveLimitError,
    },
}

/// One controller variant, resolved.
#[derive(Debug, Clone)]
pub struct ResolvedVariant {
    /// The variant as written.
    pub spec: VariantSpec,
    /// The disturbance observer it runs with (None: no DOB).
    pub observer: Option<ObserverChoice>,
    /// Its closed-loop set-up on the scenario's tables, or why it cannot be built (kept, not
    /// raised: a command that does not play this variant, e.g. `tune-sync` before any gain is
    /// tuned, still runs).
    pub setup: Result<ClosedLoopSetup, VariantError>,
}

impl ResolvedVariant {
    /// The variant's name.
    pub fn name(&self) -> &str {
        &self.spec.name
    }

    /// Its set-up, or the error that kept it from being built.
    pub fn setup(&self) -> Result<&ClosedLoopSetup, VariantError> {
        self.setup.as_ref().map_err(Clone::clone)
    }
}

/// A scenario ready to play: resolved and validated once ([`ResolvedScenario::resolve`]).
#[derive(Debug, Clone)]
pub struct ResolvedScenario {
    /// The spec as resolved (overrides written in before resolution).
    pub spec: ScenarioSpec,
    /// Plant parameters: defaults, then the scenario's `[plant]` table, then the seed.
    pub plant: PlantParams,
    /// Tuned gains and identified models.
    pub params: ControllerParamsFile,
    /// The tables the controllers are designed for (the rig's description).
    pub tables: Vec<TableDescription>,
    /// Controller period, s (the plant's period: one reference sample per period).
    pub period_s: f64,
    /// Samples of a run (`duration_s / period_s`, rounded; at least 2).
    pub samples: usize,
    /// Start-up samples left out of the metrics (`settle_s / period_s`, rounded).
    pub skip: usize,
    /// Interlock limits of the test: the paper's defaults with the `[interlock]` table's.
    pub interlock: InterlockParams,
    /// What the tables can play (the drives are checked against it).
    pub limits: DriveLimits,
    /// One reference sample per controller period, shared by every variant.
    pub reference: ReferenceSamples,
    /// What was done to fit a record to the table, for the user (one line each).
    pub notes: Vec<String>,
    /// DOFs with a reference.
    pub tracked: [bool; N_DOF],
    /// Records of `signal = "record"` references, by DOF index.
    pub records: Vec<(usize, Record)>,
    /// Each table's own drive as an offset from the common reference (a `signal = "drive"`
    /// reference with `tables`: an iterated drive); None: every table plays the reference.
    pub table_offsets: Option<Vec<Arc<[DofVec]>>>,
    /// Record every n-th sample (1: all): the smallest n that keeps the recordings of all
    /// variants within the recording budget ([`decimation_for`]); a caller may set it. The
    /// metrics always cover every sample.
    pub record_every: usize,
    /// The variants, in the scenario's order.
    pub variants: Vec<ResolvedVariant>,
}

impl ResolvedScenario {
    /// Resolve `spec` (its overrides already applied) with the files the caller read: the one
    /// place the period, the sample counts, the settle samples, the interlock limits, the
    /// reference, the table offsets and the variants' set-ups are computed.
    pub fn resolve(spec: ScenarioSpec, inputs: ScenarioInputs) -> Result<Self, ResolveError> {
        spec.validate().map_err(ResolveError::Invalid)?;
        let plant = spec
            .plant_params(inputs.seed_overridden)
            .map_err(ResolveError::Plant)?;
        let period_s = plant.period;
        // Bounded by the scenario's checks (duration_s <= 1e5 s, period >= 1e-5 s).
        let samples = crate::limits::sample_count(spec.duration_s, period_s).unwrap_or(0);
        if samples < 2 {
            return Err(ResolveError::TooShort(spec.duration_s));
        }
        let skip = crate::limits::periods_in(spec.settle_s, period_s);
        let interlock = spec.interlock.params(period_s);
        let limits = DriveLimits::new(&plant, &interlock);
        let built = build_reference(&spec, samples, period_s, &inputs.sources, &limits)
            .map_err(ResolveError::Reference)?;
        let mut tracked = [false; N_DOF];
        for (dof, _) in spec.references() {
            tracked[dof.index()] = true;
        }
        let records = inputs
            .sources
            .iter()
            .filter_map(|(dof, s)| match s {
                SignalSource::Record(r) => Some((dof.index(), r.clone())),
                SignalSource::Drive(_) => None,
            })
            .collect();
        let table_offsets = table_offsets(
            &spec,
            &inputs.table_drives,
            period_s,
            samples,
            plant.num_tables,
            &limits,
            &built.reference,
        )?;
        let tables = match inputs.tables {
            Some(t) => t,
            None => crate::plant::describe_tables(&plant).map_err(|e| ResolveError::Tables(e.to_string()))?,
        };
        let params = inputs.params;
        let variants = spec
            .variants
            .iter()
            .map(|v| ResolvedVariant {
                spec: v.clone(),
                observer: observer_choice(v, &params),
                setup: setup_for(v, &params, &tables, tracked),
            })
            .collect();
        let record_every = decimation_for(built.reference.len(), plant.num_tables, spec.variants.len());
        Ok(Self {
            plant,
            params,
            tables,
            period_s,
            samples,
            skip,
            interlock,
            limits,
            reference: built.reference,
            notes: built.notes,
            tracked,
            records,
            table_offsets,
            record_every,
            variants,
            spec,
        })
    }

    /// The variant named `name`.
    pub fn variant(&self, name: &str) -> Option<&ResolvedVariant> {
        self.variants.iter().find(|v| v.spec.name == name)
    }
}

/// The per-table drives of the scenario's `signal = "drive"` references with `tables` (read by
/// the caller, `table_drives`), each checked against the table's `limits`, as offsets from the
/// common `reference`: `o_i(k) = d_i(k) - r(k)` on those axes, 0 elsewhere.
fn table_offsets(
    spec: &ScenarioSpec,
    table_drives: &[(Dof, Vec<SignalSource>)],
    period_s: f64,
    samples: usize,
    num_tables: usize,
    limits: &DriveLimits,
    reference: &ReferenceSamples,
) -> Result<Option<Vec<Arc<[DofVec]>>>, ResolveError> {
    let per_table: Vec<(Dof, Vec<String>, super::Resample)> = spec
        .references()
        .into_iter()
        .filter_map(|(dof, s)| match s {
            SignalSpec::Drive { tables, resample, .. } if !tables.is_empty() => Some((dof, tables, resample)),
            _ => None,
        })
        .collect();
    if per_table.is_empty() {
        return Ok(None);
    }
    let mut offsets = vec![vec![DofVec::zeros(); samples]; num_tables];
    let mut trajectories: Vec<Vec<(usize, Trajectory)>> = vec![Vec::new(); num_tables];
    for (dof, files, how) in per_table {
        if files.len() != num_tables {
            return Err(ResolveError::TableCount {
                dof: dof.name(),
                files: files.len(),
                tables: num_tables,
            });
        }
        let drives = table_drives
            .iter()
            .find(|(d, _)| *d == dof)
            .map_or(&[][..], |(_, drives)| &drives[..]);
        for (t, file) in files.iter().enumerate() {
            let one = SignalSpec::Drive {
                file: file.clone(),
                resample: how,
                tables: Vec::new(),
            };
            let tr = signal_trajectory(dof, &one, samples, period_s, spec.seed, drives.get(t)).map_err(
                |source| ResolveError::TableDrive {
                    dof: dof.name(),
                    source,
                },
            )?;
            let j = dof.index();
            let common = reference.pos_column(j);
            for (k, (o, d)) in offsets[t].iter_mut().zip(&tr.pos).enumerate() {
                o[j] = d - common.map_or(0.0, |c| c[k]);
            }
            trajectories[t].push((j, tr));
        }
    }
    for (t, axes) in trajectories.iter().enumerate() {
        let axes: Vec<(usize, &Trajectory)> = axes.iter().map(|(j, tr)| (*j, tr)).collect();
        drive_check::check(&axes, limits)
            .map_err(|source| ResolveError::TableLimits { table: t + 1, source })?;
    }
    Ok(Some(offsets.into_iter().map(Into::into).collect()))
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = r#"
name = "t"
duration_s = 2.0
settle_s = 0.25
[reference.z]
signal = "sine"
amplitude = 1.0
freq_hz = 5.0
[interlock]
sync_error_mm = 1.5
[[variant]]
name = "none"
[[variant]]
name = "ASMC"
sync = { law = "asmc" }
"#;

    #[test]
    fn resolution_computes_the_counts_and_limits_once_and_keeps_a_variants_error() {
        let spec = ScenarioSpec::from_toml(TEXT).unwrap();
        let scn = ResolvedScenario::resolve(spec, ScenarioInputs::default()).unwrap();
        assert_eq!(scn.period_s, 1e-3);
        assert_eq!((scn.samples, scn.skip), (2000, 250));
        assert_eq!(scn.reference.len(), 2000);
        assert_eq!(scn.interlock.sync_error[2], 1.5e-3);
        assert_eq!(scn.tracked, [false, false, true, false, false, false]);
        assert_eq!(scn.tables.len(), scn.plant.num_tables);
        // The variant without tuned gains is kept with its error, naming tune-sync; the other
        // one is ready.
        assert!(scn.variant("none").unwrap().setup().is_ok());
        let e = scn.variant("ASMC").unwrap().setup().unwrap_err().to_string();
        assert!(e.contains("tune-sync"), "{e}");
    }

    #[test]
    fn overrides_are_written_into_the_spec_before_resolution() {
        let mut spec = ScenarioSpec::from_toml(TEXT).unwrap();
        spec.duration_s = 1.5;
        spec.variants[1].sync.k = Some(0.1);
        spec.variants[1].sync.beta = Some(0.01);
        spec.variants[1].sync.eps = Some(0.2);
        spec.variants[1].sync.tau = Some(0.5);
        let scn = ResolvedScenario::resolve(spec, ScenarioInputs::default()).unwrap();
        assert_eq!(scn.samples, 1500);
        let sync = scn.variant("ASMC").unwrap().setup().unwrap().sync.unwrap();
        assert_eq!(sync.k, DofVec::repeat(0.1));
        // Too short for two periods: refused.
        let mut spec = ScenarioSpec::from_toml(&TEXT.replace("settle_s = 0.25", "")).unwrap();
        spec.duration_s = 1e-3;
        let e = ResolvedScenario::resolve(spec, ScenarioInputs::default()).unwrap_err();
        assert!(e.to_string().contains("two controller periods"), "{e}");
    }

    #[test]
    fn a_bad_sync_gain_is_refused_as_it_is_read_naming_its_key() {
        for (bad, key) in [
            ("k = -1.0", "k"),
            ("tau = 1.5", "tau"),
            ("lambda = 0.0", "lambda"),
        ] {
            let text = TEXT.replace("law = \"asmc\"", &format!("law = \"asmc\", {bad}"));
            let e = crate::limits::toml_error_text(&text, &ScenarioSpec::from_toml(&text).unwrap_err());
            assert!(e.contains(key) && e.contains("must be"), "{bad}: {e}");
        }
    }
}
