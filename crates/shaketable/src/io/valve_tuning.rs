//! The tuning of a servo-valve amplifier's spool loop (paper section 2.3): what the valve tuning
//! writes into an amplifier and what the valve bench reads back, over the I/O link or from the
//! simulated valve alike.
//!
//! The valve model that plays it is `hydraulics::ThreeStageValve`; the gains that place its loop
//! at a given frequency and damping are `ValveTuning::from_second_order` (beside the model).
//! Units: normalised command and opening (full opening = 1), seconds.

use crate::validate::param::{ParamError, finite, in_range, positive};

/// The tunable parameters of the valve controller (paper section 2.3: "the offset of pilot valve,
/// the offset of main valve spool, displacement feedback gain, velocity feedback gain and
/// feed-forward gain").
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ValveTuning {
    /// Added to the pilot command (cancels the pilot null bias), normalised.
    pub pilot_offset: f64,
    /// Added to the spool position reference (cancels the main-spool null bias), normalised.
    pub main_offset: f64,
    /// Displacement feedback gain K_d (pilot command per unit spool error), dimensionless.
    pub displacement_gain: f64,
    /// Velocity feedback gain K_v (pilot command per unit spool velocity), s.
    pub velocity_gain: f64,
    /// Feed-forward gain K_ff of the (filtered) command rate, s.
    pub feedforward_gain: f64,
}

impl ValveTuning {
    /// Factory setting before tuning: displacement loop only, `K_d = 0.5`. With the default
    /// valve (`τ_p` = 1 ms, `ω_i` = 600 1/s) this gives `ω_n` = 87 Hz, `ζ` = 0.91 and a -3 dB
    /// bandwidth of about 64 Hz (paper Fig. 14a: "minimum ... less than 60 Hz" across valves).
    pub fn untuned() -> Self {
        Self {
            pilot_offset: 0.0,
            main_offset: 0.0,
            displacement_gain: 0.5,
            velocity_gain: 0.0,
            feedforward_gain: 0.0,
        }
    }

    /// Tuned setting (section 4.1): `K_d = 1`, `K_v` for `ζ = 0.7`, small feed-forward; about
    /// 125 Hz `ω_n` and > 100 Hz bandwidth with the default valve (paper Fig. 14c).
    pub fn tuned() -> Self {
        Self {
            pilot_offset: 0.0,
            main_offset: 0.0,
            displacement_gain: 1.0,
            velocity_gain: 1.42e-4,
            feedforward_gain: 2.0e-4,
        }
    }

    /// Check every field.
    pub fn validate(&self) -> Result<(), ParamError> {
        in_range("pilot_offset", self.pilot_offset, -1.0, 1.0)?;
        in_range("main_offset", self.main_offset, -1.0, 1.0)?;
        positive("displacement_gain", self.displacement_gain)?;
        finite("velocity_gain", self.velocity_gain)?;
        finite("feedforward_gain", self.feedforward_gain)
    }
}

impl Default for ValveTuning {
    fn default() -> Self {
        Self::tuned()
    }
}
