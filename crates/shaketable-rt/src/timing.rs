//! Per-tick timing statistics of the real-time loop and their JSON summary.

use serde::Serialize;

use crate::histogram::DurationHistogram;
use crate::link_stats::LinkStats;

/// Timing of every tick: wake-up jitter, compute time, overruns. Allocated once.
#[derive(Debug, Clone)]
pub struct TimingStats {
    jitter: DurationHistogram,
    compute: DurationHistogram,
    ticks: u64,
    overruns: u64,
    consecutive_overruns: u32,
    max_consecutive_overruns: u32,
}

impl Default for TimingStats {
    fn default() -> Self {
        Self::new()
    }
}

impl TimingStats {
    /// Empty statistics with the default buckets ([`DurationHistogram::for_jitter`],
    /// [`DurationHistogram::for_compute`]).
    pub fn new() -> Self {
        Self {
            jitter: DurationHistogram::for_jitter(),
            compute: DurationHistogram::for_compute(),
            ticks: 0,
            overruns: 0,
            consecutive_overruns: 0,
            max_consecutive_overruns: 0,
        }
    }

    /// Record one tick: how late it woke (ns after its deadline), how long its work took, and
    /// whether the work ended after the next deadline (an overrun). No allocation.
    pub fn record(&mut self, wake_late_ns: u64, compute_ns: u64, overrun: bool) {
        self.ticks += 1;
        self.jitter.record(wake_late_ns);
        self.compute.record(compute_ns);
        if overrun {
            self.overruns += 1;
            self.consecutive_overruns += 1;
            self.max_consecutive_overruns = self.max_consecutive_overruns.max(self.consecutive_overruns);
        } else {
            self.consecutive_overruns = 0;
        }
    }

    /// Ticks recorded.
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// Overruns so far.
    pub fn overruns(&self) -> u64 {
        self.overruns
    }

    /// Overruns in a row up to the last tick (0 if the last tick was on time).
    pub fn consecutive_overruns(&self) -> u32 {
        self.consecutive_overruns
    }

    /// Wake-up jitter histogram.
    pub fn jitter(&self) -> &DurationHistogram {
        &self.jitter
    }

    /// Compute-time histogram.
    pub fn compute(&self) -> &DurationHistogram {
        &self.compute
    }

    /// Summary (percentiles in µs). `frames_lost` is 0 here; see [`TimingSummary::with_link`].
    pub fn summary(&self) -> TimingSummary {
        let us = |ns: u64| ns as f64 / 1e3;
        TimingSummary {
            ticks: self.ticks,
            jitter_p50_us: us(self.jitter.quantile_ns(0.5)),
            jitter_p99_us: us(self.jitter.quantile_ns(0.99)),
            jitter_max_us: us(self.jitter.max_ns()),
            jitter_mean_us: self.jitter.mean_ns() / 1e3,
            overruns: self.overruns,
            max_consecutive_overruns: self.max_consecutive_overruns,
            tick_compute_median_us: us(self.compute.quantile_ns(0.5)),
            tick_compute_p99_us: us(self.compute.quantile_ns(0.99)),
            tick_compute_max_us: us(self.compute.max_ns()),
            frames_lost: 0,
        }
    }
}

/// Timing summary of a run. These keys are a contract (docs/realtime.md): `jitter_p50_us`,
/// `jitter_p99_us`, `jitter_max_us`, `overruns`, `tick_compute_median_us`, `tick_compute_p99_us`,
/// `frames_lost`. Percentiles are upper bucket edges (1 µs for jitter, 0.1 µs for compute).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TimingSummary {
    /// Ticks run.
    pub ticks: u64,
    /// Median wake-up lateness after the absolute deadline, µs.
    pub jitter_p50_us: f64,
    /// 99th percentile wake-up lateness, µs.
    pub jitter_p99_us: f64,
    /// Largest wake-up lateness, µs.
    pub jitter_max_us: f64,
    /// Mean wake-up lateness, µs.
    pub jitter_mean_us: f64,
    /// Ticks whose work ended after the next deadline.
    pub overruns: u64,
    /// Longest run of consecutive overruns.
    pub max_consecutive_overruns: u32,
    /// Median compute time of a tick (wake-up to end of work), µs.
    pub tick_compute_median_us: f64,
    /// 99th percentile compute time, µs.
    pub tick_compute_p99_us: f64,
    /// Largest compute time, µs.
    pub tick_compute_max_us: f64,
    /// Measurement frames that never arrived (from the link, 0 offline).
    pub frames_lost: u64,
}

impl TimingSummary {
    /// Fill `frames_lost` from the client's link statistics.
    pub fn with_link(mut self, link: &LinkStats) -> Self {
        self.frames_lost = link.frames_lost;
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overruns_count_in_total_and_in_a_row() {
        let mut t = TimingStats::new();
        for overrun in [false, true, true, false, true, true, true, false] {
            t.record(10_000, 5_000, overrun);
        }
        assert_eq!(t.overruns(), 5);
        assert_eq!(t.consecutive_overruns(), 0);
        let s = t.summary();
        assert_eq!(s.max_consecutive_overruns, 3);
        assert_eq!(s.ticks, 8);
        // Every sample at 10 µs: the 1 µs bucket [10, 11) µs has upper edge 11 µs, capped at max.
        assert_eq!(s.jitter_p50_us, 10.0);
        assert_eq!(s.tick_compute_median_us, 5.0);
    }

    #[test]
    fn the_summary_has_the_contract_json_keys() {
        let s = TimingStats::new().summary().with_link(&LinkStats {
            frames_lost: 3,
            ..Default::default()
        });
        let json = serde_json::to_value(s).unwrap();
        for key in [
            "jitter_p50_us",
            "jitter_p99_us",
            "jitter_max_us",
            "overruns",
            "tick_compute_median_us",
            "tick_compute_p99_us",
            "frames_lost",
        ] {
            assert!(json.get(key).is_some(), "missing key {key}");
        }
        assert_eq!(json["frames_lost"], 3);
    }
}
