//! The controller parameter file written by `tune-sync` and `commission` and read by `run`:
//! tuned synchronization gains and identified closed-loop models, as TOML.
//!
//! ```toml
//! [sync.asmc]
//! k = 8.6
//! beta = 1.2
//! eps = 4.0
//! tau = 0.6
//!
//! [[model]]
//! table = 1
//! dof = "z"
//! dt = 0.001
//! num = [1.3052e-3, ...]   # descending powers of z
//! den = [1.0, ...]
//!
//! [observer]              # commissioning's observer-loop check (step 5)
//! checked = true
//! preview_f_q_hz = 48.0   # chosen f_q per inverse form; absent: no f_q met the margin
//! ```

use serde::{Deserialize, Serialize};

use crate::dsp::poly::Poly;
use crate::dsp::tf::DiscreteTf;
use crate::types::{Dof, N_DOF};

pub use crate::control::sync::SyncGains;
use crate::control::sync::SyncLaw;

/// Tuned gains of the two laws.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SyncSection {
    #[serde(default, deserialize_with = "smc_gains")]
    pub smc: Option<SyncGains>,
    #[serde(default, deserialize_with = "asmc_gains")]
    pub asmc: Option<SyncGains>,
}

fn smc_gains<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<SyncGains>, D::Error> {
    SyncGains::deserialize_for(d, SyncLaw::Smc)
}

fn asmc_gains<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<SyncGains>, D::Error> {
    SyncGains::deserialize_for(d, SyncLaw::Asmc)
}

/// One identified closed-loop model: table `table` (from 1), DOF `dof`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelEntry {
    pub table: usize,
    pub dof: Dof,
    pub dt: f64,
    pub num: Vec<f64>,
    pub den: Vec<f64>,
    /// Fit of the identification, % (informative).
    #[serde(default)]
    pub fit_percent: Option<f64>,
}

/// The disturbance observer's f_q per inverse form, as chosen by commissioning's observer-loop
/// check (`experiment::commission::check_observer`). `run` uses it for a DOB variant whose
/// scenario does not set `f_q_hz`; with `checked` and no f_q for the form, no f_q met the
/// stability margin and the variant runs with its observer left out.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObserverSection {
    /// The check ran (false: the f_q below, if any, was set by hand).
    #[serde(default)]
    pub checked: bool,
    /// f_q for the causal inverse (eq 25) + DOB, Hz.
    pub causal_f_q_hz: Option<f64>,
    /// f_q for the preview inverse + DOB, Hz.
    pub preview_f_q_hz: Option<f64>,
}

/// What a DOB variant's observer runs at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ObserverChoice {
    /// This f_q, Hz, with where it came from.
    FQ(f64, ObserverSource),
    /// Commissioning found no f_q that keeps the observer loop stable with margin.
    LeftOut,
}

/// Where a DOB variant's f_q came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObserverSource {
    /// The scenario's `f_q_hz`.
    Scenario,
    /// The parameter file (commissioning's check).
    Commissioned,
    /// The paper's 48 Hz (nothing else given).
    Default,
}

impl ObserverChoice {
    /// The f_q, Hz (None: left out).
    pub fn f_q_hz(&self) -> Option<f64> {
        match self {
            Self::FQ(f, _) => Some(*f),
            Self::LeftOut => None,
        }
    }

    /// `scenario`, `commissioned`, `default` or `left_out` (the `source` of run's JSON).
    pub fn source_name(&self) -> &'static str {
        match self {
            Self::FQ(_, ObserverSource::Scenario) => "scenario",
            Self::FQ(_, ObserverSource::Commissioned) => "commissioned",
            Self::FQ(_, ObserverSource::Default) => "default",
            Self::LeftOut => "left_out",
        }
    }
}

impl ObserverSection {
    /// The f_q for `preview` (true) or the causal form: the scenario's value first, then the
    /// commissioned one, then `default_hz`.
    pub fn choose(&self, preview: bool, scenario_hz: Option<f64>, default_hz: f64) -> ObserverChoice {
        if let Some(f) = scenario_hz {
            return ObserverChoice::FQ(f, ObserverSource::Scenario);
        }
        let stored = if preview {
            self.preview_f_q_hz
        } else {
            self.causal_f_q_hz
        };
        match (stored, self.checked) {
            (Some(f), _) => ObserverChoice::FQ(f, ObserverSource::Commissioned),
            (None, true) => ObserverChoice::LeftOut,
            (None, false) => ObserverChoice::FQ(default_hz, ObserverSource::Default),
        }
    }
}

/// The whole parameter file.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerParamsFile {
    #[serde(default)]
    pub sync: SyncSection,
    #[serde(default)]
    pub observer: ObserverSection,
    #[serde(default, rename = "model")]
    pub models: Vec<ModelEntry>,
}

/// Errors of a parameter file.
#[derive(Debug, Clone, thiserror::Error)]
pub enum ParamsFileError {
    #[error("model[{index}]: {reason}")]
    Model { index: usize, reason: String },
}

impl ControllerParamsFile {
    /// The models as transfer functions per table (0-based) per DOF, for `n_tables` tables and
    /// a controller running every `period_s` s: a model identified at another sample period (its
    /// `dt` more than 1e-9 relative away from `period_s`) is refused, as its inverse would be wrong.
    pub fn model_table(
        &self,
        n_tables: usize,
        period_s: f64,
    ) -> Result<Vec<[Option<DiscreteTf>; N_DOF]>, ParamsFileError> {
        let mut out: Vec<[Option<DiscreteTf>; N_DOF]> = (0..n_tables).map(|_| Default::default()).collect();
        for (index, m) in self.models.iter().enumerate() {
            if m.table == 0 || m.table > n_tables {
                return Err(ParamsFileError::Model {
                    index,
                    reason: format!("table {} does not exist (1..={n_tables})", m.table),
                });
            }
            if !(m.dt.is_finite() && (m.dt - period_s).abs() <= 1e-9 * period_s) {
                return Err(ParamsFileError::Model {
                    index,
                    reason: format!(
                        "table {} {}: dt = {} s, but the controller runs every {period_s} s: identify the model at this period (commission) or set the plant's period to {} s",
                        m.table,
                        m.dof.name(),
                        m.dt,
                        m.dt
                    ),
                });
            }
            let tf = DiscreteTf::try_new(Poly::new(m.num.clone()), Poly::new(m.den.clone()), m.dt).map_err(
                |e| ParamsFileError::Model {
                    index,
                    reason: e.to_string(),
                },
            )?;
            out[m.table - 1][m.dof.index()] = Some(tf);
        }
        Ok(out)
    }

    /// Store a model (replacing one for the same table and DOF).
    pub fn set_model(&mut self, table: usize, dof: Dof, tf: &DiscreteTf, fit_percent: Option<f64>) {
        self.models.retain(|m| !(m.table == table && m.dof == dof));
        self.models.push(ModelEntry {
            table,
            dof,
            dt: tf.dt,
            num: tf.num.coeffs().to_vec(),
            den: tf.den.coeffs().to_vec(),
            fit_percent,
        });
        self.models.sort_by_key(|m| (m.table, m.dof.index()));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn models_round_trip_through_toml() {
        let mut f = ControllerParamsFile::default();
        let tf = DiscreteTf::try_new(Poly::new(vec![0.5, 0.1]), Poly::new(vec![1.0, -0.4]), 1e-3).unwrap();
        f.set_model(2, Dof::Z, &tf, Some(97.0));
        f.sync.asmc = Some(SyncGains {
            k: Some(8.6),
            ..Default::default()
        });
        f.observer = ObserverSection {
            checked: true,
            causal_f_q_hz: None,
            preview_f_q_hz: Some(40.0),
        };
        let text = toml::to_string(&f).unwrap();
        let back: ControllerParamsFile = toml::from_str(&text).unwrap();
        assert_eq!(back, f);
        let table = back.model_table(2, 1e-3).unwrap();
        assert!(table[0][2].is_none());
        assert_eq!(table[1][2].as_ref().unwrap().num.coeffs(), &[0.5, 0.1]);
        assert!(back.model_table(1, 1e-3).is_err());
        let e = back.model_table(2, 1e-2).unwrap_err().to_string();
        assert!(e.contains("dt = 0.001 s") && e.contains("0.01 s"), "{e}");
    }

    #[test]
    fn observer_choice_prefers_the_scenario_then_the_check_then_the_default() {
        let checked = ObserverSection {
            checked: true,
            causal_f_q_hz: None,
            preview_f_q_hz: Some(40.0),
        };
        assert_eq!(
            checked.choose(true, Some(30.0), 48.0),
            ObserverChoice::FQ(30.0, ObserverSource::Scenario)
        );
        assert_eq!(
            checked.choose(true, None, 48.0),
            ObserverChoice::FQ(40.0, ObserverSource::Commissioned)
        );
        // Checked and no f_q met the margin for the causal form: left out, not the default.
        assert_eq!(checked.choose(false, None, 48.0), ObserverChoice::LeftOut);
        assert_eq!(
            ObserverSection::default().choose(false, None, 48.0),
            ObserverChoice::FQ(48.0, ObserverSource::Default)
        );
    }

    mod properties {
        use proptest::prelude::*;

        use super::super::*;
        use crate::test_support::{mutate, mutation};

        const FILES: [&str; 2] = [
            include_str!("../../../../examples/tracking-params.toml"),
            include_str!("../../../../examples/sync-params.toml"),
        ];

        fn exercise(text: &str) {
            let Ok(file) = toml::from_str::<ControllerParamsFile>(text) else {
                return;
            };
            for tables in [1, 2, 64] {
                if let Ok(models) = file.model_table(tables, 1e-3) {
                    for tf in models.iter().flatten().flatten() {
                        let _ = tf.freq_response(10.0);
                    }
                }
            }
            let _ = file.observer.choose(true, None, 48.0);
            let _ = toml::to_string(&file);
        }

        proptest! {
            #![proptest_config(ProptestConfig::with_cases(1024))]

            #[test]
            fn arbitrary_text_never_panics(text in "(?s).{0,300}") {
                exercise(&text);
            }

            #[test]
            fn mutated_parameter_files_never_panic(
                which in 0usize..FILES.len(),
                edits in prop::collection::vec(mutation(), 1..6),
            ) {
                exercise(&mutate(FILES[which], &edits));
            }
        }
    }
}
