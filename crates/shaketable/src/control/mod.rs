//! Controllers: the base loop of Fig. 8 (TVC, IFS, GBC), cross-coupled synchronization
//! (SMC/ASMC, eqs 14-19), the ZPETC feed-forward inverse (eqs 24-31), the disturbance
//! observer (eqs 32-39), and the safety interlocks.

pub mod actuator_force;
pub mod base;
pub mod base_design;
pub mod closed_loop;
pub mod dob;
pub mod dof_state;
pub mod first_order;
pub mod gbc;
pub mod ifs;
pub mod interlock;
pub mod param_error;
pub mod reference_samples;
pub mod sync;
pub mod tvc;
pub mod zpetc;
