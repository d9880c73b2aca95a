//! The simulated valve bench: [`ThreeStageValve`] with each valve's own parameters (spreads and
//! null biases included) behind the [`ValveBench`] contract.
//!
//! A test builds the valve with the test's tuning, at rest, holds zero command for the settle
//! (whole sample periods), reads the rest opening and the spool-loop error, then plays the
//! waveform one sample period at a time (RK4 sub-stepped at most `substep` inside each period).

use crate::io::ValveTuning;
use crate::io::valve_bench::{BenchError, BenchRecord, BenchTest, ValveBench, ValveId};
use crate::validate::param::{ParamError, positive};

use super::{ThreeStageValve, ValveParams};

/// RK4 step of the simulated bench, s (4 steps per 1e-4 s sample).
pub const BENCH_SUBSTEP_S: f64 = 2.5e-5;

/// Simulated valves on a bench, `valves[table][actuator]`.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulatedValveBench {
    valves: Vec<Vec<ValveParams>>,
    substep: f64,
}

impl SimulatedValveBench {
    /// A bench of `valves[table][actuator]` (every table with the same number of valves),
    /// integrated with RK4 steps of at most `substep` s.
    pub fn try_new(valves: Vec<Vec<ValveParams>>, substep: f64) -> Result<Self, ParamError> {
        positive("substep", substep)?;
        if valves.is_empty() {
            return Err(ParamError {
                field: "valves".into(),
                value: 0.0,
                reason: "a bench needs at least one table of valves",
            });
        }
        let per_table = valves[0].len();
        for (t, table) in valves.iter().enumerate() {
            if table.len() != per_table || per_table == 0 {
                return Err(ParamError {
                    field: format!("valves[{t}]"),
                    value: table.len() as f64,
                    reason: "every table needs the same number (>= 1) of valves",
                });
            }
            for (i, v) in table.iter().enumerate() {
                v.validate().map_err(|e| e.within(&format!("valves[{t}][{i}]")))?;
            }
        }
        Ok(Self { valves, substep })
    }

    /// A bench of one valve (table 0, actuator 0).
    pub fn single(valve: ValveParams, substep: f64) -> Result<Self, ParamError> {
        Self::try_new(vec![vec![valve]], substep)
    }

    /// The parameters of `valve`.
    pub fn params(&self, valve: ValveId) -> Result<&ValveParams, BenchError> {
        self.check_valve(valve)?;
        Ok(&self.valves[valve.table][valve.actuator])
    }
}

impl ValveBench for SimulatedValveBench {
    fn num_tables(&self) -> usize {
        self.valves.len()
    }

    fn valves_per_table(&self) -> usize {
        self.valves.first().map_or(0, Vec::len)
    }

    fn installed_tuning(&mut self, valve: ValveId) -> Result<ValveTuning, BenchError> {
        Ok(self.params(valve)?.tuning)
    }

    fn run_test(&mut self, test: &BenchTest) -> Result<BenchRecord, BenchError> {
        test.validate()?;
        let mut p = *self.params(test.valve)?;
        p.tuning = test.tuning;
        let mut valve = ThreeStageValve::try_new(p, self.substep).map_err(BenchError::Tuning)?;
        let ts = test.sample_period;
        for _ in 0..test.settle_periods() {
            valve.step(0.0, ts);
        }
        let rest_opening = valve.opening();
        let rest_loop_error = valve.spool() - test.tuning.main_offset;
        let openings = (0..test.samples)
            .map(|k| {
                valve.step(test.waveform.command(k, ts), ts);
                valve.opening()
            })
            .collect();
        Ok(BenchRecord {
            rest_opening,
            rest_loop_error,
            openings,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::valve_bench::BenchWaveform;

    #[test]
    fn the_rest_reading_shows_the_null_biases_and_the_step_settles() {
        let mut p = ValveParams::vertical();
        p.main_null_bias = 0.002;
        p.tuning = ValveTuning::untuned();
        let mut bench = SimulatedValveBench::single(p, BENCH_SUBSTEP_S).unwrap();
        let valve = ValveId {
            table: 0,
            actuator: 0,
        };
        let r = bench
            .run_test(&BenchTest {
                valve,
                tuning: p.tuning,
                sample_period: 1e-4,
                settle_s: 0.1,
                waveform: BenchWaveform::Step { amplitude: 0.1 },
                samples: 500,
            })
            .unwrap();
        // No pilot bias: the loop holds the spool at 0, the opening is the main null bias.
        assert!((r.rest_opening - 0.002).abs() < 1e-9, "{r:?}");
        assert!(r.rest_loop_error.abs() < 1e-9);
        assert!((r.openings[499] - 0.102).abs() < 1e-4);
        assert_eq!(bench.installed_tuning(valve), Ok(ValveTuning::untuned()));
        assert!(matches!(
            bench.installed_tuning(ValveId {
                table: 1,
                actuator: 0
            }),
            Err(BenchError::NoValve {
                tables: 1,
                valves: 1,
                ..
            })
        ));
    }

    #[test]
    fn a_bench_needs_valves_of_one_count_per_table() {
        let v = ValveParams::horizontal();
        assert!(SimulatedValveBench::try_new(vec![vec![v; 2], vec![v]], BENCH_SUBSTEP_S).is_err());
        assert!(SimulatedValveBench::try_new(vec![vec![v]], 0.0).is_err());
        let mut bad = v;
        bad.pilot_time_constant = -1.0;
        let e = SimulatedValveBench::single(bad, BENCH_SUBSTEP_S).unwrap_err();
        assert_eq!(e.field, "valves[0][0].pilot_time_constant");
    }
}
