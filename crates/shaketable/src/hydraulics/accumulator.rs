//! Two-stage gas accumulator group of the gravity-balance system (paper section 2.4, eqs 5-8).
//!
//! Each stage is a gas bladder of volume `V_0` pre-charged at `p_0`; above `p_0` the gas obeys
//! the polytropic law `p V_g^n = p_0 V_0^n`, so the oil it holds is
//! `V_oil(p) = V_0 (1 - (p_0/p)^{1/n})` and its hydraulic capacitance is
//! `dV_oil/dp = V_0 p_0^{1/n} p^{-1/n-1} / n` (zero below pre-charge: the poppet is shut).
//! The group pressure obeys `ṗ = Q_in / (Σ_k dV_oil,k/dp + V_line/β)`.

use crate::validate::param::{ParamError, positive};

/// One accumulator stage.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AccumulatorStage {
    /// Total gas volume V_0, m^3.
    pub volume: f64,
    /// Gas pre-charge pressure p_0, Pa.
    pub precharge: f64,
}

impl Default for AccumulatorStage {
    fn default() -> Self {
        AccumulatorGroupParams::default().first
    }
}

/// Parameters of the accumulator group of one table.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AccumulatorGroupParams {
    /// First stage ("pre-charged with low pressure only to balance the mass of the table"):
    /// V_b1t = 10 L (paper, after eq 8); p_10 = 0.85 P_1min = 0.85 x 0.88 x 1.56 MPa = 1.167 MPa
    /// (eqs 5 and 8, ±12 % fluctuation; docs/paper-errata.md, "Pressure band and eq 7").
    pub first: AccumulatorStage,
    /// Second stage (table + full 10 t load): V_b2t = 6.3 L (paper); pre-charge by the same rule
    /// from eq 6: 0.85 x 0.88 x 4.68 MPa = 3.50 MPa.
    pub second: AccumulatorStage,
    /// Polytropic exponent n. Default 1.4 (adiabatic: balance-pressure fluctuations during
    /// shaking are fast; the paper uses the isothermal n = 1 only to size for slow leakage, eq 8).
    pub polytropic_exponent: f64,
    /// Oil volume of the manifold and lines of the group, m^3 (gives a finite capacitance
    /// below pre-charge). Default 2 L.
    pub line_volume: f64,
}

impl Default for AccumulatorGroupParams {
    fn default() -> Self {
        Self {
            first: AccumulatorStage {
                volume: 10e-3,
                precharge: 0.85 * 0.88 * 1.56e6,
            },
            second: AccumulatorStage {
                volume: 6.3e-3,
                precharge: 0.85 * 0.88 * 4.68e6,
            },
            polytropic_exponent: 1.4,
            line_volume: 2e-3,
        }
    }
}

impl AccumulatorGroupParams {
    /// Check every field.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("first.volume", self.first.volume)?;
        positive("first.precharge", self.first.precharge)?;
        positive("second.volume", self.second.volume)?;
        positive("second.precharge", self.second.precharge)?;
        positive("polytropic_exponent", self.polytropic_exponent)?;
        positive("line_volume", self.line_volume)
    }

    /// Oil held by the group at pressure `p`, m^3.
    pub fn oil_volume(&self, p: f64) -> f64 {
        let n = self.polytropic_exponent;
        [self.first, self.second]
            .iter()
            .map(|s| {
                if p > s.precharge {
                    s.volume * (1.0 - (s.precharge / p).powf(1.0 / n))
                } else {
                    0.0
                }
            })
            .sum()
    }

    /// Hydraulic capacitance `dV/dp` of the group at pressure `p` (gas + line oil), m^3/Pa.
    /// (Builds an [`AccumulatorCurve`]; loops keep the curve instead.)
    pub fn capacitance(&self, p: f64, bulk_modulus: f64) -> f64 {
        AccumulatorCurve::new(self, bulk_modulus).capacitance(p)
    }
}

/// Truncation bound (relative) of the binomial series of [`AccumulatorCurve::capacitance_near`].
const SERIES_TRUNCATION: f64 = 1e-16;

/// The capacitance of an [`AccumulatorGroupParams`] with its constants precomputed:
/// `C(p) = V_line/β + Σ_{k: p > p_k0} c_k p^{-1/n-1}`, `c_k = V_k0 p_k0^{1/n}/n`, so one `powf`
/// per evaluation serves both stages.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AccumulatorCurve {
    line_capacitance: f64,
    precharge: [f64; 2],
    coefficient: [f64; 2],
    exponent: f64,
    /// Largest `|δ|` for which [`Self::capacitance_near`] takes the binomial series.
    series_reach: f64,
    /// The series' coefficients `C(e,2)`, `C(e,3)` (`C(e,1) = e` is the exponent).
    series: [f64; 2],
}

/// `p0^e` of an [`AccumulatorCurve`] at a pressure `p0` (m^3/Pa per coefficient), kept so that
/// nearby pressures need no `powf` ([`AccumulatorCurve::capacitance_near`]). The default point
/// is nowhere (NaN): every pressure then takes the exact `powf`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GasPoint {
    p0: f64,
    inv_p0: f64,
    g0: f64,
}

impl Default for GasPoint {
    fn default() -> Self {
        Self {
            p0: f64::NAN,
            inv_p0: f64::NAN,
            g0: f64::NAN,
        }
    }
}

impl AccumulatorCurve {
    /// Precompute for oil of bulk modulus `bulk_modulus`.
    pub fn new(g: &AccumulatorGroupParams, bulk_modulus: f64) -> Self {
        let n = g.polytropic_exponent;
        let stage = |s: AccumulatorStage| s.volume * s.precharge.powf(1.0 / n) / n;
        let exponent = -1.0 / n - 1.0;
        let e = exponent;
        let fourth = (e * (e - 1.0) * (e - 2.0) * (e - 3.0) / 24.0).abs();
        Self {
            line_capacitance: g.line_volume / bulk_modulus,
            precharge: [g.first.precharge, g.second.precharge],
            coefficient: [stage(g.first), stage(g.second)],
            exponent,
            series_reach: (SERIES_TRUNCATION / fourth).powf(0.25),
            series: [e * (e - 1.0) / 2.0, e * (e - 1.0) * (e - 2.0) / 6.0],
        }
    }

    /// The gas term's `p0^e` at `p0`, for [`Self::capacitance_near`].
    pub fn gas_point(&self, p0: f64) -> GasPoint {
        GasPoint {
            p0,
            inv_p0: 1.0 / p0,
            g0: p0.powf(self.exponent),
        }
    }

    /// [`Self::capacitance`] at `p` near a point `at` ([`Self::gas_point`]), without `powf`
    /// when `δ = (p - p0)/p0` is small: `p^e = p0^e (1 + δ)^e` with the binomial series
    /// `1 + eδ + C(e,2)δ² + C(e,3)δ³`, whose truncation `|C(e,4)| δ⁴` is at most 1e-16 relative
    /// for `|δ|` within the curve's reach (7.4e-5 for n = 1.4, where `C(e,4)` = 3.39), i.e. at
    /// the rounding error of `powf` itself. Beyond the reach it is [`Self::capacitance`].
    /// At `p = p0` the result is `p0^e` as `powf` gives it, bit for bit.
    #[inline]
    pub fn capacitance_near(&self, p: f64, at: &GasPoint) -> f64 {
        self.with_gas_term(p, || {
            let d = (p - at.p0) * at.inv_p0;
            if d.abs() <= self.series_reach {
                let [c2, c3] = self.series;
                at.g0 * (1.0 + d * (self.exponent + d * (c2 + d * c3)))
            } else {
                p.powf(self.exponent)
            }
        })
    }

    /// Capacitance `dV/dp` at pressure `p`, m^3/Pa.
    #[inline]
    pub fn capacitance(&self, p: f64) -> f64 {
        self.with_gas_term(p, || p.powf(self.exponent))
    }

    /// `C(p)` with the gas term `p^e` from `gas` (called only above the lower pre-charge).
    #[inline(always)]
    fn with_gas_term(&self, p: f64, gas: impl FnOnce() -> f64) -> f64 {
        let mut c = self.line_capacitance;
        if p > self.precharge[0].min(self.precharge[1]) {
            let g = gas();
            for k in 0..2 {
                if p > self.precharge[k] {
                    c += self.coefficient[k] * g;
                }
            }
        }
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn capacitance_is_the_derivative_of_the_oil_volume() {
        // Central difference of the closed-form V_oil(p) vs the analytic capacitance.
        let g = AccumulatorGroupParams::default();
        for p in [2.0e6, 2.5e6, 4.0e6] {
            let h = 10.0;
            let numeric = (g.oil_volume(p + h) - g.oil_volume(p - h)) / (2.0 * h);
            let analytic = g.capacitance(p, f64::INFINITY);
            assert!((numeric - analytic).abs() < 1e-6 * analytic, "{p}");
        }
    }

    #[test]
    fn capacitance_near_a_gas_point_is_the_powf_capacitance() {
        // Source: the exact `powf` form (`capacitance`). Within the series' reach the two agree
        // to 1e-15 relative (truncation 1e-16 plus a few roundings); at the point itself bit for bit;
        // beyond the reach, and from the default (unset) point, they are the same code.
        for n in [1.0, 1.4, 0.5] {
            let g = AccumulatorGroupParams {
                polytropic_exponent: n,
                ..Default::default()
            };
            let curve = AccumulatorCurve::new(&g, 1.4e9);
            for p0 in [1.5e6, 2.3e6, 3.6e6, 6.0e6] {
                let at = curve.gas_point(p0);
                assert_eq!(
                    curve.capacitance_near(p0, &at).to_bits(),
                    curve.capacitance(p0).to_bits()
                );
                for k in -20..=20 {
                    let p = p0 * (1.0 + k as f64 * 0.1 * curve.series_reach);
                    let (near, exact) = (curve.capacitance_near(p, &at), curve.capacitance(p));
                    assert!(
                        (near / exact - 1.0).abs() < 1e-15,
                        "n {n} p0 {p0} p {p}: {near} vs {exact}"
                    );
                }
                assert_eq!(
                    curve.capacitance_near(p0 * 1.01, &at).to_bits(),
                    curve.capacitance(p0 * 1.01).to_bits()
                );
                assert_eq!(
                    curve.capacitance_near(p0, &GasPoint::default()).to_bits(),
                    curve.capacitance(p0).to_bits()
                );
            }
        }
    }

    #[test]
    fn precharges_follow_eqs_5_to_8() {
        // Paper: P_1min = 1.373 MPa, p_10 = 0.85 P_1min.
        let g = AccumulatorGroupParams::default();
        assert!((g.first.precharge - 0.85 * 1.373e6).abs() < 1e3);
    }
}
