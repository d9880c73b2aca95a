//! `shaketable control`: the full controller of one scenario variant in real time (fixed-rate
//! loop, default 1 kHz) against a plant over the UDP I/O link, with the safety interlock in the
//! loop; every channel recorded, metrics as `run` prints them plus a `timing` object.
//!
//! The controller, its supervision and its recording are exactly those of the offline
//! supervised run: the library's one play loop (`experiment::play::play`, the loop of every
//! test, `run --plant` included) on the network plant, paced by the fixed-rate loop
//! (`FixedRateLoop` as the pacer, whose timing report this prints); only the plant is remote.
//! The plant server steps once per command frame, so with the same scenario and seed the
//! numbers equal the offline run's unless frames are lost.
//!
//! Stopping: SIGINT/SIGTERM trips the interlock with `operator_stop` (the same synchronized
//! ramp-down as any trip), then Shutdown is sent and the full report written (exit 3); a second
//! signal exits at once. A plant server that dies mid-run trips `link_loss` after the
//! interlock's stale-tick count; the ramp is commanded (to nobody, but recorded) and the report
//! written with the metrics up to the loss (exit 3).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use serde::Serialize;
use shaketable::Plant;
use shaketable::experiment::play::{PlayObserver, Start, Ticked, play};
use shaketable::experiment::procedure::{VariantRun, delay_compensated, samples_until, scenario_test};
use shaketable::experiment::rig::controller_of;
use shaketable::experiment::supervised::{PoseSource, Supervised, SupervisedSetup, TickStatus};
use shaketable::plant::MultiTablePlant;
use shaketable_rt::protocol::status;
use shaketable_rt::{
    FixedRateLoop, Freshness, LinkStats, LoopConfig, NetworkPlant, NetworkPlantConfig, TimingSummary,
};

use crate::link_args::LinkArgs;
use crate::output::{Format, VariantsTripped, ensure_writable_dir, print_json};
use crate::report;
use crate::report::json::{RunReport, TripJson, report_of};
use crate::scenario_io::{LoadedScenario, OverrideFlags, load};

/// Arguments of `shaketable control`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario file (TOML): reference and controller variants (as for `run`).
    pub scenario: PathBuf,
    /// Address of the plant server (`shaketable plant-server`) or DAQ speaking the protocol.
    #[arg(long)]
    pub plant: String,
    #[command(flatten)]
    pub link: LinkArgs,
    /// Output directory for the CSV of every channel and `report.md` (default: `out/<scenario>-hil`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub overrides: OverrideFlags,
    /// Variant to run (default: the first of the scenario).
    #[arg(long)]
    pub variant: Option<String>,
    /// Loop rate, Hz, 1 to 100000 (1 kHz default; the plant still steps one of its periods per
    /// command).
    #[arg(long, default_value_t = 1000.0, value_parser = crate::limits::float_in(1.0, 100_000.0, "Hz"))]
    pub rate: f64,
    /// SCHED_FIFO priority of the loop thread, 1 to 99 (needs CAP_SYS_NICE; refused = warning).
    #[arg(long, value_parser = clap::value_parser!(i32).range(1..=99))]
    pub rt_priority: Option<i32>,
    /// Pin the loop thread to this CPU (0 to 4095).
    #[arg(long, value_parser = crate::limits::int_in(0, 4095))]
    pub cpu: Option<usize>,
    /// Lock the process memory (mlockall).
    #[arg(long)]
    pub lock_memory: bool,
    /// Ramp-down duration after an interlock trip, s (above 0, at most 60).
    #[arg(long, default_value_t = 2.0, value_parser = crate::limits::positive_up_to(60.0, "s"))]
    pub ramp: f64,
    /// How long each step waits for its measurement, µs, 1 to 10000000 (then the last one is
    /// held, stale). Default 800 µs in real time, 1 s with --lockstep.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=10_000_000))]
    pub reply_timeout_us: Option<u64>,
    /// Lockstep: no deadlines, each period starts as soon as the plant answered the previous
    /// one (as fast as a simulated `plant-server` runs: tests, CI). Real time otherwise. With
    /// the same scenario and seed the metrics equal the real-time and offline runs'.
    #[arg(long)]
    pub lockstep: bool,
    /// Disable the timing trips (late frames, overruns) and let the link-loss trip wait for
    /// 1000 consecutive stale measurements (1 s at 1 kHz) instead of the interlock's 5: for
    /// timing measurements on a loaded host. A plant that stops answering still trips
    /// `link_loss` (ramp-down commanded, full report, exit 3); every other interlock stays on.
    #[arg(long)]
    pub no_timing_trips: bool,
    /// Do not write the CSV file.
    #[arg(long)]
    pub no_csv: bool,
    /// Output format of the metrics on stdout: text or json (md and csv are refused).
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

/// Consecutive stale measurements after which `--no-timing-trips` trips `link_loss`: the network
/// plant's own give-up count (`NetworkPlantConfig::default().fail_after_consecutive_stale`), 1 s
/// without an answer at 1 kHz.
const LOST_LINK_STALE_STEPS: u32 = 1_000;

/// Default reply timeout in real time, µs: inside one 1 ms tick.
const REALTIME_REPLY_TIMEOUT_US: u64 = 800;
/// Default reply timeout in lockstep, µs: a simulated plant server answers well within it.
const LOCKSTEP_REPLY_TIMEOUT_US: u64 = 1_000_000;

/// The JSON document of `control --format json`: `run`'s document plus `timing`, the trip and
/// the link counters (a contract: add keys, rename none).
#[derive(Debug, Serialize)]
pub struct ControlReport {
    #[serde(flatten)]
    pub run: RunReport,
    /// Loop timing and frames lost.
    pub timing: TimingSummary,
    /// The interlock trip, if any (cause, table, channel, value, limit, time_s, ...).
    pub trip: Option<TripJson>,
    /// Where the scored pose came from (`truth` from a simulated plant server, else `measured`).
    pub pose_source: PoseSource,
    /// Client-side link counters.
    pub link: LinkStats,
    /// Real-time settings the OS refused.
    pub warnings: Vec<String>,
    /// Controller periods of the test run.
    pub ticks: usize,
    /// Controller periods of the hold before the test, in which the base loops took their
    /// feedback zero (the plant server stepped `zero_hold_ticks + ticks + 1` times: the first
    /// step is the at-rest start).
    pub zero_hold_ticks: usize,
    /// After a trip, whether the ramp-down reached the plant (null without a trip).
    pub ramp_link: Option<RampLink>,
}

/// The ramp-down's commands after a trip and the plant's answers to them.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct RampLink {
    /// Controller periods after the trip tick: ramp commands sent.
    pub ticks_commanded: usize,
    /// Those answered by a fresh measurement: 0 when the plant never received the ramp (a dead
    /// server or link), all of them on a healthy link.
    pub ticks_answered: usize,
}

/// What `control` adds to the play loop: the operator's stop on SIGINT/SIGTERM, the ramp-down's
/// link counters, and the `TRIPPED` status bit on every command after a trip.
#[derive(Debug, Default)]
struct ControlObserver {
    ramp_link: RampLink,
}

impl PlayObserver<NetworkPlant> for ControlObserver {
    fn stop_requested(&mut self) -> bool {
        crate::stop_signal::requested()
    }

    fn ticked(&mut self, net: &mut NetworkPlant, tick: &Ticked) {
        if tick.was_tripped {
            self.ramp_link.ticks_commanded += 1;
            if net.freshness() == Freshness::Fresh {
                self.ramp_link.ticks_answered += 1;
            }
        }
        if tick.status == TickStatus::Continue && tick.tripped {
            net.set_command_status(status::TRIPPED);
        }
    }
}

fn pick_variant(scn: &LoadedScenario, name: Option<&str>) -> anyhow::Result<usize> {
    match name {
        None => Ok(0),
        Some(n) => scn.spec.variants.iter().position(|v| v.name == n).ok_or_else(|| {
            let names: Vec<&str> = scn.spec.variants.iter().map(|v| v.name.as_str()).collect();
            anyhow::anyhow!(
                "{}: no variant named `{n}` (have: {})",
                scn.source,
                names.join(", ")
            )
        }),
    }
}

/// Run `shaketable control`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if !matches!(args.format, Format::Text | Format::Json) {
        bail!("--format: control prints text or json (the CSV file is written to --out)");
    }
    let mut scn = load(&args.scenario, &args.overrides.overrides())?;
    args.overrides.apply_recording(&mut scn);
    let v = pick_variant(&scn, args.variant.as_deref())?;
    let spec = &scn.spec.variants[v];
    let setup = scn.variants[v].setup()?;
    // The same test `run` plays: each table's own drive included.
    let controller =
        controller_of(&scenario_test(&scn, setup)).with_context(|| format!("variant `{}`", spec.name))?;
    let dt = scn.plant.period;
    let dof = MultiTablePlant::try_new(scn.plant.clone())
        .context("invalid plant parameters")?
        .dof_matrices()
        .clone();
    let mut interlock = scn.interlock;
    if args.no_timing_trips {
        // Stale ticks, late frames and overruns of a loaded host do not trip; a link silent for
        // LOST_LINK_STALE_STEPS ticks is a lost plant, not a timing glitch, and trips.
        interlock.max_consecutive_stale = LOST_LINK_STALE_STEPS;
        interlock.max_late_frames = u64::MAX;
        interlock.max_consecutive_overruns = u32::MAX;
    }
    let supervised_setup = SupervisedSetup {
        interlock,
        ramp_s: args.ramp,
        samples: None,
        skip: scn.skip,
        dof,
        record_every: scn.record_every,
    };
    let mut sup = Supervised::new(controller, supervised_setup, dt).context("interlock parameters")?;
    // From here on SIGINT/SIGTERM is an operator's stop, not an abrupt end.
    crate::stop_signal::install()?;
    // A dead link is the interlock's to handle (after its stale count, 5 or, with
    // --no-timing-trips, LOST_LINK_STALE_STEPS): the network plant holds the last measurement
    // and the ramp runs to its end (bounded by the ramp duration). Only with the link-loss trip
    // switched off in the scenario's limits (0) does the plant give up on its own.
    let link_trip_on = interlock.max_consecutive_stale > 0;
    let mut net = args.link.open(
        args.plant.as_str(),
        NetworkPlantConfig {
            num_tables: scn.plant.num_tables,
            reply_timeout: Duration::from_micros(args.reply_timeout_us.unwrap_or(if args.lockstep {
                LOCKSTEP_REPLY_TIMEOUT_US
            } else {
                REALTIME_REPLY_TIMEOUT_US
            })),
            want_truth: true,
            fail_after_consecutive_stale: if link_trip_on {
                None
            } else {
                NetworkPlantConfig::default().fail_after_consecutive_stale
            },
            ..NetworkPlantConfig::default()
        },
    )?;
    if (net.period() - dt).abs() > 1e-12 * dt {
        bail!(
            "the plant at {} runs at {} s per step but the scenario's controller period is {} s",
            args.plant,
            net.period(),
            dt
        );
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new("out").join(format!("{}-hil", scn.spec.name)));
    ensure_writable_dir(&out)?;
    let mut lp = FixedRateLoop::new(LoopConfig {
        rate_hz: args.rate,
        realtime_priority: args.rt_priority,
        cpu: args.cpu,
        lock_memory: args.lock_memory,
        max_ticks: None,
        lockstep: args.lockstep,
    })
    .context("loop configuration")?;
    let mut observer = ControlObserver::default();
    let start = Instant::now();
    let played = play(&mut sup, &mut net, &mut lp, Start::AtRest, &mut observer);
    let _ = net.shutdown();
    let wall = start.elapsed().as_secs_f64();
    let csv = out.join(format!("{}.csv", report::slug(&spec.name)));
    if let Err(e) = played {
        // Flush what was recorded up to the failure before reporting it.
        if !sup.recording().is_empty() {
            report::write_recording_csv(&csv, sup.recording())?;
            eprintln!(
                "wrote {} ({} samples up to the failure)",
                csv.display(),
                sup.recording().len()
            );
        }
        return Err(e).with_context(|| format!("variant `{}` over {}", spec.name, args.plant));
    }
    let loop_report = lp.report();
    let link = net.stats();
    let timing = loop_report.timing.with_link(&link);
    let ticks = sup.ticks();
    let zero_hold_ticks = sup.zero_hold_ticks();
    let pose_source = sup.pose_source();
    let sync_predicted_max = sup.sync_predicted_max();
    let (recording, metrics, trip) = sup.finish();
    if !args.no_csv {
        report::write_recording_csv(&csv, &recording)?;
    }
    let until = samples_until(&scn, trip.as_ref());
    let delay_compensated = delay_compensated(&scn, setup, &recording, until);
    let runs = [VariantRun {
        delay_compensated,
        name: spec.name.clone(),
        recording,
        metrics,
        wall_time_s: wall,
        trip,
        sync_predicted_max,
    }];
    let doc = ControlReport {
        run: report_of(&scn, &runs, &[], wall),
        timing,
        trip: trip.map(TripJson::from),
        pose_source,
        link,
        warnings: loop_report.warnings,
        ticks,
        zero_hold_ticks,
        ramp_link: trip.is_some().then_some(observer.ramp_link),
    };
    report::write_run_report(&out, &scn, &runs, &doc.run)?;
    match args.format {
        Format::Json => print_json(&doc)?,
        _ => {
            print!("{}", report::metrics_text(&doc.run));
            let t = &doc.timing;
            println!(
                "timing: {} ticks at {} Hz, jitter p50 {:.0} us p99 {:.0} us max {:.0} us, {} overruns, tick median {:.1} us p99 {:.1} us, {} frames lost",
                t.ticks,
                args.rate,
                t.jitter_p50_us,
                t.jitter_p99_us,
                t.jitter_max_us,
                t.overruns,
                t.tick_compute_median_us,
                t.tick_compute_p99_us,
                t.frames_lost
            );
            match &doc.trip {
                Some(t) => println!("interlock TRIPPED: {} ({})", t.report.trip, t.channel_name),
                None => println!("interlock: no trip"),
            }
            if let Some(r) = &doc.ramp_link {
                let reached = if r.ticks_answered == 0 {
                    ": the plant did not answer, the ramp did not reach it"
                } else {
                    ""
                };
                println!(
                    "ramp-down: {} ticks commanded, {} answered by the plant{reached}",
                    r.ticks_commanded, r.ticks_answered
                );
            }
            for w in &doc.warnings {
                println!("warning: {w}");
            }
            println!("wrote {}", out.display());
        }
    }
    VariantsTripped::check([(spec.name.as_str(), doc.trip.is_some())])
}
