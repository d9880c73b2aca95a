//! Where a procedure (`run`, `commission`, `tune-sync`) plays its tests
//! (`shaketable::experiment::rig`): `--plant HOST:PORT [--lockstep]` for a plant over the I/O
//! link; offline, `--sequential` for one simulated plant played as a rig (the default of the
//! procedures that tune or identify, so that they give offline what they give on the rig) or
//! `--identical-rigs` for a fresh simulated rig per test (the default of `run`).

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

use anyhow::Context;
use shaketable::Plant;
use shaketable::control::base_design::TableDescription;
use shaketable::experiment::rig::{RigSupervision, SequentialRig, SimulatedRig, TestRig, Unpaced};
use shaketable::plant::{MultiTablePlant, PlantParams, describe_tables};
use shaketable_rt::{FixedRateLoop, LoopConfig, NetworkPlant, NetworkPlantConfig};

use crate::output::read_text;

/// Ramp-down after an interlock trip on a rig, s (as `control`'s default).
pub const RIG_RAMP_S: f64 = 2.0;
/// Reply timeout of the link in real time, µs: inside one 1 ms tick.
pub const REALTIME_REPLY_TIMEOUT_US: u64 = 800;
/// Reply timeout of the link in lockstep, µs: a simulated plant server answers well within it.
pub const LOCKSTEP_REPLY_TIMEOUT_US: u64 = 1_000_000;

/// The rig options of a procedure.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct RigArgs {
    /// Play the tests on the plant at HOST:PORT over the I/O link (`shaketable plant-server` or
    /// a rig's DAQ speaking the protocol) instead of the simulation: one after the other, never
    /// reset, the tables brought to rest between tests, every test under the interlock.
    #[arg(long, value_name = "HOST:PORT")]
    pub plant: Option<String>,
    /// With --plant: no deadlines, each period starts as soon as the plant answered (a simulated
    /// plant-server: tests, CI). Real time (1 kHz) otherwise.
    #[arg(long, requires = "plant")]
    pub lockstep: bool,
    /// Offline, as on a rig: the tests one after the other on one simulated plant, never reset,
    /// brought to rest between tests, under the interlock (gives what `--plant` against a
    /// simulated plant-server gives, bit for bit). The default of `commission` and `tune-sync`.
    #[arg(long, conflicts_with_all = ["plant", "identical_rigs"])]
    pub sequential: bool,
    /// Offline: each test on its own identical simulated rig, fresh and at rest, independent
    /// tests at once (`--jobs`). Faster; differs from a rig by each test's start-up. The
    /// default of `run` (every variant from the same start).
    #[arg(long, conflicts_with = "plant")]
    pub identical_rigs: bool,
    /// With --plant: the rig's tables (TOML, as `shaketable describe` writes it), read by the
    /// gain design. Default: the scenario's simulated plant's own description.
    #[arg(long, value_name = "FILE", requires = "plant")]
    pub rig: Option<PathBuf>,
    /// With --plant: the link's shared key (as `control` and `plant-server` take it).
    #[command(flatten)]
    pub link: crate::link_args::LinkArgs,
}

/// A rig file: one `[[table]]` per table.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigFile {
    /// What the lab knows of each table.
    pub table: Vec<TableDescription>,
}

/// Read and check a rig file.
pub fn read_rig_file(path: &Path) -> anyhow::Result<Vec<TableDescription>> {
    let file: RigFile = crate::scenario_io::parse_toml(&read_text(path)?)
        .with_context(|| format!("{}: invalid rig file", path.display()))?;
    if file.table.is_empty() {
        anyhow::bail!("{}: the rig file describes no [[table]]", path.display());
    }
    for (t, d) in file.table.iter().enumerate() {
        d.validate()
            .with_context(|| format!("{}: [[table]] {}", path.display(), t + 1))?;
    }
    Ok(file.table)
}

impl RigArgs {
    /// The tables' description for the gain design: the rig file, else the simulated plant's.
    pub fn tables(&self, plant: &PlantParams) -> anyhow::Result<Vec<TableDescription>> {
        match &self.rig {
            Some(path) => read_rig_file(path),
            None => describe_tables(plant).context("invalid plant parameters"),
        }
    }

    /// The tables of the rig file (`--rig`), None without one: what a scenario's controllers
    /// are designed for ([`crate::scenario_io::Overrides::tables`]).
    pub fn rig_file_tables(&self) -> anyhow::Result<Option<Vec<TableDescription>>> {
        self.rig.as_deref().map(read_rig_file).transpose()
    }

    /// True when the tests run one after the other on one plant; `sequential_by_default` is the
    /// command's choice when no flag says.
    pub fn is_sequential(&self, sequential_by_default: bool) -> bool {
        self.plant.is_some() || self.sequential || (sequential_by_default && !self.identical_rigs)
    }

    /// The rig: over the link, one simulated plant played as a rig (`sequential_by_default`
    /// when neither --sequential nor --identical-rigs is given), or identical simulated rigs
    /// (supervised when `supervise_simulation`). A rig is always supervised, with the
    /// scenario's interlock limits `interlock`.
    pub fn open(
        &self,
        plant: &PlantParams,
        interlock: shaketable::control::interlock::InterlockParams,
        supervise_simulation: bool,
        sequential_by_default: bool,
    ) -> anyhow::Result<Arc<dyn TestRig + Send>> {
        let supervision = RigSupervision {
            interlock,
            ramp_s: RIG_RAMP_S,
        };
        // SIGINT/SIGTERM: the running tests trip `operator_stop` and ramp down, no test starts
        // after; a second signal ends the process at once.
        crate::stop_signal::install()?;
        let stop = crate::stop_signal::requested;
        let key = self.link.key()?;
        if key.is_some() && self.plant.is_none() {
            anyhow::bail!("--link-key-file / --link-key-env: a link key is for --plant HOST:PORT");
        }
        if let Some(addr) = &self.plant {
            let tables = self.tables(plant)?;
            let timeout = if self.lockstep {
                LOCKSTEP_REPLY_TIMEOUT_US
            } else {
                REALTIME_REPLY_TIMEOUT_US
            };
            let net = NetworkPlant::connect(
                addr.as_str(),
                NetworkPlantConfig {
                    num_tables: tables.len(),
                    reply_timeout: Duration::from_micros(timeout),
                    want_truth: true,
                    key,
                    ..NetworkPlantConfig::default()
                },
            )
            .with_context(|| {
                format!(
                    "cannot reach the plant at {addr} (with a keyed server: the same link key at both ends)"
                )
            })?;
            let dt = tables[0].period_s;
            if (net.period() - dt).abs() > 1e-12 * dt {
                anyhow::bail!(
                    "the plant at {addr} runs at {} s per step but its description says {dt} s",
                    net.period()
                );
            }
            let pacer = FixedRateLoop::new(LoopConfig {
                rate_hz: 1.0 / dt,
                lockstep: self.lockstep,
                ..LoopConfig::default()
            })
            .context("loop configuration")?;
            let rig = SequentialRig::new(net, pacer, tables, supervision)
                .with_context(|| format!("the plant at {addr}"))?
                .with_stop(stop);
            return Ok(Arc::new(rig));
        }
        if self.is_sequential(sequential_by_default) {
            let sim = MultiTablePlant::try_new(plant.clone()).context("invalid plant parameters")?;
            let tables = describe_tables(plant).context("invalid plant parameters")?;
            let rig = SequentialRig::new(sim, Unpaced, tables, supervision)?.with_stop(stop);
            return Ok(Arc::new(rig));
        }
        let rig = SimulatedRig::new(plant.clone())
            .context("invalid plant parameters")?
            .with_stop(stop);
        Ok(Arc::new(if supervise_simulation {
            rig.supervised(supervision)
        } else {
            rig
        }))
    }

    /// Where the tests ran, for the reports.
    pub fn describe(&self, sequential_by_default: bool) -> String {
        match (&self.plant, self.lockstep) {
            (Some(addr), true) => format!("the plant at {addr} (lockstep)"),
            (Some(addr), false) => format!("the plant at {addr} (real time)"),
            (None, _) if self.is_sequential(sequential_by_default) => {
                "one simulated plant, tests in sequence".into()
            }
            (None, _) => "the simulated plant (identical rigs)".into(),
        }
    }
}
