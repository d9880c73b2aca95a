//! Range checks of scalar parameters: positive, non-negative, finite, a fraction, a range.
//!
//! Every parameter set's `validate` asks these: a check that fails gives an [`InvalidValue`]
//! naming the field, the value and the [`Rule`] it breaks, which converts (`From`) into the
//! module's own error in that module's wording; [`param::ParamError`] is that error for the
//! hydraulic and plant models and the valve tuning of the I/O contract, with the same checks
//! giving it.

pub mod param;

/// What a parameter's value must satisfy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rule {
    /// Finite and `> 0`.
    Positive,
    /// Finite and `>= 0`.
    NonNegative,
    /// Finite.
    Finite,
    /// Finite and strictly between 0 and 1.
    Fraction,
    /// Finite and `lo <= value <= hi`.
    InRange {
        /// Smallest value allowed.
        lo: f64,
        /// Largest value allowed.
        hi: f64,
    },
}

impl Rule {
    /// True when `value` satisfies the rule.
    pub fn holds(self, value: f64) -> bool {
        value.is_finite()
            && match self {
                Self::Positive => value > 0.0,
                Self::NonNegative => value >= 0.0,
                Self::Finite => true,
                Self::Fraction => value > 0.0 && value < 1.0,
                Self::InRange { lo, hi } => value >= lo && value <= hi,
            }
    }

    /// What the rule asks of one value, as the hydraulic, plant and control parameters say it.
    pub fn reason(self) -> &'static str {
        match self {
            Self::Positive => "must be finite and > 0",
            Self::NonNegative => "must be finite and >= 0",
            Self::Finite => "must be finite",
            Self::Fraction => "must be finite and strictly between 0 and 1",
            Self::InRange { .. } => "out of the allowed range",
        }
    }

    /// What the rule asks of every element of a vector (diagonal gain matrices).
    pub fn element_reason(self) -> &'static str {
        match self {
            Self::Positive => "every element must be finite and > 0",
            Self::NonNegative => "every element must be finite and >= 0",
            Self::Finite => "every element must be finite",
            Self::Fraction => "every element must be finite and strictly between 0 and 1",
            Self::InRange { .. } => "every element must lie in the allowed range",
        }
    }
}

/// A value that breaks its [`Rule`]: the field it came from, its index inside a vector field,
/// the value and the rule.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid parameter `{field}` = {}: {}", crate::limits::num(*value), self.reason())]
pub struct InvalidValue<'f> {
    /// Name (or dotted path) of the field.
    pub field: &'f str,
    /// Index inside a vector field (None for a scalar).
    pub index: Option<usize>,
    /// The offending value.
    pub value: f64,
    /// The rule it breaks.
    pub rule: Rule,
}

impl InvalidValue<'_> {
    /// What the rule asks: [`Rule::reason`], or [`Rule::element_reason`] inside a vector.
    pub fn reason(&self) -> &'static str {
        match self.index {
            Some(_) => self.rule.element_reason(),
            None => self.rule.reason(),
        }
    }
}

/// Require `value` of `field` to satisfy `rule`.
pub fn check(field: &str, value: f64, rule: Rule) -> Result<(), InvalidValue<'_>> {
    if rule.holds(value) {
        Ok(())
    } else {
        Err(InvalidValue {
            field,
            index: None,
            value,
            rule,
        })
    }
}

/// Require every element of `values` (the vector field `field`) to satisfy `rule`; the error
/// names the first that does not.
pub fn check_each<'f>(field: &'f str, values: &[f64], rule: Rule) -> Result<(), InvalidValue<'f>> {
    match values.iter().position(|&v| !rule.holds(v)) {
        None => Ok(()),
        Some(i) => Err(InvalidValue {
            field,
            index: Some(i),
            value: values[i],
            rule,
        }),
    }
}

/// Require `value > 0` and finite.
pub fn positive(field: &str, value: f64) -> Result<(), InvalidValue<'_>> {
    check(field, value, Rule::Positive)
}

/// Require `value >= 0` and finite.
pub fn non_negative(field: &str, value: f64) -> Result<(), InvalidValue<'_>> {
    check(field, value, Rule::NonNegative)
}

/// Require a finite value.
pub fn finite(field: &str, value: f64) -> Result<(), InvalidValue<'_>> {
    check(field, value, Rule::Finite)
}

/// Require `0 < value < 1`.
pub fn fraction(field: &str, value: f64) -> Result<(), InvalidValue<'_>> {
    check(field, value, Rule::Fraction)
}

/// Require `lo <= value <= hi` (and finite).
pub fn in_range(field: &str, value: f64, lo: f64, hi: f64) -> Result<(), InvalidValue<'_>> {
    check(field, value, Rule::InRange { lo, hi })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_rule_refuses_nan_and_infinity_and_its_own_bounds() {
        for rule in [
            Rule::Positive,
            Rule::NonNegative,
            Rule::Finite,
            Rule::Fraction,
            Rule::InRange { lo: -1.0, hi: 1.0 },
        ] {
            assert!(!rule.holds(f64::NAN) && !rule.holds(f64::INFINITY), "{rule:?}");
            assert!(rule.holds(0.5), "{rule:?}");
        }
        assert!(!Rule::Positive.holds(0.0) && Rule::NonNegative.holds(0.0));
        assert!(!Rule::NonNegative.holds(-1e-300));
        assert!(!Rule::Fraction.holds(1.0) && !Rule::Fraction.holds(0.0));
        assert!(Rule::InRange { lo: -1.0, hi: 1.0 }.holds(-1.0));
        assert!(!Rule::InRange { lo: -1.0, hi: 1.0 }.holds(1.5));
    }

    #[test]
    fn the_error_names_the_field_the_value_and_the_first_bad_element() {
        let e = positive("period_s", -2.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "invalid parameter `period_s` = -2: must be finite and > 0"
        );
        let e = check_each("k", &[1.0, -3.0, -4.0], Rule::NonNegative).unwrap_err();
        assert_eq!((e.index, e.value), (Some(1), -3.0));
        assert_eq!(e.reason(), "every element must be finite and >= 0");
    }
}
