//! The real-time pace of a procedure's tests on a rig: [`shaketable::io::Pacer`]
//! over the [`FixedRateLoop`], one loop per test.

use std::ops::ControlFlow;

use shaketable::io::{Pacer, TimingFlags};

use crate::fixed_rate::{FixedRateLoop, LoopConfig};
use crate::timing::TimingSummary;

/// Each test of a rig ticked by a [`FixedRateLoop`] of `config` (real time, or lockstep: as fast
/// as the plant answers); the loop's overrun count goes to the interlock every tick.
#[derive(Debug, Clone)]
pub struct FixedRatePacer {
    config: LoopConfig,
    /// Requests the OS refused (each once).
    pub warnings: Vec<String>,
    /// Timing of the last test's loop.
    pub last_timing: Option<TimingSummary>,
}

impl FixedRatePacer {
    /// A pacer with the loop settings `config` (validated here).
    pub fn new(config: LoopConfig) -> Result<Self, crate::RtError> {
        FixedRateLoop::new(config.clone())?;
        Ok(Self {
            config,
            warnings: Vec::new(),
            last_timing: None,
        })
    }
}

impl Pacer for FixedRatePacer {
    fn pace(&mut self, tick: &mut dyn FnMut(TimingFlags) -> ControlFlow<()>) -> Result<(), String> {
        let mut lp = FixedRateLoop::new(self.config.clone()).map_err(|e| e.to_string())?;
        let report = lp.run(|t| {
            tick(TimingFlags {
                consecutive_overruns: t.consecutive_overruns,
            })
        });
        for w in report.warnings {
            if !self.warnings.contains(&w) {
                self.warnings.push(w);
            }
        }
        self.last_timing = Some(report.timing);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_lockstep_pacer_ticks_until_the_work_breaks() {
        let mut pacer = FixedRatePacer::new(LoopConfig {
            lockstep: true,
            ..LoopConfig::default()
        })
        .unwrap();
        let mut n = 0;
        pacer
            .pace(&mut |_| {
                n += 1;
                if n == 25 {
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            })
            .unwrap();
        assert_eq!(n, 25);
        assert!(pacer.last_timing.is_some());
    }
}
