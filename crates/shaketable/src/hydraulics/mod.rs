//! Oil, servo valve and cylinder chamber physics.
//!
//! ```text
//!  command ─► D/A ─► [ThreeStageValve: pilot lag ─► main spool ∫, inner LVDT loop]
//!                        │ spool opening x_v ∈ [-1, 1]
//!                        ▼
//!  supply p_s ─► [orifice: Q = K x_v sqrt(Δp)] ─► chamber A / B (β, dead volume, leakage)
//!                                                   │ p_a A_a - p_b A_b - friction
//!                                                   ▼
//!                                            piston force on the table
//! ```
//!
//! Every model here is a continuous-time right-hand side (`derivatives`) that the plant
//! integrates with fixed-step RK4; [`ThreeStageValve`] and [`ActuatorOnMass`] also step
//! themselves for standalone use (valve tuning, validation); [`SimulatedValveBench`] is the
//! valve bench of the valve tuning on simulated valves.

pub mod accumulator;
pub mod actuator;
pub mod bank;
pub mod bench;
pub mod cylinder;
pub mod oil;
pub mod orifice;
pub mod rig;
pub mod valve;

pub use crate::io::ValveTuning;
pub use crate::validate::param::ParamError;
pub use accumulator::{AccumulatorCurve, AccumulatorGroupParams, AccumulatorStage, GasPoint};
pub use actuator::{ACTUATOR_STATES, ActuatorKernel, ActuatorParams, ActuatorRates};
pub use bank::{ActuatorBank, BankRates};
pub use bench::{BENCH_SUBSTEP_S, SimulatedValveBench};
pub use cylinder::CylinderParams;
pub use oil::{OilParams, SupplyParams};
pub use orifice::regularised_sqrt;
pub use rig::ActuatorOnMass;
pub use valve::{ThreeStageValve, VALVE_STATES, ValveKernel, ValveParams};
