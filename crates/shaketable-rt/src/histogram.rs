//! Fixed-bucket histogram of durations: allocated once, O(1) insert, percentiles from buckets.

/// Histogram with `fine_count` buckets of `fine_width_ns` from 0, then `coarse_count` buckets of
/// `coarse_width_ns`, then one overflow bucket. The exact maximum and sum are kept besides.
///
/// A percentile is reported as the upper edge of the bucket that holds it (so it is never below
/// the true value and at most one bucket width above it), capped at the exact maximum.
#[derive(Debug, Clone)]
pub struct DurationHistogram {
    fine_width_ns: u64,
    coarse_width_ns: u64,
    fine_count: usize,
    counts: Box<[u64]>,
    total: u64,
    sum_ns: u128,
    max_ns: u64,
}

impl DurationHistogram {
    /// Allocate the buckets (the only allocation).
    pub fn new(fine_width_ns: u64, fine_count: usize, coarse_width_ns: u64, coarse_count: usize) -> Self {
        Self {
            fine_width_ns: fine_width_ns.max(1),
            coarse_width_ns: coarse_width_ns.max(1),
            fine_count,
            counts: vec![0; fine_count + coarse_count + 1].into_boxed_slice(),
            total: 0,
            sum_ns: 0,
            max_ns: 0,
        }
    }

    /// Wake-up jitter: 1 µs buckets to 2 ms, 100 µs buckets to 100 ms.
    pub fn for_jitter() -> Self {
        Self::new(1_000, 2_000, 100_000, 980)
    }

    /// Tick compute time: 100 ns buckets to 200 µs, 10 µs buckets to 10 ms.
    pub fn for_compute() -> Self {
        Self::new(100, 2_000, 10_000, 980)
    }

    fn fine_end(&self) -> u64 {
        self.fine_width_ns * self.fine_count as u64
    }

    fn bucket(&self, ns: u64) -> usize {
        let fine_end = self.fine_end();
        if ns < fine_end {
            (ns / self.fine_width_ns) as usize
        } else {
            let i = self.fine_count + ((ns - fine_end) / self.coarse_width_ns) as usize;
            i.min(self.counts.len() - 1)
        }
    }

    fn upper_edge(&self, bucket: usize) -> u64 {
        if bucket < self.fine_count {
            (bucket as u64 + 1) * self.fine_width_ns
        } else if bucket + 1 < self.counts.len() {
            self.fine_end() + (bucket - self.fine_count + 1) as u64 * self.coarse_width_ns
        } else {
            u64::MAX
        }
    }

    /// Add one sample. No allocation.
    pub fn record(&mut self, ns: u64) {
        let b = self.bucket(ns);
        self.counts[b] += 1;
        self.total += 1;
        self.sum_ns += u128::from(ns);
        self.max_ns = self.max_ns.max(ns);
    }

    /// Number of samples.
    pub fn count(&self) -> u64 {
        self.total
    }

    /// Exact maximum, ns (0 when empty).
    pub fn max_ns(&self) -> u64 {
        self.max_ns
    }

    /// Exact mean, ns (0 when empty).
    pub fn mean_ns(&self) -> f64 {
        if self.total == 0 {
            0.0
        } else {
            self.sum_ns as f64 / self.total as f64
        }
    }

    /// The `q`-quantile (0..=1), ns: upper edge of the bucket holding the sample of rank
    /// ceil(q n), capped at the maximum. 0 when empty.
    pub fn quantile_ns(&self, q: f64) -> u64 {
        if self.total == 0 {
            return 0;
        }
        let rank = ((q.clamp(0.0, 1.0) * self.total as f64).ceil() as u64).max(1);
        let mut seen = 0;
        for (b, &c) in self.counts.iter().enumerate() {
            seen += c;
            if seen >= rank {
                return self.upper_edge(b).min(self.max_ns);
            }
        }
        self.max_ns
    }

    /// Clear all counts (no allocation).
    pub fn clear(&mut self) {
        self.counts.fill(0);
        self.total = 0;
        self.sum_ns = 0;
        self.max_ns = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_bound_the_sorted_samples_within_one_bucket() {
        // Independent reference: the nearest-rank quantile of the sorted samples.
        let mut h = DurationHistogram::new(1_000, 100, 10_000, 50);
        let mut samples = Vec::new();
        let mut x = 12345u64;
        for _ in 0..5_000 {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let ns = (x >> 33) % 400_000; // 0..400 µs: fine and coarse range
            samples.push(ns);
            h.record(ns);
        }
        samples.sort_unstable();
        for q in [0.01, 0.5, 0.9, 0.99, 1.0] {
            let rank = ((q * samples.len() as f64).ceil() as usize).max(1);
            let exact = samples[rank - 1];
            let got = h.quantile_ns(q);
            let width = if exact < 100_000 { 1_000 } else { 10_000 };
            assert!(got >= exact && got <= exact + width, "q {q}: {got} vs {exact}");
        }
        assert_eq!(h.max_ns(), *samples.last().unwrap());
        let mean = samples.iter().sum::<u64>() as f64 / samples.len() as f64;
        assert!((h.mean_ns() - mean).abs() < 1e-6);
    }

    #[test]
    fn overflow_samples_are_counted_and_capped_by_the_max() {
        let mut h = DurationHistogram::new(10, 10, 100, 1);
        h.record(5);
        h.record(1_000_000);
        assert_eq!(h.count(), 2);
        assert_eq!(h.quantile_ns(1.0), 1_000_000);
        assert_eq!(h.quantile_ns(0.5), 10);
        h.clear();
        assert_eq!(h.quantile_ns(0.5), 0);
    }
}
