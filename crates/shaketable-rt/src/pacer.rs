//! The real-time pace of the library's play loop (`shaketable::experiment::play`): the
//! [`FixedRateLoop`] is a [`shaketable::io::Pacer`], one run of the loop per test, its
//! overrun count handed to the interlock every tick ([`TimingFlags`]).

use std::ops::ControlFlow;

use shaketable::io::{Pacer, TimingFlags};

use crate::fixed_rate::FixedRateLoop;

impl Pacer for FixedRateLoop {
    /// One run of the loop (real time, or lockstep: as fast as the plant answers) from fresh
    /// statistics, with the configured priority, CPU pinning and memory lock;
    /// [`FixedRateLoop::report`] then holds the test's timing and every refused request.
    fn pace(&mut self, tick: &mut dyn FnMut(TimingFlags) -> ControlFlow<()>) -> Result<(), String> {
        self.reset_stats();
        self.run(|t| {
            tick(TimingFlags {
                consecutive_overruns: t.consecutive_overruns,
            })
        });
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixed_rate::LoopConfig;

    #[test]
    fn a_lockstep_loop_paces_until_the_work_breaks_and_each_test_starts_afresh() {
        let mut pacer = FixedRateLoop::new(LoopConfig {
            lockstep: true,
            ..LoopConfig::default()
        })
        .unwrap();
        for _test in 0..2 {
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
            assert_eq!(pacer.report().timing.ticks, 25);
        }
    }

    #[test]
    fn the_overruns_in_a_row_reach_the_tick() {
        // A first tick three periods long overruns: the second tick is told so.
        let mut pacer = FixedRateLoop::new(LoopConfig {
            max_ticks: Some(2),
            ..LoopConfig::default()
        })
        .unwrap();
        let mut flags = Vec::with_capacity(2);
        pacer
            .pace(&mut |timing| {
                if flags.is_empty() {
                    std::thread::sleep(std::time::Duration::from_millis(3));
                }
                flags.push(timing.consecutive_overruns);
                ControlFlow::Continue(())
            })
            .unwrap();
        assert_eq!(flags, [0, 1]);
    }
}
