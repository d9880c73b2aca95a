//! Sensors and the D/A converter: offset, Gaussian noise, quantisation to `bits` over
//! ±`full_scale`, sampled once per controller period.

use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::hydraulics::ParamError;
use crate::validate::param::{non_negative, positive};

/// One kind of channel (all LVDTs, all accelerometers, ...).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ChannelParams {
    /// Full scale: the converter spans ±full_scale, SI unit of the channel.
    pub full_scale: f64,
    /// Converter resolution, bits (0 = no quantisation). Default 16 (PXI-6259/6733, section 4).
    pub bits: u32,
    /// Standard deviation of white measurement noise, SI unit.
    pub noise_rms: f64,
    /// Standard deviation of the fixed per-channel offset drawn from the seed, SI unit.
    pub offset_rms: f64,
}

impl Default for ChannelParams {
    fn default() -> Self {
        Self {
            full_scale: 1.0,
            bits: 16,
            noise_rms: 0.0,
            offset_rms: 0.0,
        }
    }
}

impl ChannelParams {
    /// Check every field.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("full_scale", self.full_scale)?;
        if self.bits > 32 {
            return Err(ParamError {
                field: "bits".into(),
                value: self.bits as f64,
                reason: "at most 32",
            });
        }
        non_negative("noise_rms", self.noise_rms)?;
        non_negative("offset_rms", self.offset_rms)
    }

    /// Quantum (LSB) of the converter, or 0 without quantisation.
    pub fn quantum(&self) -> f64 {
        if self.bits == 0 {
            0.0
        } else {
            2.0 * self.full_scale / (1u64 << self.bits) as f64
        }
    }

    /// Convert `value` (+ fixed `offset`) with noise from `rng`: clip to full scale, round to the quantum.
    #[inline]
    pub fn sample(&self, value: f64, offset: f64, rng: &mut ChaCha8Rng) -> f64 {
        self.sample_with_quantum(value, offset, self.quantum(), rng)
    }

    /// [`Self::sample`] with the channel's [`Self::quantum`] `q` computed once by the caller
    /// (it costs a division and an integer conversion per call otherwise).
    #[inline(always)]
    pub fn sample_with_quantum(&self, value: f64, offset: f64, q: f64, rng: &mut ChaCha8Rng) -> f64 {
        let noise = if self.noise_rms > 0.0 {
            let n: f64 = StandardNormal.sample(rng);
            n * self.noise_rms
        } else {
            0.0
        };
        let v = (value + offset + noise).clamp(-self.full_scale, self.full_scale);
        if q > 0.0 { round_to_integer(v / q) * q } else { v }
    }
}

/// Nearest integer of `x` for `|x| < 2^51` (ties to even) by the 1.5·2^52 shift: adding it
/// leaves no fraction bits, so the FPU's round-to-nearest does the rounding. Exact, and
/// branch- and call-free (`f64::round` is a libm call on baseline x86-64). Quantiser codes are
/// below 2^32.
#[inline]
fn round_to_integer(x: f64) -> f64 {
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    (x + SHIFT) - SHIFT
}

/// All sensor and converter channels of a table.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorParams {
    /// LVDT per actuator, m. Default ±0.15 m, 16 bit (4.6 µm), noise 2 µm, offset 10 µm
    /// (our estimates for a long-stroke LVDT with its conditioning).
    pub lvdt: ChannelParams,
    /// Accelerometer per actuator along its line, m/s^2. Default ±4 g, 16 bit, noise 0.02 m/s^2.
    pub accel: ChannelParams,
    /// Chamber pressure transducers, Pa. Default ±35 MPa, 16 bit, noise 5 kPa, offset 20 kPa.
    pub pressure: ChannelParams,
    /// Balance-chamber pressure transducers, Pa (same as `pressure` by default).
    pub balance_pressure: ChannelParams,
    /// D/A of the valve commands, normalised. Default ±1, 16 bit, no noise; the offsets are the
    /// electronic null offsets (`spreads.da_offset`).
    pub dac: ChannelParams,
}

impl Default for SensorParams {
    fn default() -> Self {
        let pressure = ChannelParams {
            full_scale: 35e6,
            bits: 16,
            noise_rms: 5e3,
            offset_rms: 20e3,
        };
        Self {
            lvdt: ChannelParams {
                full_scale: 0.15,
                bits: 16,
                noise_rms: 2e-6,
                offset_rms: 10e-6,
            },
            accel: ChannelParams {
                full_scale: 4.0 * crate::units::G,
                bits: 16,
                noise_rms: 0.02,
                offset_rms: 0.0,
            },
            pressure,
            balance_pressure: pressure,
            dac: ChannelParams::default(),
        }
    }
}

impl SensorParams {
    /// Ideal sensors: no noise, no offsets, no quantisation (for validation tests).
    pub fn ideal() -> Self {
        let ideal = |full_scale| ChannelParams {
            full_scale,
            bits: 0,
            noise_rms: 0.0,
            offset_rms: 0.0,
        };
        Self {
            lvdt: ideal(1.0),
            accel: ideal(1e3),
            pressure: ideal(1e9),
            balance_pressure: ideal(1e9),
            dac: ideal(1.0),
        }
    }

    /// Check every field.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.lvdt.validate().map_err(|e| e.within("lvdt"))?;
        self.accel.validate().map_err(|e| e.within("accel"))?;
        self.pressure.validate().map_err(|e| e.within("pressure"))?;
        self.balance_pressure
            .validate()
            .map_err(|e| e.within("balance_pressure"))?;
        self.dac.validate().map_err(|e| e.within("dac"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn sixteen_bit_quantum_and_clipping() {
        // 2 * 0.15 m / 65536 = 4.58 µm.
        let c = ChannelParams {
            full_scale: 0.15,
            ..ChannelParams::default()
        };
        assert!((c.quantum() - 0.3 / 65536.0).abs() < 1e-15);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let v = c.sample(0.0123456, 0.0, &mut rng);
        assert!((v - 0.0123456).abs() <= c.quantum() / 2.0 + 1e-15);
        assert_eq!(c.sample(1.0, 0.0, &mut rng), 0.15);
    }

    #[test]
    fn shift_rounding_agrees_with_round_away_from_ties() {
        // Source: f64::round (ties away) and round_ties_even coincide off the ties.
        for &x in &[0.0, 0.49, 0.51, -0.51, 1.2, -3.7, 32767.4, -32768.6, 1e9 + 0.3] {
            assert_eq!(round_to_integer(x), x.round(), "{x}");
        }
        assert_eq!(round_to_integer(2.5), 2.0);
        assert_eq!(round_to_integer(-0.3), 0.0);
    }
}
