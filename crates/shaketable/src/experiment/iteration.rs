//! Offline drive iteration: the tables are driven until they reproduce the target motion.
//!
//! A shaking table under its displacement loop does not reproduce its reference: the loop's
//! closed-loop frequency response `H(f)` (gain and lag rising with frequency, oil-column
//! resonance, specimen) shapes what the table does, and two tables of different real valve
//! flow gains do it differently (the sync error). The drive is therefore iterated offline:
//!
//! ```text
//!   d_{k+1} = d_k + alpha W(f) H_reg^-1(f) (r - y_k)          (per frequency, per axis)
//! ```
//!
//! with `r` the target (the reference's motion, the same on every table), `y_k` what the
//! tables did with the drive `d_k`, `alpha` the relaxation and `W` the coherence weight. Two
//! tables are iterated in common and differential coordinates, `c = (q_1 + q_2) / 2` and
//! `delta = (q_1 - q_2) / 2`, so that the tracking error (common) and the sync error
//! (differential) fall together: `H` is the 2 x 2 matrix from `(d_c, d_delta)` to
//! `(y_c, y_delta)` per frequency, measured with a common (both tables the same) and a
//! differential (opposite) excitation.
//!
//! **FRF** ([`measure_frf`]): a periodic multisine of `N` samples per period (lines `k / (N T)`
//! between `f_min` and `f_max`, amplitude `~ 1/f`, i.e. flat velocity, Schroeder phases
//! `phi_k = -pi k (k - 1) / K`), played faded in over one period, one period left for the
//! transient, `P` measured periods and a fade-out period, on one axis at a time. The measured
//! periods hold an integer number of periods of every line, so their DFT has no leakage:
//! `H(f_k) = mean_p Y_p(f_k) / U(f_k)` (rectangular window), and the coherence of each output,
//! with an input that is the same in every period, is
//! `gamma^2(f_k) = |sum_p Y_p|^2 / (P sum_p |Y_p|^2)` (1 without noise; the H1 coherence of
//! [`crate::analysis::frf`] with identical input segments). The excitation is at a reduced
//! level: its peak displacement and acceleration are at most `frf_level` times the target's; the
//! differential excitation is also held to a quarter of the interlock's sync-error limit.
//!
//! **Update** ([`drive_update`]): the error of each table on the axis is taken to common and
//! differential coordinates and transformed (real FFT, zero-padded to a power of two); at every
//! bin `H` is interpolated between the measured lines (the first line's value below it, no
//! update above the last line nor at DC) and inverted regularised:
//! `H_reg^-1 = (H^H H + mu I)^-1 H^H`, `mu = 1 / (4 g_max^2)`, whose gain along each singular
//! direction, `sigma / (sigma^2 + mu)`, is at most `g_max` (bounded where `|H|` is small) and
//! within `mu / sigma^2` of `1 / sigma` where it is not. `W = min_j gamma_j^2` where every
//! coherence is at least `min_coherence`, 0 elsewhere. For a linear plant whose `H` is measured
//! exactly the error at each bin falls by `|1 - alpha W sigma^2 / (sigma^2 + mu)|` per
//! iteration (tested).
//!
//! **Levels** ([`iterate`]): iteration 0 plays the target itself at the first level; the drive
//! is iterated at that level, scaled by the ratio of the levels, iterated again at the next,
//! until every table and axis passes the acceptance ([`Acceptance`]) or the iterations per
//! level are spent. Every drive is checked against the table's limits
//! ([`crate::experiment::drive_check`]) before it is played.

use crate::control::reference_samples::ReferenceSamples;
use std::sync::Arc;

use realfft::RealFftPlanner;
use realfft::num_complex::Complex64;
use serde::Serialize;

use crate::analysis::AnalysisError;
use crate::analysis::metrics::{peak_abs, rms};
use crate::analysis::spectrum::{log_spaced, response_spectrum};
use crate::analysis::trs::{ToleranceBand, TrsPoint, compare_spectra};
use crate::control::closed_loop::ClosedLoopSetup;
use crate::control::dof_state::DofState;
use crate::signals::trajectory::Trajectory;
use crate::types::{Dof, DofVec, N_DOF};

use super::drive_check::{self, DriveLimitError, DriveLimits};
use super::recording::Recording;
use super::rig::{RigRun, RigTest, TestRig, map_tests};
use super::runner::RunError;

/// Errors of the drive iteration.
#[derive(Debug, thiserror::Error)]
pub enum IterationError {
    /// A parameter out of range, or a rig the iteration cannot drive.
    #[error("drive iteration: {0}")]
    Invalid(String),
    /// A test could not be played.
    #[error("{what}: {source}")]
    Run {
        what: String,
        #[source]
        source: RunError,
    },
    /// The interlock tripped during a test.
    #[error("{what}: the interlock tripped ({trip})")]
    Tripped { what: String, trip: String },
    /// A drive exceeds the table's limits.
    #[error("{what}: table {table}: {source}")]
    Limits {
        what: String,
        table: usize,
        #[source]
        source: DriveLimitError,
    },
    /// A metric could not be formed.
    #[error("acceptance: {0}")]
    Analysis(#[from] AnalysisError),
}

fn invalid(reason: impl Into<String>) -> IterationError {
    IterationError::Invalid(reason.into())
}

/// The periodic excitation of the FRF measurement.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MultisineParams {
    /// Samples per period `N` (the frequency resolution is `1 / (N T)`).
    pub period_samples: usize,
    /// Measured periods `P` (at least 2, for the coherence).
    pub periods: usize,
    /// Lowest line, Hz (at least the first bin).
    pub f_min_hz: f64,
    /// Highest line, Hz (below the Nyquist frequency).
    pub f_max_hz: f64,
    /// Peak displacement and acceleration of the common excitation as a fraction of the
    /// target's, in (0, 1].
    pub level: f64,
}

impl Default for MultisineParams {
    /// 4096 samples a period (0.244 Hz at 1 kHz), 4 measured periods, 0.2-40 Hz, 25 % level.
    fn default() -> Self {
        Self {
            period_samples: 4096,
            periods: 4,
            f_min_hz: 0.2,
            f_max_hz: 40.0,
            level: 0.25,
        }
    }
}

/// A multisine: `u(n) = sum_k A_k cos(2 pi l_k n / N + phi_k)`, periodic in `N` samples.
#[derive(Debug, Clone, PartialEq)]
pub struct Multisine {
    /// Samples per period.
    pub period_samples: usize,
    /// DFT bins `l_k` of the lines.
    pub lines: Vec<usize>,
    /// Amplitudes `A_k = l_1 / l_k` (flat velocity), before scaling.
    pub amplitude: Vec<f64>,
    /// Schroeder phases `phi_k = -pi k (k - 1) / K`, k = 1..K.
    pub phase: Vec<f64>,
}

impl Multisine {
    /// The lines of `p` at period `dt`.
    pub fn design(p: &MultisineParams, dt: f64) -> Result<Self, IterationError> {
        let n = p.period_samples;
        if n < 16 || !n.is_power_of_two() {
            return Err(invalid(format!(
                "the multisine period of {n} samples is not a power of two of at least 16"
            )));
        }
        let df = 1.0 / (n as f64 * dt);
        let first = ((p.f_min_hz / df).ceil() as usize).max(1);
        let last = ((p.f_max_hz / df).floor() as usize).min(n / 2 - 1);
        if !(p.f_min_hz.is_finite() && p.f_max_hz.is_finite()) || last < first + 1 {
            return Err(invalid(format!(
                "the FRF band {}-{} Hz holds fewer than two lines of {df:.4} Hz",
                p.f_min_hz, p.f_max_hz
            )));
        }
        if p.periods < 2 {
            return Err(invalid("the FRF needs at least 2 measured periods"));
        }
        if !(p.level > 0.0 && p.level <= 1.0) {
            return Err(invalid(format!("the FRF level {} is not in (0, 1]", p.level)));
        }
        let lines: Vec<usize> = (first..=last).collect();
        let count = lines.len() as f64;
        let amplitude = lines.iter().map(|&l| first as f64 / l as f64).collect();
        let phase = (1..=lines.len())
            .map(|k| -std::f64::consts::PI * (k * (k - 1)) as f64 / count)
            .collect();
        Ok(Self {
            period_samples: n,
            lines,
            amplitude,
            phase,
        })
    }

    /// One period, unscaled.
    pub fn period(&self) -> Vec<f64> {
        let n = self.period_samples;
        let w = std::f64::consts::TAU / n as f64;
        (0..n)
            .map(|i| {
                self.lines
                    .iter()
                    .zip(&self.amplitude)
                    .zip(&self.phase)
                    .map(|((&l, a), ph)| a * (w * (l * i % n) as f64 + ph).cos())
                    .sum()
            })
            .collect()
    }

    /// `lead` samples of rest, a raised-cosine fade-in period, `1 + periods` full periods (the
    /// first for the transient) and a fade-out period.
    pub fn signal(&self, periods: usize, lead: usize) -> Vec<f64> {
        let one = self.period();
        let n = self.period_samples;
        let total = periods + 3;
        let mut out = vec![0.0; lead];
        out.reserve(total * n);
        for p in 0..total {
            for (i, &u) in one.iter().enumerate() {
                let x = i as f64 / n as f64;
                let w = if p == 0 {
                    0.5 * (1.0 - (std::f64::consts::PI * x).cos())
                } else if p == total - 1 {
                    0.5 * (1.0 + (std::f64::consts::PI * x).cos())
                } else {
                    1.0
                };
                out.push(w * u);
            }
        }
        out
    }

    /// Index of the first measured sample in [`Multisine::signal`] (after the fade-in and the
    /// transient period).
    pub fn first_measured(&self, lead: usize) -> usize {
        lead + 2 * self.period_samples
    }
}

/// The DFT of `periods` consecutive periods of `y` from `start` at the multisine's lines, one
/// row per period (rectangular window: no leakage on a periodic signal).
fn period_spectra(y: &[f64], start: usize, ms: &Multisine, periods: usize) -> Vec<Vec<Complex64>> {
    let n = ms.period_samples;
    let fft = RealFftPlanner::<f64>::new().plan_fft_forward(n);
    let mut buf = fft.make_input_vec();
    let mut spec = fft.make_output_vec();
    (0..periods)
        .map(|p| {
            let s = start + p * n;
            buf.copy_from_slice(&y[s..s + n]);
            // Lengths match the plan.
            let _ = fft.process(&mut buf, &mut spec);
            ms.lines.iter().map(|&l| spec[l]).collect()
        })
        .collect()
}

/// `H(f_k) = mean_p Y_p / U` and `gamma^2 = |sum_p Y_p|^2 / (P sum_p |Y_p|^2)` at every line.
pub fn periodic_frf(
    u_period: &[f64],
    y: &[f64],
    start: usize,
    ms: &Multisine,
    periods: usize,
) -> (Vec<Complex64>, Vec<f64>) {
    let u = period_spectra(u_period, 0, ms, 1).remove(0);
    let ys = period_spectra(y, start, ms, periods);
    let p = periods as f64;
    (0..ms.lines.len())
        .map(|k| {
            let sum: Complex64 = ys.iter().map(|row| row[k]).sum();
            let power: f64 = ys.iter().map(|row| row[k].norm_sqr()).sum();
            let h = sum / p / u[k];
            let coherence = if power > 0.0 {
                (sum.norm_sqr() / (p * power)).min(1.0)
            } else {
                0.0
            };
            (h, coherence)
        })
        .unzip()
}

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

/// Per-table drive offsets from the common reference ([`crate::control::closed_loop::ClosedLoop::set_table_offsets`]).
pub type TableOffsets = Vec<Arc<[DofVec]>>;

/// An FRF test's result: axis, coordinate, excitation scale, common and differential output.
type FrfTestRun = Result<(usize, usize, f64, [Vec<f64>; 2]), IterationError>;

/// One drive position per controller period per table.
#[derive(Debug, Clone, PartialEq)]
pub struct TableDrives {
    /// Controller period, s.
    pub dt: f64,
    /// `tables[i][k]`: table i's drive at sample k.
    pub tables: Vec<Vec<DofVec>>,
}

impl TableDrives {
    /// Every one of `n_tables` tables plays `pos` scaled by `level`.
    pub fn common(pos: &[DofVec], n_tables: usize, level: f64, dt: f64) -> Self {
        let scaled: Vec<DofVec> = pos.iter().map(|p| p * level).collect();
        Self {
            dt,
            tables: vec![scaled; n_tables],
        }
    }

    /// Samples per table.
    pub fn len(&self) -> usize {
        self.tables.first().map_or(0, Vec::len)
    }

    /// True without samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Every drive scaled by `s`.
    pub fn scaled(&self, s: f64) -> Self {
        Self {
            dt: self.dt,
            tables: self
                .tables
                .iter()
                .map(|t| t.iter().map(|p| p * s).collect())
                .collect(),
        }
    }

    /// Table `t`'s drive on `dof`.
    pub fn axis(&self, t: usize, dof: usize) -> Vec<f64> {
        self.tables[t].iter().map(|p| p[dof]).collect()
    }

    /// Table `t`'s drive on `dof` with velocity and acceleration by central differences.
    pub fn trajectory(&self, t: usize, dof: usize) -> Trajectory {
        Trajectory::from_position(self.axis(t, dof), self.dt)
    }

    /// The common reference (the tables' mean, with central-difference velocity and
    /// acceleration) and, with more than one table, each table's offset from it.
    pub fn split(&self) -> (ReferenceSamples, Option<TableOffsets>) {
        let n = self.len();
        let m = self.tables.len().max(1) as f64;
        let mean: Vec<DofVec> = (0..n)
            .map(|k| self.tables.iter().fold(DofVec::zeros(), |a, t| a + t[k]) / m)
            .collect();
        let dt = self.dt;
        let states: Vec<DofState> = (0..n)
            .map(|k| {
                let prev = mean[k.saturating_sub(1)];
                let next = mean[(k + 1).min(n - 1)];
                let vel = (next - prev) / (((k + 1).min(n - 1) - k.saturating_sub(1)).max(1) as f64 * dt);
                let acc = if k > 0 && k + 1 < n {
                    (next - mean[k] * 2.0 + prev) / (dt * dt)
                } else {
                    DofVec::zeros()
                };
                DofState::new(mean[k], vel, acc)
            })
            .collect();
        let offsets = (self.tables.len() > 1).then(|| {
            self.tables
                .iter()
                .map(|t| t.iter().zip(&mean).map(|(d, c)| d - c).collect::<Vec<_>>().into())
                .collect()
        });
        (ReferenceSamples::from(states), offsets)
    }

    /// Check every table's drive on the translation axes among `dofs` against `limits`.
    pub fn check(&self, dofs: &[usize], limits: &DriveLimits, what: &str) -> Result<(), IterationError> {
        for t in 0..self.tables.len() {
            let trajectories: Vec<(usize, Trajectory)> = dofs
                .iter()
                .filter(|&&j| j < 3)
                .map(|&j| (j, self.trajectory(t, j)))
                .collect();
            let axes: Vec<(usize, &Trajectory)> = trajectories.iter().map(|(j, tr)| (*j, tr)).collect();
            drive_check::check(&axes, limits).map_err(|source| IterationError::Limits {
                what: what.to_string(),
                table: t + 1,
                source,
            })?;
        }
        Ok(())
    }
}

/// Play `drives` with `setup` on `rig`, `skip` samples out of its metrics; a trip is an error.
pub fn play_drives(
    rig: &dyn TestRig,
    setup: &ClosedLoopSetup,
    drives: &TableDrives,
    skip: usize,
    what: &str,
) -> Result<RigRun, IterationError> {
    let (reference, offsets) = drives.split();
    let run = rig
        .play(RigTest {
            table_offsets: offsets.as_deref(),
            ..RigTest::new(setup, &reference, skip)
        })
        .map_err(|source| IterationError::Run {
            what: what.to_string(),
            source,
        })?;
    if let Some(trip) = &run.trip {
        return Err(IterationError::Tripped {
            what: what.to_string(),
            trip: trip.trip.to_string(),
        });
    }
    Ok(run)
}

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

/// Relaxation and regularisation of the drive update.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct UpdateParams {
    /// Relaxation `alpha`, in (0, 1].
    pub relaxation: f64,
    /// Largest gain `g_max` of the regularised inverse (`mu = 1 / (4 g_max^2)`).
    pub max_gain: f64,
    /// Lines whose coherence is below this get no update.
    pub min_coherence: f64,
}

impl Default for UpdateParams {
    /// alpha 0.8, g_max 4, coherence at least 0.5.
    fn default() -> Self {
        Self {
            relaxation: 0.8,
            max_gain: 4.0,
            min_coherence: 0.5,
        }
    }
}

impl UpdateParams {
    fn validate(&self) -> Result<(), IterationError> {
        if !(self.relaxation > 0.0 && self.relaxation <= 1.0) {
            return Err(invalid(format!(
                "relaxation {} is not in (0, 1]",
                self.relaxation
            )));
        }
        if !(self.max_gain.is_finite() && self.max_gain > 0.0) {
            return Err(invalid(format!(
                "the largest inverse gain {} is not positive",
                self.max_gain
            )));
        }
        if !(0.0..=1.0).contains(&self.min_coherence) {
            return Err(invalid(format!(
                "the coherence threshold {} is not in [0, 1]",
                self.min_coherence
            )));
        }
        Ok(())
    }
}

/// `(H^H H + mu I)^-1 H^H` of a 2 x 2 complex matrix (`coords` = 1: the scalar
/// `conj(h) / (|h|^2 + mu)` of `[0][0]`).
pub fn regularised_inverse(h: &[[Complex64; 2]; 2], mu: f64, coords: usize) -> [[Complex64; 2]; 2] {
    let zero = Complex64::new(0.0, 0.0);
    if coords == 1 {
        return [[h[0][0].conj() / (h[0][0].norm_sqr() + mu), zero], [zero, zero]];
    }
    // A = H^H H + mu I.
    let hh = |r: usize, c: usize| h[0][r].conj() * h[0][c] + h[1][r].conj() * h[1][c];
    let a = [[hh(0, 0) + mu, hh(0, 1)], [hh(1, 0), hh(1, 1) + mu]];
    let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    let inv = [[a[1][1] / det, -a[0][1] / det], [-a[1][0] / det, a[0][0] / det]];
    let mut g = [[zero; 2]; 2];
    for (r, row) in g.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            // (A^-1 H^H)[r][c] = sum_m A^-1[r][m] conj(H[c][m]).
            *v = inv[r][0] * h[c][0].conj() + inv[r][1] * h[c][1].conj();
        }
    }
    g
}

/// The drive correction of each table on one axis from its error `errors[t]` (target minus
/// achieved, one value per sample; module doc): `alpha W H_reg^-1` applied per frequency in
/// common/differential coordinates.
pub fn drive_update(
    frf: &AxisFrf,
    errors: &[Vec<f64>],
    dt: f64,
    p: &UpdateParams,
) -> Result<Vec<Vec<f64>>, IterationError> {
    p.validate()?;
    let n = errors.first().map_or(0, Vec::len);
    if n < 2 || errors.iter().any(|e| e.len() != n) || !(1..=2).contains(&errors.len()) {
        return Err(invalid(
            "the errors of one or two tables, of equal length, are needed",
        ));
    }
    let coords = frf.coordinates.min(errors.len());
    let ec: Vec<Vec<f64>> = if errors.len() == 2 {
        vec![
            errors[0]
                .iter()
                .zip(&errors[1])
                .map(|(a, b)| 0.5 * (a + b))
                .collect(),
            errors[0]
                .iter()
                .zip(&errors[1])
                .map(|(a, b)| 0.5 * (a - b))
                .collect(),
        ]
    } else {
        vec![errors[0].clone(), vec![0.0; n]]
    };
    // Zero-padded to a power of two with at least 2 s (or 25 %) of room for the wrap-around.
    let len = (n + ((2.0 / dt) as usize).max(n / 4)).next_power_of_two();
    let mut planner = RealFftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(len);
    let ifft = planner.plan_fft_inverse(len);
    let spectra: Vec<Vec<Complex64>> = ec
        .iter()
        .map(|e| {
            let mut buf = vec![0.0; len];
            buf[..n].copy_from_slice(e);
            let mut spec = fft.make_output_vec();
            let _ = fft.process(&mut buf, &mut spec);
            spec
        })
        .collect();
    let mu = 1.0 / (4.0 * p.max_gain * p.max_gain);
    let bins = len / 2 + 1;
    let zero = Complex64::new(0.0, 0.0);
    let mut out_spec = vec![vec![zero; bins]; 2];
    for m in 1..bins {
        let f = m as f64 / (len as f64 * dt);
        let Some((h, coherence)) = frf.at(f) else { continue };
        let w = coherence[..coords].iter().copied().fold(1.0_f64, f64::min);
        if w < p.min_coherence {
            continue;
        }
        let g = regularised_inverse(&h, mu, coords);
        for (r, out) in out_spec.iter_mut().enumerate().take(coords) {
            out[m] = (g[r][0] * spectra[0][m] + g[r][1] * spectra[1][m]) * (p.relaxation * w);
        }
    }
    let coordinate_corrections: Vec<Vec<f64>> = out_spec
        .into_iter()
        .map(|mut spec| {
            // The inverse of a real signal's spectrum: DC and Nyquist bins real.
            spec[0].im = 0.0;
            spec[bins - 1].im = 0.0;
            let mut buf = vec![0.0; len];
            let _ = ifft.process(&mut spec, &mut buf);
            buf.truncate(n);
            buf.iter_mut().for_each(|v| *v /= len as f64);
            buf
        })
        .collect();
    Ok(if errors.len() == 2 {
        let (c, d) = (&coordinate_corrections[0], &coordinate_corrections[1]);
        vec![
            c.iter().zip(d).map(|(a, b)| a + b).collect(),
            c.iter().zip(d).map(|(a, b)| a - b).collect(),
        ]
    } else {
        vec![coordinate_corrections[0].clone()]
    })
}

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

/// Sync error `q_2 - q_1` of the true poses per iterated axis, samples `skip..n` (none with one
/// table).
fn sync_axes_of(rec: &Recording, dofs: &[usize], skip: usize, n: usize) -> Vec<(String, SyncMetrics)> {
    if rec.tables.len() >= 2 {
        dofs.iter()
            .map(|&j| {
                let e: Vec<f64> = rec.tables[1].pose[skip..n]
                    .iter()
                    .zip(&rec.tables[0].pose[skip..n])
                    .map(|(q2, q1)| q2[j] - q1[j])
                    .collect();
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
fn worst_sync(axes: &[(String, SyncMetrics)]) -> SyncMetrics {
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

/// Everything the iteration is set up with.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IterateParams {
    /// Levels, fractions of the full-level target, in increasing order (e.g. 0.5, 1.0).
    pub levels: Vec<f64>,
    /// Drive updates at most per level.
    pub iterations: usize,
    /// The update.
    pub update: UpdateParams,
    /// The FRF measurement.
    pub frf: MultisineParams,
    /// The acceptance.
    pub acceptance: Acceptance,
    /// Samples left out of the metrics at the start.
    pub skip: usize,
}

/// One played drive: its metrics, spectra, drive and recording.
#[derive(Debug, Clone)]
pub struct PlayedDrive {
    /// Metrics.
    pub metrics: IterationMetrics,
    /// TRS vs RRS per table and axis.
    pub spectra: Vec<AxisSpectra>,
    /// The drive played.
    pub drives: TableDrives,
    /// What the tables did.
    pub recording: Recording,
}

/// What the iteration gives back.
#[derive(Debug, Clone)]
pub struct IterationOutcome {
    /// The measured FRF per axis.
    pub frf: Vec<AxisFrf>,
    /// Metrics of every played drive, in order.
    pub iterations: Vec<IterationMetrics>,
    /// Iteration 0.
    pub first: PlayedDrive,
    /// The last played drive (at the last level reached).
    pub last: PlayedDrive,
    /// The last played drive passed at the last level.
    pub accepted: bool,
    /// Why the iteration ended before the last level's budget or acceptance (a drive that
    /// would exceed the table's limits is not played: the iteration ends with the last one
    /// that fitted).
    pub stopped: Option<String>,
    /// The sync error with the tables held at rest by the same controller for the test's
    /// duration (two or more tables): the part of the sync error that no drive removes
    /// (sensor noise through the controllers, installation offsets). See [`SyncFloor`].
    pub sync_floor: Option<SyncFloor>,
}

/// The sync error at rest, against iteration 0.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SyncFloor {
    /// Sync RMS and maximum at rest, worst iterated axis, m (rad).
    pub at_rest: SyncMetrics,
    /// RMS about the mean at rest, worst iterated axis, m (rad): the part that does not repeat
    /// from test to test (sensor noise through the controllers). A drive can take out the mean
    /// (an offset repeats), not this.
    pub random_rms_m: f64,
    /// `random_rms_m / (iteration 0's sync RMS / its level)`: the smallest sync ratio a drive
    /// can reach at level 1 (the floor does not scale with the level; a smaller
    /// `sync_reduction` target cannot be met at full level).
    pub ratio_at_full_level: f64,
}

/// RMS about the mean of the sync error `q_2 - q_1`, worst of `dofs`, samples `skip..n`.
fn sync_random_rms(rec: &Recording, dofs: &[usize], skip: usize, n: usize) -> f64 {
    dofs.iter()
        .map(|&j| {
            let e: Vec<f64> = rec.tables[1].pose[skip..n]
                .iter()
                .zip(&rec.tables[0].pose[skip..n])
                .map(|(q2, q1)| q2[j] - q1[j])
                .collect();
            let mean = e.iter().sum::<f64>() / e.len().max(1) as f64;
            let centred: Vec<f64> = e.iter().map(|v| v - mean).collect();
            rms(&centred)
        })
        .fold(0.0, f64::max)
}

/// Iterate the drive of `dofs` on `rig` with `setup` until the tables reproduce `target`
/// (module doc); `on_iteration` sees every played drive's metrics as they come.
#[allow(clippy::too_many_arguments)]
pub fn iterate(
    rig: &dyn TestRig,
    setup: &ClosedLoopSetup,
    target: &[DofState],
    dofs: &[usize],
    limits: &DriveLimits,
    sync_limit: &DofVec,
    p: &IterateParams,
    on_iteration: &mut dyn FnMut(&IterationMetrics),
) -> Result<IterationOutcome, IterationError> {
    if p.levels.is_empty()
        || p.levels.iter().any(|l| !(l.is_finite() && *l > 0.0 && *l <= 1.0))
        || p.levels.windows(2).any(|w| w[1] <= w[0])
    {
        return Err(invalid(format!(
            "levels {:?}: increasing fractions of the full level in (0, 1]",
            p.levels
        )));
    }
    if dofs.is_empty() || dofs.iter().any(|&j| j >= N_DOF) {
        return Err(invalid("no axis with a reference to iterate"));
    }
    p.update.validate()?;
    let frf = measure_frf(rig, setup, target, dofs, limits, sync_limit, &p.frf)?;
    let dt = rig.period();
    let n_tables = rig.num_tables();
    let pos: Vec<DofVec> = target.iter().map(|s| s.pos).collect();
    let at_rest = if n_tables >= 2 {
        let rest = TableDrives::common(&pos, n_tables, 0.0, dt);
        let run = play_drives(rig, setup, &rest, p.skip, "the tables at rest (sync floor)")?;
        let n = run.recording.len().min(target.len());
        Some((
            worst_sync(&sync_axes_of(&run.recording, dofs, p.skip, n)),
            sync_random_rms(&run.recording, dofs, p.skip, n),
        ))
    } else {
        None
    };
    let mut played: Vec<IterationMetrics> = Vec::new();
    let mut first: Option<PlayedDrive> = None;
    let mut last: Option<PlayedDrive> = None;
    let mut stopped = None;
    let mut play = |drives: TableDrives,
                    level: f64,
                    played: &mut Vec<IterationMetrics>|
     -> Result<PlayedDrive, IterationError> {
        let k = played.len();
        let what = format!("iteration {k} at level {level}");
        drives.check(dofs, limits, &what)?;
        let run = play_drives(rig, setup, &drives, p.skip, &what)?;
        let (mut metrics, spectra) = assess(&run.recording, target, dofs, level, p.skip, &p.acceptance, k)?;
        if let Some(zero) = played.first() {
            let per_level = |m: &IterationMetrics| m.sync.rms_m / m.level;
            metrics.sync_ratio = per_level(&metrics) / per_level(zero);
        }
        if let Some(limit) = p.acceptance.sync_reduction
            && rig.num_tables() > 1
        {
            metrics.sync_passed = metrics.sync_ratio <= limit;
            metrics.accepted &= metrics.sync_passed;
        }
        on_iteration(&metrics);
        played.push(metrics.clone());
        Ok(PlayedDrive {
            metrics,
            spectra,
            drives,
            recording: run.recording,
        })
    };
    let mut previous_level = p.levels[0];
    'levels: for (li, &level) in p.levels.iter().enumerate() {
        let drives = match &last {
            None => TableDrives::common(&pos, n_tables, level, dt),
            Some(l) => l.drives.scaled(level / previous_level),
        };
        let fits = |d: &TableDrives, what: &str| d.check(dofs, limits, what);
        if last.is_some()
            && let Err(e) = fits(&drives, &format!("the drive scaled to level {level}"))
        {
            stopped = Some(e.to_string());
            break 'levels;
        }
        previous_level = level;
        let mut now = play(drives, level, &mut played)?;
        if first.is_none() {
            first = Some(now.clone());
        }
        for _ in 0..p.iterations {
            if now.metrics.accepted {
                break;
            }
            let mut next = now.drives.clone();
            for &j in dofs {
                let axis = frf
                    .iter()
                    .find(|a| a.dof == j)
                    .ok_or_else(|| invalid("internal: an axis without FRF"))?;
                let errors: Vec<Vec<f64>> = (0..n_tables)
                    .map(|t| {
                        let rec = &now.recording.tables[t].pose;
                        (0..next.len())
                            .map(|k| pos[k][j] * level - rec.get(k).map_or(0.0, |q| q[j]))
                            .collect()
                    })
                    .collect();
                let corrections = drive_update(axis, &errors, dt, &p.update)?;
                for (t, c) in corrections.iter().enumerate() {
                    for (d, v) in next.tables[t].iter_mut().zip(c) {
                        d[j] += v;
                    }
                }
            }
            if let Err(e) = fits(&next, &format!("the update at level {level}")) {
                stopped = Some(e.to_string());
                last = Some(now);
                break 'levels;
            }
            now = play(next, level, &mut played)?;
        }
        let done = li + 1 == p.levels.len();
        last = Some(now);
        if done {
            break;
        }
    }
    let (Some(first), Some(last)) = (first, last) else {
        return Err(invalid("internal: no drive played"));
    };
    let sync_floor = at_rest.map(|(at_rest, random_rms_m)| SyncFloor {
        ratio_at_full_level: random_rms_m / (first.metrics.sync.rms_m / first.metrics.level),
        at_rest,
        random_rms_m,
    });
    Ok(IterationOutcome {
        sync_floor,
        frf,
        accepted: last.metrics.accepted && stopped.is_none(),
        stopped,
        iterations: played,
        first,
        last,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    /// First-order discrete low-pass `y_k = a y_{k-1} + (1 - a) u_{k-1}`, with its FRF in
    /// closed form `H(f) = (1 - a) z^-1 / (1 - a z^-1)`, `z = exp(j 2 pi f T)`.
    fn lowpass(u: &[f64], a: f64) -> Vec<f64> {
        let mut y = vec![0.0; u.len()];
        for k in 1..u.len() {
            y[k] = a * y[k - 1] + (1.0 - a) * u[k - 1];
        }
        y
    }

    fn lowpass_frf(f: f64, a: f64, dt: f64) -> Complex64 {
        let zi = Complex64::from_polar(1.0, -TAU * f * dt);
        zi * (1.0 - a) / (Complex64::new(1.0, 0.0) - zi * a)
    }

    #[test]
    fn a_periodic_multisine_measures_a_known_frf_without_leakage() {
        let dt = 1e-3;
        let p = MultisineParams {
            period_samples: 1024,
            periods: 3,
            f_min_hz: 1.0,
            f_max_hz: 100.0,
            level: 1.0,
        };
        let ms = Multisine::design(&p, dt).unwrap();
        let u = ms.signal(p.periods, 100);
        let a = 0.9;
        let y = lowpass(&u, a);
        let (h, g) = periodic_frf(&ms.period(), &y, ms.first_measured(100), &ms, p.periods);
        let df = 1.0 / (1024.0 * dt);
        for (k, &l) in ms.lines.iter().enumerate() {
            let exact = lowpass_frf(l as f64 * df, a, dt);
            assert!((h[k] - exact).norm() < 1e-9 * exact.norm().max(1e-3), "line {l}");
            assert!((g[k] - 1.0).abs() < 1e-9);
        }
    }

    #[test]
    fn the_regularised_inverse_is_bounded_and_exact_where_the_gain_is_large() {
        let h = [
            [Complex64::new(0.0, 1.0), Complex64::new(0.0, 0.0)],
            [Complex64::new(0.0, 0.0), Complex64::new(1e-4, 0.0)],
        ];
        let g = regularised_inverse(&h, 1.0 / 64.0, 2);
        // Along the strong direction: 1/j within mu.
        assert!((g[0][0] - Complex64::new(0.0, -1.0) / (1.0 + 1.0 / 64.0)).norm() < 1e-12);
        // Along the weak one: at most g_max = 4.
        assert!(g[1][1].norm() <= 4.0);
    }

    #[test]
    fn the_update_converges_at_the_predicted_rate_on_a_linear_plant() {
        // One table, the low-pass as its closed loop, the FRF in closed form at the lines; the
        // target a sum of sines in a window (zero at both ends). Per bin the error falls by
        // |1 - alpha s^2 / (s^2 + mu)|, s = |H|; with the sines well inside the band that is
        // (1 - alpha) to within 2 %.
        let dt = 1e-3;
        let a = 0.95;
        let n = 8192;
        let target: Vec<f64> = (0..n)
            .map(|k| {
                let t = k as f64 * dt;
                let w = (std::f64::consts::PI * k as f64 / n as f64).sin().powi(2);
                w * ((TAU * 2.0 * t).sin() + 0.5 * (TAU * 5.0 * t + 1.0).sin())
            })
            .collect();
        let freq: Vec<f64> = (1..=200).map(|k| k as f64 * 0.25).collect();
        let zero = Complex64::new(0.0, 0.0);
        let frf = AxisFrf {
            dof: 0,
            h: freq
                .iter()
                .map(|&f| [[lowpass_frf(f, a, dt), zero], [zero, Complex64::new(1.0, 0.0)]])
                .collect(),
            coherence: vec![[1.0, 1.0]; freq.len()],
            freq_hz: freq,
            excitation_peak: [1.0, 0.0],
            coordinates: 1,
        };
        let p = UpdateParams {
            relaxation: 0.5,
            max_gain: 100.0,
            min_coherence: 0.5,
        };
        let mut drive = target.clone();
        let mut errors = Vec::new();
        for _ in 0..4 {
            let y = lowpass(&drive, a);
            let e: Vec<f64> = target.iter().zip(&y).map(|(r, q)| r - q).collect();
            errors.push(rms(&e[1000..n - 1000]));
            let c = drive_update(&frf, &[e], dt, &p).unwrap();
            drive.iter_mut().zip(&c[0]).for_each(|(d, v)| *d += v);
        }
        for w in errors.windows(2) {
            let ratio = w[1] / w[0];
            assert!(
                (ratio - 0.5).abs() < 0.02,
                "error ratio {ratio} (errors {errors:?})"
            );
        }
    }

    #[test]
    fn differential_drive_is_split_into_a_common_reference_and_offsets() {
        let mut d = TableDrives::common(&[DofVec::repeat(1.0); 3], 2, 0.5, 1e-3);
        d.tables[1][1][0] = 1.5;
        let (r, o) = d.split();
        let o = o.unwrap();
        assert_eq!(r.state(1).pos[0], 1.0);
        assert_eq!(o[0][1][0], -0.5);
        assert_eq!(o[1][1][0], 0.5);
        assert_eq!(r.state(0).pos[2] + o[1][0][2], 0.5);
    }
}
