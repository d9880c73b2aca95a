//! # shaketable-rt
//!
//! The real-time side of shaketable: a fixed-rate loop on absolute deadlines, the UDP I/O link
//! protocol between controller and table (or DAQ), and the hardware-in-the-loop plant server
//! that serves the simulated plant behind the same link.
//!
//! ```text
//!  experiment::play (the library's one loop), paced by FixedRateLoop (1 kHz, clock_nanosleep
//!  TIMER_ABSTIME)
//!     └─ Supervised::tick: controller ─► NetworkPlant::step ══ UDP frames (protocol) ══► PlantServer<P> ─► P::step
//!                          interlock ◄── link_flags(), tick's consecutive overruns (TimingFlags)
//! ```
//!
//! A supervised real-time run against a plant server (what `shaketable control` does): the
//! controller of a scenario variant, the interlock and the recording are the library's; this
//! crate gives the plant over the link and the pace.
//!
//! ```no_run
//! use shaketable::Plant;
//! use shaketable::control::closed_loop::{ClosedLoop, ClosedLoopSetup};
//! use shaketable::control::reference_samples::ReferenceSamples;
//! use shaketable::experiment::play::{Start, play};
//! use shaketable::experiment::supervised::{Supervised, SupervisedSetup};
//! use shaketable::kinematics::DofMatrices;
//! use shaketable_rt::{FixedRateLoop, LoopConfig, NetworkPlant, NetworkPlantConfig};
//!
//! # fn variant() -> (ClosedLoopSetup, ReferenceSamples, DofMatrices) { unimplemented!() }
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let (controller_setup, reference, dof) = variant(); // e.g. a scenario variant's set-up
//! let mut net = NetworkPlant::connect("127.0.0.1:9000", NetworkPlantConfig::default())?;
//! let controller = ClosedLoop::try_new(&controller_setup, reference)?;
//! let setup = SupervisedSetup::paper_defaults(net.period(), dof);
//! let mut run = Supervised::new(controller, setup, net.period())?;
//! let mut lp = FixedRateLoop::new(LoopConfig::default())?;
//! let played = play(&mut run, &mut net, &mut lp, Start::AtRest, &mut ());
//! net.shutdown()?;
//! played?;
//! let timing = lp.report().timing.with_link(&net.stats()); // the `timing` JSON object
//! let (recording, metrics, trip) = run.finish();
//! # let _ = (timing, recording, metrics, trip);
//! # Ok(())
//! # }
//! ```
//!
//! | module | what |
//! |---|---|
//! | [`fixed_rate`] | the loop, OS real-time settings, per-tick timing |
//! | [`pacer`] | the loop as the pace of the library's play loop (`shaketable::io::Pacer`) |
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
pub use plant_faults::{FaultyPlant, PlantFault};
pub use server::{PlantServer, ServeSummary, ServerConfig, StopReason};
pub use timing::{TimingStats, TimingSummary};
