//! The result document of `shaketable sweep` (the JSON printed by `--format json` and written to
//! `sweep.json`; a contract: add keys, rename none) and its summary statistics.

use serde::Serialize;
use serde::ser::{SerializeMap, Serializer};

use super::space::ParamDoc;

/// The whole sweep.
#[derive(Debug, Clone, Serialize)]
pub struct SweepDoc {
    pub scenario: String,
    /// Number of rows (grid points x random draws).
    pub samples: usize,
    /// Random draws per grid point.
    pub draws: usize,
    /// Seed of the draws; draw j's plant seed is `seed + j` unless `plant_seed` is swept.
    pub seed: u64,
    /// Simulated time per variant, s.
    pub simulated_time_s: f64,
    /// `scenario` (every variant's controller designed once on the scenario's plant) or
    /// `per_sample` (`--redesign`: the base loop designed on each sample's plant).
    pub design: &'static str,
    /// The runs were supervised by the interlocks (false with `--no-interlocks`).
    pub interlocks: bool,
    /// The variant the sync ratio divides by (the first without sync control; null if none).
    pub reference_variant: Option<String>,
    pub parameters: Vec<ParamDoc>,
    pub rows: Vec<RowDoc>,
    pub summary: Ordered<VariantSummary>,
    pub wall_time_s: f64,
}

/// One sample.
#[derive(Debug, Clone, Serialize)]
pub struct RowDoc {
    pub sample: usize,
    /// The plant seed this sample ran with.
    pub seed: u64,
    /// The swept parameters' values, by name.
    pub values: Ordered<f64>,
    pub variants: Vec<VariantDoc>,
}

/// One variant's metrics on one sample (z; metres). Metrics are null when the run failed.
#[derive(Debug, Clone, Serialize)]
pub struct VariantDoc {
    pub name: String,
    /// RMS of the z synchronization error (table 2 - table 1), m.
    pub sync_rms_m: Option<f64>,
    /// Largest |z synchronization error|, m.
    pub sync_max_m: Option<f64>,
    /// `sync_rms_m` over the reference variant's on the same sample (null when either
    /// tripped: the ratio compares whole runs).
    pub sync_ratio: Option<f64>,
    /// RMS of the z tracking error of each table, m.
    pub tracking_rms_m: Vec<f64>,
    /// The interlocks tripped (the metrics cover the samples before the trip).
    pub tripped: bool,
    /// What tripped (null without a trip).
    pub trip: Option<TripDoc>,
    /// Why the run failed (null when it ran).
    pub error: Option<String>,
}

/// What tripped a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TripDoc {
    /// Time of the tick that tripped, s.
    pub time_s: f64,
    /// Cause, as in `run`'s JSON (e.g. `actuator_acceleration`).
    pub cause: String,
    /// Channel name, e.g. `Z1`, `lvdt.X2`.
    pub channel: String,
    /// Table number from 1 (null for system-wide causes).
    pub table: Option<usize>,
}

/// Statistics of one metric over the samples.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stats {
    pub min: f64,
    pub p5: f64,
    pub median: f64,
    pub p95: f64,
    pub max: f64,
    pub mean: f64,
}

impl Stats {
    /// Statistics of the finite values (None when there is none). Percentiles interpolate
    /// linearly between order statistics (rank `p (n - 1)`).
    pub fn of(values: impl IntoIterator<Item = f64>) -> Option<Self> {
        let mut v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let pct = |p: f64| {
            let rank = p * (v.len() - 1) as f64;
            let (lo, hi) = (rank.floor() as usize, rank.ceil() as usize);
            v[lo] + (rank - lo as f64) * (v[hi] - v[lo])
        };
        Some(Self {
            min: v[0],
            p5: pct(0.05),
            median: pct(0.5),
            p95: pct(0.95),
            max: v[v.len() - 1],
            mean: v.iter().sum::<f64>() / v.len() as f64,
        })
    }
}

/// Summary of one variant: statistics over the samples that ran to the end without a trip
/// (a tripped run's metrics cover only its start), trips and failures counted.
#[derive(Debug, Clone, Serialize)]
pub struct VariantSummary {
    pub sync_rms_m: Option<Stats>,
    pub sync_max_m: Option<Stats>,
    pub sync_ratio: Option<Stats>,
    /// Per table.
    pub tracking_rms_m: Vec<Option<Stats>>,
    /// Samples the statistics cover (ran to the end without a trip).
    pub completed: usize,
    /// Samples on which the interlocks tripped.
    pub trips: usize,
    /// Samples on which the run failed (no metrics).
    pub failures: usize,
}

impl VariantSummary {
    /// Summary of variant `v` over `rows`.
    pub fn of(rows: &[RowDoc], v: usize, tables: usize) -> Self {
        let runs: Vec<&VariantDoc> = rows.iter().filter_map(|r| r.variants.get(v)).collect();
        let completed: Vec<&VariantDoc> = runs
            .iter()
            .copied()
            .filter(|d| !d.tripped && d.error.is_none())
            .collect();
        let stat = |f: &dyn Fn(&VariantDoc) -> Option<f64>| Stats::of(completed.iter().filter_map(|d| f(d)));
        Self {
            sync_rms_m: stat(&|d| d.sync_rms_m),
            sync_max_m: stat(&|d| d.sync_max_m),
            sync_ratio: stat(&|d| d.sync_ratio),
            tracking_rms_m: (0..tables)
                .map(|t| stat(&|d| d.tracking_rms_m.get(t).copied()))
                .collect(),
            completed: completed.len(),
            trips: runs.iter().filter(|d| d.tripped).count(),
            failures: runs.iter().filter(|d| d.error.is_some()).count(),
        }
    }
}

/// A map that keeps its insertion order in JSON (parameter and variant order).
#[derive(Debug, Clone, Default)]
pub struct Ordered<V>(pub Vec<(String, V)>);

impl<V: Serialize> Serialize for Ordered<V> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            map.serialize_entry(k, v)?;
        }
        map.end()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_interpolate_between_order_statistics() {
        // 0..=100: the p-th percentile is p (closed form), the mean 50.
        let s = Stats::of((0..=100).rev().map(f64::from)).unwrap();
        assert_eq!(
            (s.min, s.p5, s.median, s.p95, s.max, s.mean),
            (0.0, 5.0, 50.0, 95.0, 100.0, 50.0)
        );
        let one = Stats::of([2.0, f64::NAN]).unwrap();
        assert_eq!((one.min, one.p95, one.max), (2.0, 2.0, 2.0));
        assert!(Stats::of([f64::INFINITY]).is_none());
        // Two values: p5 is 5 % of the way.
        assert!((Stats::of([0.0, 1.0]).unwrap().p5 - 0.05).abs() < 1e-15);
    }

    #[test]
    fn ordered_maps_keep_their_order() {
        let m = Ordered(vec![("z".to_string(), 1.0), ("a".to_string(), 2.0)]);
        assert_eq!(serde_json::to_string(&m).unwrap(), r#"{"z":1.0,"a":2.0}"#);
    }
}
