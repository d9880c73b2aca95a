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
//! | module | what |
//! |---|---|
//! | [`fixed_rate`] | the loop, OS real-time settings, per-tick timing |
//! | [`timing`], [`histogram`] | jitter/compute histograms, JSON summary |
//! | [`protocol`] | frame layout, encoder, decoder with typed errors |
//! | [`link_stats`] | sequence window, loss/duplicate/reorder/late counters |
//! | [`server`] | `PlantServer<P>` |
//! | [`network_plant`] | `NetworkPlant`, a `shaketable::Plant` over the link |
//! | [`fault`] | fault injection by sequence number |

pub mod clock;
pub mod error;
pub mod fault;
pub mod fixed_rate;
pub mod histogram;
pub mod link_stats;
pub mod network_plant;
pub mod protocol;
pub mod server;
pub mod timing;

pub use error::RtError;
pub use fault::{FaultAction, FaultPlan};
pub use fixed_rate::{FixedRateLoop, LoopConfig, LoopReport, Tick, apply_realtime_settings};
pub use link_stats::{Arrival, LinkStats, SequenceWindow};
pub use network_plant::{Freshness, NetworkPlant, NetworkPlantConfig};
pub use server::{PlantServer, ServeSummary, ServerConfig, StopReason};
pub use timing::{TimingStats, TimingSummary};
