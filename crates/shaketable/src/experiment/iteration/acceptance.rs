//! The acceptance of a played drive: response spectra, time-history errors and the sync error.

use serde::Serialize;

use crate::analysis::metrics::{peak_abs, rms};
use crate::analysis::spectrum::{log_spaced, response_spectrum};
use crate::analysis::trs::{ToleranceBand, TrsPoint, compare_spectra};
use crate::control::dof_state::DofState;
use crate::experiment::recording::Recording;
use crate::signals::trajectory::Trajectory;
use crate::types::Dof;

use super::{IterationError, invalid};

/// What the target is: the acceleration of a record, or the displacement of a displacement
/// reference (sine, random, ...).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum TargetKind {
    /// The time-history criterion is on the acceleration.
    Acceleration,
    /// The time-history criterion is on the displacement.
    Displacement,
}

/// When a table reproduces the target on an axis.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Acceptance {
    /// Damping of the response spectra (0.05 = 5 %).
    pub damping: f64,
    /// Period band of the spectra, s.
    pub period_band_s: [f64; 2],
    /// Periods, log-spaced over the band.
    pub periods: usize,
    /// TRS / RRS band.
    pub band: ToleranceBand,
    /// Largest |TRS / RRS - 1| accepted, %.
    pub psa_error_max_pct: f64,
    /// RMS of TRS / RRS - 1 over the periods accepted, %.
    pub psa_error_rms_pct: f64,
    /// Time-history RMS error accepted, % of the target's RMS (acceleration for a record,
    /// displacement otherwise).
    pub rms_error_pct: f64,
    /// Which time history the RMS criterion reads.
    pub target: TargetKind,
    /// Largest sync RMS per unit level accepted as a fraction of iteration 0's (None: no
    /// sync criterion; with one table there is none).
    pub sync_reduction: Option<f64>,
}

impl Default for Acceptance {
    /// 5 %, 0.05-2 s (40 periods), -10 % / +30 %, PSA max 10 %, PSA RMS 5 %, RMS 15 %, on the
    /// acceleration; sync RMS per unit level at most 0.2 of iteration 0's.
    fn default() -> Self {
        Self {
            damping: 0.05,
            period_band_s: [0.05, 2.0],
            periods: 40,
            band: ToleranceBand::default(),
            psa_error_max_pct: 10.0,
            psa_error_rms_pct: 5.0,
            rms_error_pct: 15.0,
            target: TargetKind::Acceleration,
            sync_reduction: Some(0.2),
        }
    }
}

/// How well one table reproduced the target on one axis.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AxisMetrics {
    /// Table number, 1-based.
    pub table: usize,
    /// Axis name (`x`, `z`, ...).
    pub axis: String,
    /// Largest `100 |TRS / RRS - 1|` over the periods, %.
    pub psa_error_max_pct: f64,
    /// `100 sqrt(mean (TRS / RRS - 1)^2)`, %.
    pub psa_error_rms_pct: f64,
    /// `100 rms(a - a_t) / rms(a_t)`, %.
    pub acc_rms_error_pct: f64,
    /// `100 (max|a| - max|a_t|) / max|a_t|`, %.
    pub acc_peak_error_pct: f64,
    /// `rms(x - x_t)`, m (rad).
    pub disp_rms_error_m: f64,
    /// `100 rms(x - x_t) / rms(x_t)`, %.
    pub disp_rms_error_pct: f64,
    /// Share of the periods whose TRS lies outside the tolerance band.
    pub trs_outside_fraction: f64,
    /// Every criterion of the acceptance met.
    pub passed: bool,
}

/// Synchronization error `q_2 - q_1` of the true poses.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SyncMetrics {
    /// RMS, m (rad): the worst axis.
    pub rms_m: f64,
    /// Largest magnitude, m (rad): the worst axis.
    pub max_m: f64,
}

/// The sync error `q_2 - q_1` of the two first tables' true poses on DOF `j`, samples `skip..n`.
pub(super) fn sync_error(rec: &Recording, j: usize, skip: usize, n: usize) -> Vec<f64> {
    rec.tables[1].pose[skip..n]
        .iter()
        .zip(&rec.tables[0].pose[skip..n])
        .map(|(q2, q1)| q2[j] - q1[j])
        .collect()
}

/// Sync error `q_2 - q_1` of the true poses per iterated axis, samples `skip..n` (none with one
/// table).
pub(super) fn sync_axes_of(
    rec: &Recording,
    dofs: &[usize],
    skip: usize,
    n: usize,
) -> Vec<(String, SyncMetrics)> {
    if rec.tables.len() >= 2 {
        dofs.iter()
            .map(|&j| {
                let e = sync_error(rec, j, skip, n);
                (
                    Dof::ALL[j].name().to_string(),
                    SyncMetrics {
                        rms_m: rms(&e),
                        max_m: peak_abs(&e),
                    },
                )
            })
            .collect()
    } else {
        Vec::new()
    }
}

/// The worst axis of [`sync_axes_of`].
pub(super) fn worst_sync(axes: &[(String, SyncMetrics)]) -> SyncMetrics {
    SyncMetrics {
        rms_m: axes.iter().map(|(_, s)| s.rms_m).fold(0.0, f64::max),
        max_m: axes.iter().map(|(_, s)| s.max_m).fold(0.0, f64::max),
    }
}

/// One played drive and how well it did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IterationMetrics {
    /// 0: the target played as it is at the first level; then one per update or scaling.
    pub iteration: usize,
    /// Fraction of the full-level target.
    pub level: f64,
    /// One entry per table and iterated axis.
    pub tables: Vec<AxisMetrics>,
    /// Sync error over the iterated axes (worst axis).
    pub sync: SyncMetrics,
    /// Sync error per iterated axis.
    pub sync_axes: Vec<(String, SyncMetrics)>,
    /// Sync RMS per unit level over iteration 0's (1 at iteration 0).
    pub sync_ratio: f64,
    /// The sync criterion met (true without one).
    pub sync_passed: bool,
    /// Every table and axis passed, and the sync criterion.
    pub accepted: bool,
}

/// TRS vs RRS of one table and axis, for the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AxisSpectra {
    /// Table number, 1-based.
    pub table: usize,
    /// Axis name.
    pub axis: String,
    /// One point per period.
    pub points: Vec<TrsPoint>,
}

/// Second central difference of `x`, `(x_{k+1} - 2 x_k + x_{k-1}) / dt^2` (the ends repeated).
pub fn acceleration_of(x: &[f64], dt: f64) -> Vec<f64> {
    Trajectory::from_position(x.to_vec(), dt).acc
}

/// Assess recording `rec` against the target `target` (full level) at `level`, from sample
/// `skip` on: per table and axis in `dofs` the criteria of `acc`. The achieved and the target
/// acceleration are both the second central difference of the displacement (true pose, and the
/// target's displacement times the level), so that the two go through the same operator.
pub fn assess(
    rec: &Recording,
    target: &[DofState],
    dofs: &[usize],
    level: f64,
    skip: usize,
    acc: &Acceptance,
    iteration: usize,
) -> Result<(IterationMetrics, Vec<AxisSpectra>), IterationError> {
    let target_pos = |k: usize, j: usize| target[k].pos[j];
    assess_against(rec, target.len(), &target_pos, dofs, level, skip, acc, iteration)
}

/// [`assess`] against a target given sample by sample: `target_pos(k, j)` is the target's
/// displacement of DOF `j` at sample `k < target_len` (full level). `run` scores its record
/// references with it.
#[allow(clippy::too_many_arguments)]
pub fn assess_against(
    rec: &Recording,
    target_len: usize,
    target_pos: &dyn Fn(usize, usize) -> f64,
    dofs: &[usize],
    level: f64,
    skip: usize,
    acc: &Acceptance,
    iteration: usize,
) -> Result<(IterationMetrics, Vec<AxisSpectra>), IterationError> {
    let dt = rec.dt;
    let n = rec.len().min(target_len);
    if n <= skip + 2 {
        return Err(invalid("the recording is shorter than the samples left out"));
    }
    let periods = log_spaced(acc.period_band_s[0], acc.period_band_s[1], acc.periods.max(2));
    let mut tables = Vec::new();
    let mut spectra = Vec::new();
    for &j in dofs {
        let xt: Vec<f64> = (0..n).map(|k| target_pos(k, j) * level).collect();
        let at = acceleration_of(&xt, dt);
        let rrs = response_spectrum(&at[skip..], dt, &periods, acc.damping)?;
        for (t, table) in rec.tables.iter().enumerate() {
            let x: Vec<f64> = table.pose[..n].iter().map(|p| p[j]).collect();
            let a = acceleration_of(&x, dt);
            let trs = response_spectrum(&a[skip..], dt, &periods, acc.damping)?;
            let cmp = compare_spectra(&trs, &rrs, acc.band)?;
            let dev: Vec<f64> = cmp.points.iter().map(|p| p.ratio - 1.0).collect();
            let psa_max = 100.0 * dev.iter().fold(0.0_f64, |m, d| m.max(d.abs()));
            let psa_rms = 100.0 * rms(&dev);
            let ea: Vec<f64> = a[skip..].iter().zip(&at[skip..]).map(|(p, q)| p - q).collect();
            let ex: Vec<f64> = x[skip..].iter().zip(&xt[skip..]).map(|(p, q)| p - q).collect();
            let acc_rms = 100.0 * rms(&ea) / rms(&at[skip..]);
            let acc_peak = 100.0 * (peak_abs(&a[skip..]) - peak_abs(&at[skip..])) / peak_abs(&at[skip..]);
            let disp_rms = rms(&ex);
            let disp_pct = 100.0 * disp_rms / rms(&xt[skip..]);
            let th = match acc.target {
                TargetKind::Acceleration => acc_rms,
                TargetKind::Displacement => disp_pct,
            };
            let passed = cmp.fraction_outside == 0.0
                && psa_max <= acc.psa_error_max_pct
                && psa_rms <= acc.psa_error_rms_pct
                && th <= acc.rms_error_pct;
            tables.push(AxisMetrics {
                table: t + 1,
                axis: Dof::ALL[j].name().to_string(),
                psa_error_max_pct: psa_max,
                psa_error_rms_pct: psa_rms,
                acc_rms_error_pct: acc_rms,
                acc_peak_error_pct: acc_peak,
                disp_rms_error_m: disp_rms,
                disp_rms_error_pct: disp_pct,
                trs_outside_fraction: cmp.fraction_outside,
                passed,
            });
            spectra.push(AxisSpectra {
                table: t + 1,
                axis: Dof::ALL[j].name().to_string(),
                points: cmp.points,
            });
        }
    }
    let sync_axes = sync_axes_of(rec, dofs, skip, n);
    let sync = worst_sync(&sync_axes);
    let accepted = tables.iter().all(|m| m.passed);
    Ok((
        IterationMetrics {
            iteration,
            level,
            tables,
            sync,
            sync_axes,
            sync_ratio: 1.0,
            sync_passed: true,
            accepted,
        },
        spectra,
    ))
}
