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
//! ```

use serde::{Deserialize, Serialize};

use crate::dsp::poly::Poly;
use crate::dsp::tf::DiscreteTf;
use crate::types::{Dof, N_DOF};

/// Reaching-law gains of one law, as tuned (absent: library default).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SyncGains {
    pub k: Option<f64>,
    pub beta: Option<f64>,
    pub eps: Option<f64>,
    pub tau: Option<f64>,
    pub lambda: Option<f64>,
    pub boundary_layer: Option<f64>,
    /// Corner of the surface low-pass, Hz (`control::sync::SurfaceFilter`).
    pub filter_hz: Option<f64>,
}

/// Tuned gains of the two laws.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SyncSection {
    pub smc: Option<SyncGains>,
    pub asmc: Option<SyncGains>,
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

/// The whole parameter file.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerParamsFile {
    #[serde(default)]
    pub sync: SyncSection,
    #[serde(default, rename = "model")]
    pub models: Vec<ModelEntry>,
}

/// Errors of a parameter file.
#[derive(Debug, thiserror::Error)]
pub enum ParamsFileError {
    #[error("model[{index}]: {reason}")]
    Model { index: usize, reason: String },
}

impl ControllerParamsFile {
    /// The models as transfer functions per table (0-based) per DOF, for `n_tables` tables.
    pub fn model_table(&self, n_tables: usize) -> Result<Vec<[Option<DiscreteTf>; N_DOF]>, ParamsFileError> {
        let mut out: Vec<[Option<DiscreteTf>; N_DOF]> = (0..n_tables).map(|_| Default::default()).collect();
        for (index, m) in self.models.iter().enumerate() {
            if m.table == 0 || m.table > n_tables {
                return Err(ParamsFileError::Model {
                    index,
                    reason: format!("table {} does not exist (1..={n_tables})", m.table),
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
        let text = toml::to_string(&f).unwrap();
        let back: ControllerParamsFile = toml::from_str(&text).unwrap();
        assert_eq!(back, f);
        let table = back.model_table(2).unwrap();
        assert!(table[0][2].is_none());
        assert_eq!(table[1][2].as_ref().unwrap().num.coeffs(), &[0.5, 0.1]);
        assert!(back.model_table(1).is_err());
    }
}
