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
//! | [`limits`] | the bounds every reader and generator checks before it allocates |
//!
//! ## Use
//!
//! A scenario's variant on the default plant (the paper's dual table with its specimen): the
//! scenario read from TOML, the closed loop of Fig. 9 designed from the plant's description of
//! its tables, 0.2 s played at the controller period, and the synchronization error read from
//! the run's metrics.
//!
//! ```
//! use shaketable::control::closed_loop::ClosedLoop;
//! use shaketable::experiment::drive_check::DriveLimits;
//! use shaketable::experiment::params_file::ControllerParamsFile;
//! use shaketable::experiment::reference::build_reference;
//! use shaketable::experiment::scenario::ScenarioSpec;
//! use shaketable::experiment::{runner, variant};
//! use shaketable::plant::{describe_tables, MultiTablePlant};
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
//! spec.validate()?;
//! let plant_params = spec.plant_params(false)?;
//! let dt = plant_params.period;
//! let samples = (spec.duration_s / dt).round() as usize;
//! let limits = DriveLimits::new(&plant_params, &spec.interlock.params(dt));
//! let reference = build_reference(&spec, samples, dt, &[], &limits)?.reference;
//!
//! // The gains are designed from what a lab knows of its tables.
//! let tables = describe_tables(&plant_params)?;
//! let mut tracked = [false; shaketable::N_DOF];
//! tracked[2] = true; // z
//! let setup = variant::setup_for(&spec.variants[0], &ControllerParamsFile::default(), &tables, tracked)?;
//! let mut controller = ClosedLoop::try_new(&setup, reference)?;
//! let mut plant = MultiTablePlant::try_new(plant_params)?;
//! let (_recording, metrics) = runner::run(&mut plant, &mut controller, None, 0, &mut |_| {})?;
//!
//! let sync_rms_z = metrics.sync.rms.z;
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
pub mod validation;

#[cfg(test)]
mod test_support;

pub use block::Block;
pub use io::Plant;
pub use types::{ActVec, BalanceVec, DofVec, N_ACT, N_BALANCE, N_DOF};
