//! The closed-loop FRF of each iterated axis, measured with common and differential multisines.

use realfft::num_complex::Complex64;
use serde::Serialize;

use crate::analysis::metrics::peak_abs;
use crate::control::closed_loop::ClosedLoopSetup;
use crate::control::dof_state::DofState;
use crate::experiment::drive_check::{self, DriveLimits};
use crate::experiment::recording::Recording;
use crate::experiment::rig::{TestRig, map_tests};
use crate::signals::trajectory::Trajectory;
use crate::types::{Dof, DofVec};

use super::drive::{TableDrives, play_drives};
use super::multisine::{Multisine, MultisineParams, periodic_frf};
use super::{IterationError, invalid};

/// The closed-loop FRF of one axis in common/differential coordinates.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AxisFrf {
    /// DOF index.
    pub dof: usize,
    /// Line frequencies, Hz.
    pub freq_hz: Vec<f64>,
    /// `h[k][o][i]`: output coordinate `o` (0 common, 1 differential) per unit drive in input
    /// coordinate `i`. With one table only `[0][0]` is measured (`[1][1]` is 1, the rest 0).
    #[serde(skip)]
    pub h: Vec<[[Complex64; 2]; 2]>,
    /// Coherence of the common output under the common excitation and of the differential
    /// output under the differential one.
    pub coherence: Vec<[f64; 2]>,
    /// Peak of the common and differential excitation, m (rad).
    pub excitation_peak: [f64; 2],
    /// Coordinates measured: 1 (one table) or 2.
    pub coordinates: usize,
}

impl AxisFrf {
    /// `H` and the coherences at `f` (linear interpolation between lines; the first line below
    /// it); None above the last line.
    pub fn at(&self, f: f64) -> Option<([[Complex64; 2]; 2], [f64; 2])> {
        let last = *self.freq_hz.last()?;
        if f > last {
            return None;
        }
        let j = self.freq_hz.partition_point(|&x| x < f);
        if j == 0 {
            return Some((self.h[0], self.coherence[0]));
        }
        let (f0, f1) = (self.freq_hz[j - 1], self.freq_hz[j]);
        let w = (f - f0) / (f1 - f0);
        let mut h = [[Complex64::new(0.0, 0.0); 2]; 2];
        for (o, row) in h.iter_mut().enumerate() {
            for (i, v) in row.iter_mut().enumerate() {
                *v = self.h[j - 1][o][i] * (1.0 - w) + self.h[j][o][i] * w;
            }
        }
        let c = [0, 1].map(|i| self.coherence[j - 1][i] * (1.0 - w) + self.coherence[j][i] * w);
        Some((h, c))
    }
}

/// An FRF test's result: axis, coordinate, excitation scale, common and differential output.
type FrfTestRun = Result<(usize, usize, f64, [Vec<f64>; 2]), IterationError>;

/// `(y_1 + y_2) / 2` and `(y_1 - y_2) / 2` of `dof` (one table: its pose and zero).
fn coordinates(rec: &Recording, dof: usize) -> [Vec<f64>; 2] {
    let y = |t: usize| rec.tables[t].pose.iter().map(|p| p[dof]).collect::<Vec<f64>>();
    if rec.tables.len() < 2 {
        let y0 = y(0);
        let zero = vec![0.0; y0.len()];
        return [y0, zero];
    }
    let (a, b) = (y(0), y(1));
    [
        a.iter().zip(&b).map(|(p, q)| 0.5 * (p + q)).collect(),
        a.iter().zip(&b).map(|(p, q)| 0.5 * (p - q)).collect(),
    ]
}

/// Measure the closed-loop FRF of every axis in `dofs` (module doc): per axis a common and,
/// with two tables, a differential multisine test; the excitation is scaled to `p.level` of
/// `target`'s peak displacement and acceleration on that axis, the differential one also to a
/// quarter of `sync_limit`, and fitted within the table's `limits` (85 %) when it exceeds them.
pub fn measure_frf(
    rig: &dyn TestRig,
    setup: &ClosedLoopSetup,
    target: &[DofState],
    dofs: &[usize],
    limits: &DriveLimits,
    sync_limit: &DofVec,
    p: &MultisineParams,
) -> Result<Vec<AxisFrf>, IterationError> {
    let n_tables = rig.num_tables();
    if !(1..=2).contains(&n_tables) {
        return Err(invalid(format!(
            "iteration drives one or two tables; the rig has {n_tables}"
        )));
    }
    let dt = rig.period();
    let ms = Multisine::design(p, dt)?;
    let lead = (0.5 / dt).round() as usize;
    let unit = ms.signal(p.periods, lead);
    let unit_tr = Trajectory::from_position(unit.clone(), dt);
    let (u_peak, a_peak) = (peak_abs(&unit_tr.pos), peak_abs(&unit_tr.acc));
    let period = ms.period();
    let start = ms.first_measured(lead);
    let coords = if n_tables == 2 { 2 } else { 1 };
    // One test per axis and coordinate.
    let tests: Vec<(usize, usize, f64)> = dofs
        .iter()
        .flat_map(|&j| {
            let x_peak = peak_abs(&target.iter().map(|s| s.pos[j]).collect::<Vec<_>>());
            let acc = Trajectory::from_position(target.iter().map(|s| s.pos[j]).collect(), dt).acc;
            let common = (p.level * x_peak / u_peak).min(p.level * peak_abs(&acc) / a_peak);
            let differential = common.min(0.25 * sync_limit[j] / u_peak);
            let mut out = vec![(j, 0, common)];
            if coords == 2 {
                out.push((j, 1, differential));
            }
            out
        })
        .collect();
    let runs: Vec<FrfTestRun> = map_tests(rig, &tests, |&(j, c, scale)| {
        if !(scale.is_finite() && scale > 0.0) {
            return Err(invalid(format!(
                "axis {}: the target does not move, so there is nothing to iterate",
                Dof::ALL[j].name()
            )));
        }
        let signs: [f64; 2] = if c == 0 { [1.0, 1.0] } else { [1.0, -1.0] };
        let mut drives = TableDrives {
            dt,
            tables: (0..n_tables)
                .map(|t| {
                    unit.iter()
                        .map(|&u| {
                            let mut v = DofVec::zeros();
                            v[j] = signs[t] * scale * u;
                            v
                        })
                        .collect()
                })
                .collect(),
        };
        let what = format!(
            "FRF {} excitation on {}",
            if c == 0 { "common" } else { "differential" },
            Dof::ALL[j].name()
        );
        let mut scale = scale;
        if j < 3 {
            let fits = (0..n_tables)
                .map(|t| {
                    let tr = drives.trajectory(t, j);
                    drive_check::fit_scale(&[(j, &tr)], limits).0
                })
                .fold(1.0_f64, f64::min);
            if fits < 1.0 {
                drives = drives.scaled(0.85 * fits);
                scale *= 0.85 * fits;
            }
            drives.check(&[j], limits, &what)?;
        }
        let run = play_drives(rig, setup, &drives, 0, &what)?;
        Ok((j, c, scale, coordinates(&run.recording, j)))
    });
    let mut out: Vec<AxisFrf> = Vec::new();
    for r in runs {
        let (j, c, scale, y) = r?;
        let u: Vec<f64> = period.iter().map(|v| v * scale).collect();
        let (hc, gc) = periodic_frf(&u, &y[0], start, &ms, p.periods);
        let (hd, gd) = periodic_frf(&u, &y[1], start, &ms, p.periods);
        let entry = match out.iter_mut().find(|a| a.dof == j) {
            Some(e) => e,
            None => {
                let df = 1.0 / (ms.period_samples as f64 * dt);
                let one = Complex64::new(1.0, 0.0);
                let zero = Complex64::new(0.0, 0.0);
                out.push(AxisFrf {
                    dof: j,
                    freq_hz: ms.lines.iter().map(|&l| l as f64 * df).collect(),
                    h: vec![[[zero, zero], [zero, one]]; ms.lines.len()],
                    coherence: vec![[0.0, 1.0]; ms.lines.len()],
                    excitation_peak: [0.0; 2],
                    coordinates: coords,
                });
                out.last_mut().ok_or_else(|| invalid("internal: no FRF entry"))?
            }
        };
        entry.excitation_peak[c] = scale * u_peak;
        for k in 0..entry.h.len() {
            entry.h[k][0][c] = hc[k];
            if coords == 2 {
                entry.h[k][1][c] = hd[k];
            }
            entry.coherence[k][c] = if c == 0 { gc[k] } else { gd[k] };
        }
    }
    Ok(out)
}
