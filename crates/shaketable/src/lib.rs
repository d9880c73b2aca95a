//! # shaketable
//!
//! Design, simulation and control of multi-table electro-hydraulic earthquake shaking tables,
//! after Zhang, Cong, Yang, Zhang and Han, *Optimal Design and Hybrid Control for the
//! Electro-Hydraulic Dual-Shaking Table System*, Appl. Sci. 2016, 6(8), 220.
//!
//! The library is pure computation: no file or network I/O, and no allocation inside any
//! `step()`. SI units throughout (m, rad, N, Pa, m^3/s, s); conversions to mm, L/min and MPa
//! live in [`units`] and are used only at the edges.
//!
//! | module | paper |
//! |---|---|
//! | [`design`] | section 2: cylinders, valves, gravity balance, power supply (eqs 1-13) |
//! | [`hydraulics`], [`plant`] | the electro-hydraulic dual table, simulated |
//! | [`kinematics`] | DOF matrices H_h, H_f, H_if (eqs 40-42, derived from geometry) |
//! | [`io`] | the controller/table contract: commands, measurements, channels, the `Plant` trait |
//! | [`control`] | TVC, IFS, GBC (Fig. 8), SMC/ASMC sync (eqs 14-19), ZPETC (eqs 24-31), DOB (eqs 32-39) |
//! | [`ident`] | ARX models and RLS (eqs 20-23) |
//! | [`dsp`] | polynomials, discrete transfer functions, c2d, filters |
//! | [`signals`] | sine, random, step, chirp, earthquake records |
//! | [`analysis`] | error metrics, FRF, response spectra |
//! | [`paper`] | the paper's published values: Table 4, eqs 43-44, Tables 2, 3, 5, 6 |
//! | [`experiment`] | scenarios resolved once, the one play loop, the procedures (run, commission, tuning, iteration) |
//! | [`limits`] | the bounds every reader and generator checks before it allocates |
//! | [`validate`] | the range checks of every parameter and the error naming the field |
//!
//! ## Use
//!
//! A scenario on the default plant (the paper's dual table with its specimen): the scenario read
//! from TOML and resolved once (controller period, samples, interlock limits, the reference, the
//! closed loop of Fig. 9 of each variant designed from the plant's description of its tables),
//! its variants played on identical simulated rigs through the one play loop, and the
//! synchronization error read from the run's metrics.
//!
//! ```
//! use shaketable::experiment::procedure::run_variants;
//! use shaketable::experiment::rig::SimulatedRig;
//! use shaketable::experiment::scenario::{ResolvedScenario, ScenarioInputs, ScenarioSpec};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let spec = ScenarioSpec::from_toml(
//!     r#"
//!     name = "library-use"
//!     duration_s = 0.2
//!     [reference.z]
//!     signal = "sine"
//!     amplitude = 1.0  # mm
//!     freq_hz = 5.0
//!     fade_s = 0.05    # s of cosine fade-in and out
//!     [[variant]]
//!     name = "traditional"
//!     "#,
//! )?;
//! // Overrides (a duration, a seed, a parameter file) go into `spec` before this point.
//! let scn = ResolvedScenario::resolve(spec, ScenarioInputs::default())?;
//! assert_eq!(scn.samples, 200); // 0.2 s at the plant's 1 ms period
//!
//! let rig = SimulatedRig::new(scn.plant.clone())?;
//! let played = run_variants(&scn, &rig, &|_samples| {})?;
//!
//! let sync_rms_z = played.runs[0].metrics.sync.rms.z;
//! assert!(sync_rms_z.is_finite() && sync_rms_z < 1e-3, "sync RMS {sync_rms_z} m");
//! # Ok(())
//! # }
//! ```

pub mod analysis;
pub mod block;
pub mod control;
mod cpu;
pub mod design;
pub mod dsp;
pub mod experiment;
pub mod hydraulics;
pub mod ident;
pub mod io;
pub mod kinematics;
pub mod limits;
pub mod paper;
pub mod plant;
pub mod signals;
pub mod types;
pub mod units;
pub mod validate;

#[cfg(test)]
mod test_support;

pub use block::Block;
pub use io::Plant;
pub use types::{ActVec, BalanceVec, DofVec, N_ACT, N_BALANCE, N_DOF};
