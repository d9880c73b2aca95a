//! Fixed-rate loop on absolute deadlines.
//!
//! ```text
//!   t0 = now + period;  deadline_k = t0 + k * period          (absolute: no drift)
//!   loop { sleep_until(deadline_k); late = now - deadline_k; work(tick); compute = end - wake;
//!          overrun if end > deadline_{k+1} }
//! ```
//!
//! After an overrun the loop does not skip ticks: the next deadline is already past, so the next
//! tick runs at once and the loop catches up (a plant stepped once per tick keeps its time base).
//! Real-time priority (SCHED_FIFO), CPU pinning and memory locking are requested when configured;
//! if the OS refuses (no CAP_SYS_NICE, container limits) the loop runs anyway and the refusal is
//! reported as a warning in [`LoopReport::warnings`].
//!
//! The loop is also the real-time [`shaketable::io::Pacer`] of the library's play loop
//! ([`crate::pacer`]): every test it paces is one run of the loop.

use std::ops::ControlFlow;

use serde::{Deserialize, Serialize};

use crate::RtError;
use crate::clock::{monotonic_ns, sleep_until};
use crate::timing::{TimingStats, TimingSummary};

/// Highest rate accepted, Hz.
pub const MAX_RATE_HZ: f64 = 5_000.0;

/// Configuration of a [`FixedRateLoop`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LoopConfig {
    /// Tick rate, Hz (1 kHz, the paper's 1 ms xPC period, by default; at most 5 kHz).
    pub rate_hz: f64,
    /// SCHED_FIFO priority (1..=99) to request for the loop thread; None keeps the default
    /// scheduler.
    pub realtime_priority: Option<i32>,
    /// CPU to pin the loop thread to; None leaves it free.
    pub cpu: Option<usize>,
    /// Lock all current and future memory (mlockall) to avoid page faults in the loop.
    pub lock_memory: bool,
    /// Stop after this many ticks (None: run until the callback breaks).
    pub max_ticks: Option<u64>,
    /// Lockstep: no deadlines, each tick starts as soon as the previous one ended (as fast as a
    /// simulated plant server answers: tests, CI, offline procedures over the link). Jitter and
    /// overruns are then zero by definition; the tick compute times are still measured.
    pub lockstep: bool,
}

impl Default for LoopConfig {
    fn default() -> Self {
        Self {
            rate_hz: 1_000.0,
            realtime_priority: None,
            cpu: None,
            lock_memory: false,
            max_ticks: None,
            lockstep: false,
        }
    }
}

impl LoopConfig {
    /// Check the fields; the error names the bad one.
    pub fn validate(&self) -> Result<(), RtError> {
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0 && self.rate_hz <= MAX_RATE_HZ) {
            return Err(RtError::Config {
                field: "rate_hz",
                reason: format!("must be in (0, {MAX_RATE_HZ}] Hz, got {}", self.rate_hz),
            });
        }
        if let Some(p) = self.realtime_priority
            && !(1..=99).contains(&p)
        {
            return Err(RtError::Config {
                field: "realtime_priority",
                reason: format!("SCHED_FIFO priority must be 1..=99, got {p}"),
            });
        }
        Ok(())
    }

    /// Period in ns (rounded to the nearest ns).
    pub fn period_ns(&self) -> u64 {
        (1e9 / self.rate_hz).round() as u64
    }
}

/// What the callback learns about the current tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tick {
    /// Tick number from 0.
    pub index: u64,
    /// Absolute deadline of this tick on CLOCK_MONOTONIC, ns.
    pub deadline_ns: u64,
    /// How late the loop woke after the deadline, ns.
    pub wake_late_ns: u64,
    /// Overruns in a row up to the previous tick (for the interlock).
    pub consecutive_overruns: u32,
    /// Period, ns.
    pub period_ns: u64,
}

impl Tick {
    /// Nominal time of this tick since the start, s (`index * period`).
    pub fn time_s(&self) -> f64 {
        self.index as f64 * self.period_ns as f64 * 1e-9
    }
}

/// Result of [`FixedRateLoop::run`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LoopReport {
    /// Timing summary.
    pub timing: TimingSummary,
    /// Requests the OS refused (priority, pinning, memory lock).
    pub warnings: Vec<String>,
}

/// A loop that calls its work once per period on absolute deadlines.
#[derive(Debug)]
pub struct FixedRateLoop {
    config: LoopConfig,
    stats: TimingStats,
    warnings: Vec<String>,
}

impl FixedRateLoop {
    /// Validate the configuration and allocate the statistics.
    pub fn new(config: LoopConfig) -> Result<Self, RtError> {
        config.validate()?;
        Ok(Self {
            config,
            stats: TimingStats::new(),
            warnings: Vec::new(),
        })
    }

    /// Configuration.
    pub fn config(&self) -> &LoopConfig {
        &self.config
    }

    /// Statistics so far.
    pub fn stats(&self) -> &TimingStats {
        &self.stats
    }

    /// Run `work` once per tick until it returns `ControlFlow::Break` or `max_ticks` is reached.
    /// Real-time settings are applied to the calling thread first.
    pub fn run<F>(&mut self, mut work: F) -> LoopReport
    where
        F: FnMut(&Tick) -> ControlFlow<()>,
    {
        self.apply_os_settings();
        let period = self.config.period_ns();
        let start = monotonic_ns() + period;
        let mut index = 0u64;
        loop {
            if self.config.max_ticks.is_some_and(|m| index >= m) {
                break;
            }
            let (deadline, wake) = if self.config.lockstep {
                let now = monotonic_ns();
                (now, now)
            } else {
                let deadline = start + index * period;
                sleep_until(deadline);
                (deadline, monotonic_ns())
            };
            let tick = Tick {
                index,
                deadline_ns: deadline,
                wake_late_ns: wake.saturating_sub(deadline),
                consecutive_overruns: self.stats.consecutive_overruns(),
                period_ns: period,
            };
            let flow = work(&tick);
            let end = monotonic_ns();
            self.stats.record(
                tick.wake_late_ns,
                end.saturating_sub(wake),
                !self.config.lockstep && end > deadline + period,
            );
            index += 1;
            if flow.is_break() {
                break;
            }
        }
        self.report()
    }

    /// The timing of the ticks so far and the requests the OS refused.
    pub fn report(&self) -> LoopReport {
        LoopReport {
            timing: self.stats.summary(),
            warnings: self.warnings.clone(),
        }
    }

    /// Forget the ticks so far (statistics, overruns in a row): the next run starts afresh.
    pub fn reset_stats(&mut self) {
        self.stats = TimingStats::new();
    }

    /// Request the configured real-time settings; each refusal is kept once.
    fn apply_os_settings(&mut self) {
        let c = &self.config;
        for warning in apply_realtime_settings(c.realtime_priority, c.cpu, c.lock_memory) {
            if !self.warnings.contains(&warning) {
                self.warnings.push(warning);
            }
        }
    }
}

/// Request, for the calling thread, SCHED_FIFO at `priority`, pinning to `cpu`, and (process
/// wide) mlockall. Returns one warning per request the OS refused; never fails. Used by
/// [`FixedRateLoop::run`] and by a plant-server thread that wants the same treatment.
pub fn apply_realtime_settings(priority: Option<i32>, cpu: Option<usize>, lock_memory: bool) -> Vec<String> {
    let mut warnings = Vec::new();
    if lock_memory {
        // SAFETY: plain syscall with constant flags.
        let rc = unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) };
        if rc != 0 {
            warnings.push(format!("mlockall refused: {}", std::io::Error::last_os_error()));
        }
    }
    if let Some(cpu) = cpu {
        let set_bits = 8 * std::mem::size_of::<libc::cpu_set_t>();
        let rc = if cpu < set_bits {
            // SAFETY: cpu_set_t is plain data; CPU_SET indexes within it (checked above); pid 0
            // is the calling thread.
            unsafe {
                let mut set: libc::cpu_set_t = std::mem::zeroed();
                libc::CPU_SET(cpu, &mut set);
                libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set)
            }
        } else {
            -1
        };
        if rc != 0 {
            let why = if cpu < set_bits {
                std::io::Error::last_os_error().to_string()
            } else {
                format!("beyond the {set_bits} CPUs a cpu_set_t holds")
            };
            warnings.push(format!("pinning to CPU {cpu} refused: {why}"));
        }
    }
    if let Some(priority) = priority {
        let param = libc::sched_param {
            sched_priority: priority,
        };
        // SAFETY: valid sched_param; pid 0 is the calling thread.
        let rc = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
        if rc != 0 {
            warnings.push(format!(
                "SCHED_FIFO priority {priority} refused: {}",
                std::io::Error::last_os_error()
            ));
        }
    }
    warnings
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_loop_runs_max_ticks_on_absolute_deadlines() {
        let mut lp = FixedRateLoop::new(LoopConfig {
            rate_hz: 2_000.0,
            max_ticks: Some(50),
            ..Default::default()
        })
        .unwrap();
        let mut deadlines = Vec::with_capacity(50);
        let report = lp.run(|tick| {
            deadlines.push(tick.deadline_ns);
            ControlFlow::Continue(())
        });
        assert_eq!(report.timing.ticks, 50);
        // Deadlines are exactly one period apart whatever the wake-up jitter (no drift).
        assert!(deadlines.windows(2).all(|w| w[1] - w[0] == 500_000));
        // Jitter is not asserted (shared 2-core VM); it is at least recorded.
        assert_eq!(lp.stats().jitter().count(), 50);
    }

    #[test]
    fn break_stops_the_loop_and_time_follows_the_index() {
        let mut lp = FixedRateLoop::new(LoopConfig::default()).unwrap();
        let mut last = 0.0;
        let report = lp.run(|tick| {
            last = tick.time_s();
            if tick.index == 9 {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        });
        assert_eq!(report.timing.ticks, 10);
        assert!((last - 9e-3).abs() < 1e-12);
    }

    #[test]
    fn a_slow_tick_is_counted_as_an_overrun() {
        let mut lp = FixedRateLoop::new(LoopConfig {
            rate_hz: 1_000.0,
            max_ticks: Some(3),
            ..Default::default()
        })
        .unwrap();
        let report = lp.run(|tick| {
            if tick.index == 0 {
                std::thread::sleep(std::time::Duration::from_millis(3));
            }
            ControlFlow::Continue(())
        });
        assert!(report.timing.overruns >= 1);
    }

    #[test]
    fn bad_rates_and_priorities_are_rejected_by_name() {
        for rate in [0.0, -1.0, 5_001.0, f64::NAN] {
            let err = FixedRateLoop::new(LoopConfig {
                rate_hz: rate,
                ..Default::default()
            })
            .unwrap_err();
            assert!(matches!(err, RtError::Config { field: "rate_hz", .. }));
        }
        let err = FixedRateLoop::new(LoopConfig {
            realtime_priority: Some(0),
            ..Default::default()
        })
        .unwrap_err();
        assert!(matches!(
            err,
            RtError::Config {
                field: "realtime_priority",
                ..
            }
        ));
    }

    #[test]
    fn refused_os_settings_become_warnings_not_errors() {
        // CPU 100000 does not exist on any machine: pinning must fail and be reported.
        let mut lp = FixedRateLoop::new(LoopConfig {
            cpu: Some(100_000),
            max_ticks: Some(1),
            ..Default::default()
        })
        .unwrap();
        let report = lp.run(|_| ControlFlow::Continue(()));
        assert_eq!(report.timing.ticks, 1);
        assert!(report.warnings.iter().any(|w| w.contains("pinning")));
    }
}
