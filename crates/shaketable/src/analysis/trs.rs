//! Test response spectrum (TRS, achieved) against required response spectrum (RRS): the ratio
//! per period and the share of periods outside a tolerance band (e.g. -10 % / +30 %).

use super::spectrum::ResponseSpectrum;
use super::{AnalysisError, invalid};

/// A tolerance band on TRS / RRS: `1 + lower <= ratio <= 1 + upper` (lower -0.10, upper 0.30).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ToleranceBand {
    /// Lower bound as a fraction (negative, e.g. -0.10).
    pub lower: f64,
    /// Upper bound as a fraction (positive, e.g. 0.30).
    pub upper: f64,
}

impl Default for ToleranceBand {
    fn default() -> Self {
        Self {
            lower: -0.10,
            upper: 0.30,
        }
    }
}

impl ToleranceBand {
    /// A validated band: `-1 < lower <= 0 <= upper`.
    pub fn try_new(lower: f64, upper: f64) -> Result<Self, AnalysisError> {
        if !(lower.is_finite() && lower > -1.0 && lower <= 0.0) {
            return Err(invalid("band.lower", format!("{lower} is not in (-1, 0]")));
        }
        if !(upper.is_finite() && upper >= 0.0) {
            return Err(invalid("band.upper", format!("{upper} is not >= 0")));
        }
        Ok(Self { lower, upper })
    }

    /// Parse `-10,30` (percent): LOWER in (-100, 0], UPPER in [0, 1000]; errors in percent.
    pub fn parse_percent(text: &str) -> Result<Self, AnalysisError> {
        let parts: Vec<&str> = text.split(',').collect();
        if parts.len() != 2 {
            return Err(invalid(
                "band",
                format!("'{text}' is not LOWER,UPPER in percent (e.g. -10,30)"),
            ));
        }
        let p = |s: &str| {
            s.trim().parse::<f64>().map_err(|_| {
                invalid(
                    "band",
                    format!("'{}' is not a number", crate::limits::clip(s.trim())),
                )
            })
        };
        let (lower, upper) = (p(parts[0])?, p(parts[1])?);
        // Checked in percent, the unit the band was given in.
        if !(lower.is_finite() && lower > -100.0 && lower <= 0.0) {
            return Err(invalid(
                "band.lower",
                format!("{lower} % is not in (-100, 0] % (give LOWER,UPPER, e.g. -10,30)"),
            ));
        }
        if !(upper.is_finite() && (0.0..=1000.0).contains(&upper)) {
            return Err(invalid(
                "band.upper",
                format!("{upper} % is not in [0, 1000] % (give LOWER,UPPER, e.g. -10,30)"),
            ));
        }
        Self::try_new(lower / 100.0, upper / 100.0)
    }
}

/// Per-period comparison.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct TrsPoint {
    /// Period in s.
    pub period_s: f64,
    /// Test (achieved) PSA.
    pub trs: f64,
    /// Required PSA.
    pub rrs: f64,
    /// TRS / RRS.
    pub ratio: f64,
    /// Whether the ratio is inside the band.
    pub inside: bool,
}

/// TRS vs RRS over a period list.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TrsComparison {
    /// The band used.
    pub band: ToleranceBand,
    /// One entry per period.
    pub points: Vec<TrsPoint>,
    /// Share of periods outside the band, in [0, 1].
    pub fraction_outside: f64,
    /// Largest |ratio - 1|.
    pub max_deviation: f64,
}

/// Compare the PSA of `test` against `required` (same periods, same damping); a required PSA
/// that is zero (or not finite) at any period is an error, as no ratio exists there.
pub fn compare_spectra(
    test: &ResponseSpectrum,
    required: &ResponseSpectrum,
    band: ToleranceBand,
) -> Result<TrsComparison, AnalysisError> {
    if test.points.len() != required.points.len()
        || test
            .points
            .iter()
            .zip(&required.points)
            .any(|(a, b)| (a.period_s - b.period_s).abs() > 1e-12 * b.period_s)
    {
        return Err(invalid("periods", "the two spectra are not on the same periods"));
    }
    let mut points = Vec::with_capacity(test.points.len());
    let (mut outside, mut max_dev) = (0usize, 0.0_f64);
    if let Some(r) = required
        .points
        .iter()
        .find(|r| !(r.psa.is_finite() && r.psa > 0.0))
    {
        return Err(invalid(
            "required",
            format!(
                "the required spectrum's PSA is {} at {} s: no ratio can be formed (is the required record all zeros?)",
                r.psa, r.period_s
            ),
        ));
    }
    for (t, r) in test.points.iter().zip(&required.points) {
        let ratio = t.psa / r.psa;
        let inside = ratio >= 1.0 + band.lower && ratio <= 1.0 + band.upper;
        if !inside {
            outside += 1;
        }
        max_dev = max_dev.max((ratio - 1.0).abs());
        points.push(TrsPoint {
            period_s: r.period_s,
            trs: t.psa,
            rrs: r.psa,
            ratio,
            inside,
        });
    }
    Ok(TrsComparison {
        band,
        fraction_outside: outside as f64 / points.len() as f64,
        max_deviation: max_dev,
        points,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::spectrum::SpectrumPoint;

    fn spec(psa: &[f64]) -> ResponseSpectrum {
        ResponseSpectrum {
            damping: 0.05,
            points: psa
                .iter()
                .enumerate()
                .map(|(i, &p)| SpectrumPoint {
                    period_s: 0.1 * (i + 1) as f64,
                    sd: 0.0,
                    psa: p,
                    sa: p,
                })
                .collect(),
        }
    }

    #[test]
    fn counts_periods_outside_the_band() {
        // Hand-counted: ratios 1.0, 0.85, 1.35, 1.29 against -10 %/+30 % -> 2 of 4 outside.
        let c = compare_spectra(
            &spec(&[1.0, 0.85, 1.35, 1.29]),
            &spec(&[1.0; 4]),
            ToleranceBand::parse_percent("-10,30").unwrap(),
        )
        .unwrap();
        assert_eq!(c.fraction_outside, 0.5);
        assert!((c.max_deviation - 0.35).abs() < 1e-12);
        assert!(!c.points[1].inside && c.points[3].inside);
    }

    #[test]
    fn band_parse_errors_name_the_bound() {
        assert!(
            ToleranceBand::parse_percent("10,30")
                .unwrap_err()
                .to_string()
                .contains("band.lower")
        );
        assert!(ToleranceBand::parse_percent("-10").is_err());
        // Reported in the percent it was typed in, not as a fraction.
        let e = ToleranceBand::parse_percent("30,-10").unwrap_err().to_string();
        assert!(e.contains("30 %") && !e.contains("0.3"), "{e}");
    }

    #[test]
    fn a_zero_required_spectrum_is_refused() {
        let e =
            compare_spectra(&spec(&[1.0, 1.0]), &spec(&[1.0, 0.0]), ToleranceBand::default()).unwrap_err();
        assert!(e.to_string().contains("all zeros"), "{e}");
    }
}
