//! # shaketable-rt
//!
//! The real-time side of shaketable: a fixed-rate loop on absolute deadlines, the UDP I/O link
//! protocol between controller and table (or DAQ), and the hardware-in-the-loop plant server
//! that serves the simulated plant behind the same link.
//!
//! ```text
//!  FixedRateLoop (1 kHz, clock_nanosleep TIMER_ABSTIME)
//!     └─ tick: controller ─► NetworkPlant::step ══ UDP frames (protocol) ══► PlantServer<P> ─► P::step
//!              interlock ◄── link_flags(), tick.consecutive_overruns
//! ```
//!
//! A supervised real-time run against a plant server (what `shaketable control` does), with the
//! controller left as a closure:
//!
//! ```no_run
//! use std::ops::ControlFlow;
//! use shaketable::Plant;
//! use shaketable::control::interlock::{
//!     DofState, InterlockInput, InterlockParams, SafetySupervisor, SupervisorMode, TimingFlags,
//! };
//! use shaketable::io::{TableCommand, TableMeasurement};
//! use shaketable::types::DofVec;
//! use shaketable_rt::{FixedRateLoop, LoopConfig, NetworkPlant, NetworkPlantConfig, protocol::status};
//!
//! # fn controller(_: &[DofVec], _: &[TableMeasurement], _: &mut [TableCommand], _: &mut [DofState]) {}
//! # fn test_reference(_: f64, _: &mut [DofVec]) {}
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let mut net = NetworkPlant::connect("127.0.0.1:9000", NetworkPlantConfig::default())?;
//! let mut supervisor = SafetySupervisor::new(InterlockParams::paper_defaults(net.period()), 2.0, 2)?;
//! let mut lp = FixedRateLoop::new(LoopConfig { max_ticks: Some(60_000), ..Default::default() })?;
//! let (mut reference, mut dof) = ([DofVec::zeros(); 2], [DofState::default(); 2]);
//! let mut commands = [TableCommand::default(); 2];
//! let mut measurements = [TableMeasurement::default(); 2];
//! let report = lp.run(|tick| {
//!     let t = tick.time_s();
//!     test_reference(t, &mut reference);
//!     let mode = supervisor.reference(t, &mut reference).unwrap();
//!     controller(&reference, &measurements, &mut commands, &mut dof);
//!     if net.step(&commands, &mut measurements).is_err() {
//!         return ControlFlow::Break(());
//!     }
//!     let input = InterlockInput {
//!         time_s: t,
//!         measurements: &measurements,
//!         commands: &commands,
//!         dof: &dof,
//!         link: net.link_flags(),
//!         timing: TimingFlags { consecutive_overruns: tick.consecutive_overruns },
//!     };
//!     if supervisor.check(&input).unwrap().is_some() {
//!         net.set_command_status(status::TRIPPED);
//!     }
//!     if mode == SupervisorMode::AtRest { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
//! });
//! net.shutdown()?;
//! let timing = report.timing.with_link(&net.stats()); // the `timing` JSON object
//! # let _ = timing;
//! # Ok(())
//! # }
//! ```
//!
//! | module | what |
//! |---|---|
//! | [`fixed_rate`] | the loop, OS real-time settings, per-tick timing |
//! | [`timing`], [`histogram`] | jitter/compute histograms, JSON summary |
//! | [`protocol`] | frame layout, encoder, decoder with typed errors |
//! | [`bench_frames`] | the valve-bench frames' payloads (requests, chunked records, refusals) |
//! | [`link_stats`] | sequence window, loss/duplicate/reorder/late counters |
//! | [`server`] | `PlantServer<P>` |
//! | [`network_plant`] | `NetworkPlant`, a `shaketable::Plant` over the link |
//! | [`auth`] | the shared link key (HMAC-SHA256) and random session ids |
//! | [`fault`] | link fault injection by sequence number |
//! | [`plant_faults`] | plant faults (valve stuck, supply loss, LVDT dropout) from a given step |

pub mod auth;
pub mod bench_frames;
pub mod clock;
pub mod error;
pub mod fault;
pub mod fixed_rate;
pub mod histogram;
pub mod link_stats;
pub mod network_plant;
pub mod pacer;
pub mod plant_faults;
pub mod protocol;
pub mod server;
pub mod timing;

pub use auth::{KeyError, LinkKey};
pub use error::RtError;
pub use fault::{FaultAction, FaultPlan};
pub use fixed_rate::{FixedRateLoop, LoopConfig, LoopReport, Tick, apply_realtime_settings};
pub use link_stats::{Arrival, LinkStats, Rejection, SequenceWindow};
pub use network_plant::{Freshness, NetworkPlant, NetworkPlantConfig};
pub use pacer::FixedRatePacer;
pub use plant_faults::{FaultyPlant, PlantFault};
pub use server::{PlantServer, ServeSummary, ServerConfig, StopReason};
pub use timing::{TimingStats, TimingSummary};
