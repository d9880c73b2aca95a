//! The valve bench: the test function of a servo-valve amplifier, as a procedure sees it.
//!
//! A three-stage valve's amplifier can play a test signal on its own valve at a high rate and
//! record the main-spool response, without the table controller in the loop. One call of
//! [`ValveBench::run_test`] is one such test on one valve:
//!
//! ```text
//!  tuning ─► amplifier of valve (table, actuator)
//!  from rest: zero command for `settle_s` ─► rest reading (opening, spool-loop error)
//!  then `samples` sample periods of the waveform ─► opening at the end of each period
//! ```
//!
//! The tuning procedure (`experiment::valve_tuning`) is written once against this trait; the
//! bench behind it is the simulated valve (`hydraulics::SimulatedValveBench`, the realised
//! valve parameters with their spreads and null biases) or a plant behind the I/O link
//! (`shaketable_rt::NetworkPlant`, whose server runs the test on its own valves).
//!
//! Units: seconds, hertz, and the valve's normalised command and opening (full opening = 1).

use crate::io::ValveTuning;
use crate::validate::param::ParamError;

/// Most samples one bench test records.
pub const MAX_BENCH_SAMPLES: usize = 1_000_000;
/// Longest bench test (settle plus recording), s.
pub const MAX_BENCH_DURATION_S: f64 = 60.0;
/// Shortest bench sample period, s (1 MHz).
pub const MIN_BENCH_SAMPLE_PERIOD_S: f64 = 1e-6;
/// Longest bench sample period, s.
pub const MAX_BENCH_SAMPLE_PERIOD_S: f64 = 0.01;

/// Where a valve sits: its table and its actuator (0-based, the order of `types::ACT_NAMES`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ValveId {
    /// Table, 0-based.
    pub table: usize,
    /// Actuator of the table, 0-based.
    pub actuator: usize,
}

/// The command a bench test plays after the settle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BenchWaveform {
    /// Zero command (the rest reading, then the valve at rest).
    Zero,
    /// A step of `amplitude` at the end of the settle, held.
    Step {
        /// Normalised command, in [-1, 1].
        amplitude: f64,
    },
    /// `amplitude sin(2 pi f t)` from the end of the settle (t = 0).
    Sine {
        /// Normalised command, in (0, 1].
        amplitude: f64,
        /// Frequency, Hz (at most half the sampling rate).
        frequency_hz: f64,
    },
}

impl BenchWaveform {
    /// The command held over sample `k` (from `k ts` to `(k + 1) ts` after the settle): the
    /// step's amplitude, or the sine at the middle of the sample, so that the hold adds no
    /// half-sample lag.
    pub fn command(&self, k: usize, ts: f64) -> f64 {
        match *self {
            Self::Zero => 0.0,
            Self::Step { amplitude } => amplitude,
            Self::Sine {
                amplitude,
                frequency_hz,
            } => {
                let w = std::f64::consts::TAU * frequency_hz;
                let t_mid = (k as f64 + 0.5) * ts;
                amplitude * (w * t_mid).sin()
            }
        }
    }
}

/// One bench test on one valve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BenchTest {
    /// The valve.
    pub valve: ValveId,
    /// The amplifier settings the test runs with (the valve's installed tuning is not changed).
    pub tuning: ValveTuning,
    /// Sample period of the recording (the command is held over each period), s.
    pub sample_period: f64,
    /// Zero command from rest before the waveform, s (rounded to whole sample periods).
    pub settle_s: f64,
    /// The command after the settle.
    pub waveform: BenchWaveform,
    /// Number of samples recorded after the settle.
    pub samples: usize,
}

impl BenchTest {
    /// Sample periods of the settle.
    pub fn settle_periods(&self) -> usize {
        crate::limits::periods_in(self.settle_s, self.sample_period)
    }

    /// Duration of the test (settle and recording), s.
    pub fn duration_s(&self) -> f64 {
        (self.settle_periods() + self.samples) as f64 * self.sample_period
    }

    /// Check every field (the valve itself is the bench's to check).
    pub fn validate(&self) -> Result<(), BenchError> {
        let bad = |field: &'static str, value: f64, reason: &'static str| {
            Err(BenchError::InvalidTest { field, value, reason })
        };
        let ts = self.sample_period;
        if !(ts.is_finite() && (MIN_BENCH_SAMPLE_PERIOD_S..=MAX_BENCH_SAMPLE_PERIOD_S).contains(&ts)) {
            return bad("sample_period", ts, "must be 1e-6 to 0.01 s");
        }
        if !(self.settle_s.is_finite() && self.settle_s >= 0.0) {
            return bad("settle_s", self.settle_s, "must be finite and >= 0");
        }
        if self.samples > MAX_BENCH_SAMPLES {
            return bad("samples", self.samples as f64, "at most 1000000 samples a test");
        }
        if self.settle_s > MAX_BENCH_DURATION_S || self.duration_s() > MAX_BENCH_DURATION_S {
            return bad(
                "samples",
                self.samples as f64,
                "the test (settle and recording) is over 60 s",
            );
        }
        match self.waveform {
            BenchWaveform::Zero => {}
            BenchWaveform::Step { amplitude } => {
                if !(amplitude.is_finite() && amplitude.abs() <= 1.0) {
                    return bad("amplitude", amplitude, "must be in [-1, 1]");
                }
            }
            BenchWaveform::Sine {
                amplitude,
                frequency_hz,
            } => {
                if !(amplitude.is_finite() && amplitude > 0.0 && amplitude <= 1.0) {
                    return bad("amplitude", amplitude, "must be in (0, 1]");
                }
                if !(frequency_hz.is_finite() && frequency_hz > 0.0 && frequency_hz * ts <= 0.5) {
                    return bad(
                        "frequency_hz",
                        frequency_hz,
                        "must be > 0 and at most half the sampling rate",
                    );
                }
            }
        }
        self.tuning
            .validate()
            .map_err(|e| BenchError::Tuning(e.within("tuning")))
    }
}

/// What a bench test recorded.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BenchRecord {
    /// Hydraulic opening at the end of the settle, normalised.
    pub rest_opening: f64,
    /// Spool-loop error at the end of the settle: main-spool position (LVDT) minus the
    /// tuning's main offset, normalised.
    pub rest_loop_error: f64,
    /// Hydraulic opening at the end of each sample period after the settle, normalised.
    pub openings: Vec<f64>,
}

/// Why a bench test or query gave no result.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BenchError {
    /// The bench has no such valve.
    #[error(
        "no valve {} on table {}: the bench has {tables} tables of {valves} valves",
        .valve.actuator, .valve.table
    )]
    NoValve {
        /// The valve asked for.
        valve: ValveId,
        /// Tables of the bench.
        tables: usize,
        /// Valves per table.
        valves: usize,
    },
    /// A field of the test is out of range.
    #[error("bench test: `{field}` = {}: {reason}", crate::limits::num(*value))]
    InvalidTest {
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What it must satisfy.
        reason: &'static str,
    },
    /// The tuning is not one the valve accepts.
    #[error("{0}")]
    Tuning(ParamError),
    /// The bench refused the test (e.g. the table is under control, or the plant has no bench).
    #[error("the valve bench refused: {0}")]
    Refused(String),
    /// The bench could not be reached or stopped answering.
    #[error("the valve bench did not answer: {0}")]
    Link(String),
}

/// A valve bench (module documentation): the test function of every valve of a rig.
pub trait ValveBench {
    /// Number of tables.
    fn num_tables(&self) -> usize;
    /// Valves per table.
    fn valves_per_table(&self) -> usize;
    /// The tuning installed in the valve's amplifier.
    fn installed_tuning(&mut self, valve: ValveId) -> Result<ValveTuning, BenchError>;
    /// Run one test (from rest, whatever ran before).
    fn run_test(&mut self, test: &BenchTest) -> Result<BenchRecord, BenchError>;

    /// [`BenchError::NoValve`] unless the bench has `valve`.
    fn check_valve(&self, valve: ValveId) -> Result<(), BenchError> {
        let (tables, valves) = (self.num_tables(), self.valves_per_table());
        if valve.table < tables && valve.actuator < valves {
            Ok(())
        } else {
            Err(BenchError::NoValve {
                valve,
                tables,
                valves,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn test() -> BenchTest {
        BenchTest {
            valve: ValveId {
                table: 0,
                actuator: 0,
            },
            tuning: ValveTuning::tuned(),
            sample_period: 1e-4,
            settle_s: 0.1,
            waveform: BenchWaveform::Sine {
                amplitude: 0.05,
                frequency_hz: 10.0,
            },
            samples: 7000,
        }
    }

    #[test]
    fn a_sine_is_sampled_at_the_middle_of_each_period() {
        let w = test().waveform;
        let c = w.command(0, 1e-4);
        assert!((c - 0.05 * (std::f64::consts::TAU * 10.0 * 0.5e-4).sin()).abs() < 1e-18);
        assert_eq!(BenchWaveform::Step { amplitude: 0.1 }.command(99, 1e-4), 0.1);
        assert_eq!(test().settle_periods(), 1000);
        assert!((test().duration_s() - 0.8).abs() < 1e-12);
    }

    #[test]
    fn each_bad_field_is_named() {
        assert_eq!(test().validate(), Ok(()));
        let field = |t: BenchTest| match t.validate() {
            Err(BenchError::InvalidTest { field, .. }) => field,
            other => panic!("{other:?}"),
        };
        assert_eq!(
            field(BenchTest {
                sample_period: f64::NAN,
                ..test()
            }),
            "sample_period"
        );
        assert_eq!(
            field(BenchTest {
                settle_s: -1.0,
                ..test()
            }),
            "settle_s"
        );
        assert_eq!(
            field(BenchTest {
                samples: MAX_BENCH_SAMPLES + 1,
                ..test()
            }),
            "samples"
        );
        assert_eq!(
            field(BenchTest {
                waveform: BenchWaveform::Sine {
                    amplitude: 0.05,
                    frequency_hz: 6000.0
                },
                ..test()
            }),
            "frequency_hz"
        );
        assert_eq!(
            field(BenchTest {
                waveform: BenchWaveform::Step { amplitude: 1.5 },
                ..test()
            }),
            "amplitude"
        );
        let mut t = test();
        t.tuning.displacement_gain = 0.0;
        assert!(matches!(t.validate(), Err(BenchError::Tuning(e)) if e.field == "tuning.displacement_gain"));
    }
}
