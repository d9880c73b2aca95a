//! Payloads of the valve-bench frames (`docs/protocol.md`, "Valve bench").
//!
//! ```text
//!  controller                                      plant
//!  BenchRequest n [test, chunk 0] ──────────────►  runs test n on the valve (not the table plant),
//!                                                  keeps its record
//!  ◄────────────── BenchData n [chunk 0 of m, rest reading, first 168 samples]
//!  BenchRequest n [test, chunk 1] ──────────────►  from the kept record (the test is not run again)
//!  ◄────────────── BenchData n [chunk 1 of m, ...]
//!  ... (a lost reply: the same request again)
//!  BenchRequest n+1 [installed tuning] ─────────►
//!  ◄────────────── BenchTuning n+1 [table, actuator, tuning]
//!            or    BenchRefused n [reason, detail]
//! ```
//!
//! Every value is an f64; counts and indices are whole numbers carried exactly (below 2^53).
//! A record of `s` samples comes back in `max(1, ceil(s / CHUNK_SAMPLES))` chunks.

use shaketable::io::ValveTuning;
use shaketable::io::valve_bench::{
    BenchError, BenchRecord, BenchTest, BenchWaveform, MAX_BENCH_SAMPLES, ValveId,
};

/// Values of a `BenchRequest` payload.
pub const REQUEST_VALUES: usize = 16;
/// Samples one `BenchData` frame carries.
pub const CHUNK_SAMPLES: usize = 168;
/// Values of a `BenchData` payload: 6 header values and the samples (1468 bytes keyed, inside
/// one 1472-byte datagram).
pub const DATA_VALUES: usize = 6 + CHUNK_SAMPLES;
/// Values of a `BenchTuning` payload.
pub const TUNING_VALUES: usize = 7;
/// Values of a `BenchRefused` payload.
pub const REFUSED_VALUES: usize = 2;

/// Names of the `BenchRequest` payload values, in wire order (a refusal's detail indexes them).
pub const REQUEST_FIELDS: [&str; REQUEST_VALUES] = [
    "op",
    "chunk",
    "table",
    "actuator",
    "pilot_offset",
    "main_offset",
    "displacement_gain",
    "velocity_gain",
    "feedforward_gain",
    "sample_period",
    "settle_s",
    "waveform",
    "amplitude",
    "frequency_hz",
    "samples",
    "reserved",
];

/// `op` of a test request.
const OP_TEST: f64 = 1.0;
/// `op` of an installed-tuning request.
const OP_TUNING: f64 = 2.0;

/// Number of chunks of a record of `samples` samples.
pub fn chunk_count(samples: usize) -> usize {
    samples.div_ceil(CHUNK_SAMPLES).max(1)
}

/// What a `BenchRequest` asks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BenchRequest {
    /// Chunk `chunk` of the record of `test` (run on the first request of its id).
    Test {
        /// The test.
        test: BenchTest,
        /// Chunk of its record, 0-based.
        chunk: usize,
    },
    /// The tuning installed in `valve`'s amplifier.
    InstalledTuning {
        /// The valve.
        valve: ValveId,
    },
}

/// The first payload value of a request that is not what it must be (its index in
/// [`REQUEST_FIELDS`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("bench request: invalid `{}`", field_name(*.0))]
pub struct BadRequestField(pub usize);

/// The name of request value `i` ("?" past the last).
fn field_name(i: usize) -> &'static str {
    REQUEST_FIELDS.get(i).copied().unwrap_or("?")
}

fn whole(values: &[f64], i: usize, max: usize) -> Result<usize, BadRequestField> {
    let v = values[i];
    if v.is_finite() && v >= 0.0 && v.fract() == 0.0 && v <= max as f64 {
        Ok(v as usize)
    } else {
        Err(BadRequestField(i))
    }
}

impl BenchRequest {
    /// The payload (wire order of [`REQUEST_FIELDS`]).
    pub fn to_payload(&self) -> [f64; REQUEST_VALUES] {
        let mut p = [0.0; REQUEST_VALUES];
        match self {
            Self::Test { test, chunk } => {
                let t = &test.tuning;
                let (waveform, amplitude, frequency) = match test.waveform {
                    BenchWaveform::Zero => (0.0, 0.0, 0.0),
                    BenchWaveform::Step { amplitude } => (1.0, amplitude, 0.0),
                    BenchWaveform::Sine {
                        amplitude,
                        frequency_hz,
                    } => (2.0, amplitude, frequency_hz),
                };
                p = [
                    OP_TEST,
                    *chunk as f64,
                    test.valve.table as f64,
                    test.valve.actuator as f64,
                    t.pilot_offset,
                    t.main_offset,
                    t.displacement_gain,
                    t.velocity_gain,
                    t.feedforward_gain,
                    test.sample_period,
                    test.settle_s,
                    waveform,
                    amplitude,
                    frequency,
                    test.samples as f64,
                    0.0,
                ];
            }
            Self::InstalledTuning { valve } => {
                p[0] = OP_TUNING;
                p[2] = valve.table as f64;
                p[3] = valve.actuator as f64;
            }
        }
        p
    }

    /// Read a payload: whole numbers where counts and codes go, finite values elsewhere (the
    /// ranges of the test are [`BenchTest::validate`]'s to check).
    pub fn from_payload(p: &[f64]) -> Result<Self, BadRequestField> {
        if p.len() != REQUEST_VALUES {
            return Err(BadRequestField(p.len().min(REQUEST_VALUES - 1)));
        }
        let valve = ValveId {
            table: whole(p, 2, u8::MAX as usize)?,
            actuator: whole(p, 3, u8::MAX as usize)?,
        };
        if p[0] == OP_TUNING {
            return Ok(Self::InstalledTuning { valve });
        }
        if p[0] != OP_TEST {
            return Err(BadRequestField(0));
        }
        let chunk = whole(p, 1, chunk_count(MAX_BENCH_SAMPLES) - 1)?;
        if let Some(i) = (4..=13).find(|&i| !p[i].is_finite()) {
            return Err(BadRequestField(i));
        }
        let waveform = match whole(p, 11, 2)? {
            0 => BenchWaveform::Zero,
            1 => BenchWaveform::Step { amplitude: p[12] },
            _ => BenchWaveform::Sine {
                amplitude: p[12],
                frequency_hz: p[13],
            },
        };
        let test = BenchTest {
            valve,
            tuning: ValveTuning {
                pilot_offset: p[4],
                main_offset: p[5],
                displacement_gain: p[6],
                velocity_gain: p[7],
                feedforward_gain: p[8],
            },
            sample_period: p[9],
            settle_s: p[10],
            waveform,
            samples: whole(p, 14, MAX_BENCH_SAMPLES)?,
        };
        if p[15] != 0.0 {
            return Err(BadRequestField(15));
        }
        Ok(Self::Test { test, chunk })
    }
}

/// One chunk of a bench record.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BenchChunk {
    /// Index of this chunk, 0-based.
    pub index: usize,
    /// Chunks of the record.
    pub count: usize,
    /// Samples of the record.
    pub total: usize,
    /// The record's rest opening.
    pub rest_opening: f64,
    /// The record's rest spool-loop error.
    pub rest_loop_error: f64,
    /// Samples `index * CHUNK_SAMPLES ..` of the record; `len` of them are used.
    pub samples: [f64; CHUNK_SAMPLES],
    /// Samples used in `samples`.
    pub len: usize,
}

impl BenchChunk {
    /// Chunk `index` of `record` (None past the last chunk).
    pub fn of(record: &BenchRecord, index: usize) -> Option<Self> {
        let total = record.openings.len();
        let count = chunk_count(total);
        if index >= count {
            return None;
        }
        let from = (index * CHUNK_SAMPLES).min(total);
        let to = (from + CHUNK_SAMPLES).min(total);
        let mut samples = [0.0; CHUNK_SAMPLES];
        samples[..to - from].copy_from_slice(&record.openings[from..to]);
        Some(Self {
            index,
            count,
            total,
            rest_opening: record.rest_opening,
            rest_loop_error: record.rest_loop_error,
            samples,
            len: to - from,
        })
    }

    /// The payload.
    pub fn to_payload(&self) -> [f64; DATA_VALUES] {
        let mut p = [0.0; DATA_VALUES];
        p[..6].copy_from_slice(&[
            self.index as f64,
            self.count as f64,
            self.total as f64,
            self.rest_opening,
            self.rest_loop_error,
            self.len as f64,
        ]);
        p[6..].copy_from_slice(&self.samples);
        p
    }

    /// Read a payload, checking that the counts agree with each other and every value used is
    /// finite (None otherwise).
    pub fn from_payload(p: &[f64]) -> Option<Self> {
        if p.len() != DATA_VALUES {
            return None;
        }
        let count_of = |i: usize, max: usize| whole(p, i, max).ok();
        let total = count_of(2, MAX_BENCH_SAMPLES)?;
        let count = count_of(1, chunk_count(MAX_BENCH_SAMPLES))?;
        let index = count_of(0, count.saturating_sub(1))?;
        let len = count_of(5, CHUNK_SAMPLES)?;
        let expected = total.saturating_sub(index * CHUNK_SAMPLES).min(CHUNK_SAMPLES);
        if count != chunk_count(total) || len != expected {
            return None;
        }
        if !(p[3].is_finite() && p[4].is_finite() && p[6..6 + len].iter().all(|v| v.is_finite())) {
            return None;
        }
        let mut samples = [0.0; CHUNK_SAMPLES];
        samples[..len].copy_from_slice(&p[6..6 + len]);
        Some(Self {
            index,
            count,
            total,
            rest_opening: p[3],
            rest_loop_error: p[4],
            samples,
            len,
        })
    }
}

/// The payload of a `BenchTuning` reply.
pub fn tuning_payload(valve: ValveId, t: &ValveTuning) -> [f64; TUNING_VALUES] {
    [
        valve.table as f64,
        valve.actuator as f64,
        t.pilot_offset,
        t.main_offset,
        t.displacement_gain,
        t.velocity_gain,
        t.feedforward_gain,
    ]
}

/// Read a `BenchTuning` payload: the valve and its tuning (None unless whole indices and finite
/// gains).
pub fn tuning_from_payload(p: &[f64]) -> Option<(ValveId, ValveTuning)> {
    if p.len() != TUNING_VALUES || !p.iter().all(|v| v.is_finite()) {
        return None;
    }
    let valve = ValveId {
        table: whole(p, 0, u8::MAX as usize).ok()?,
        actuator: whole(p, 1, u8::MAX as usize).ok()?,
    };
    Some((
        valve,
        ValveTuning {
            pilot_offset: p[2],
            main_offset: p[3],
            displacement_gain: p[4],
            velocity_gain: p[5],
            feedforward_gain: p[6],
        },
    ))
}

/// Why a plant refused a bench request (the `BenchRefused` reason code).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refusal {
    /// The plant has no valve bench (code 1).
    NoBench,
    /// A control run is going on: the session sent commands within the server's quiet time
    /// (code 2).
    UnderControl,
    /// No such valve (code 3).
    NoValve,
    /// A request field is out of range; the detail is its index in [`REQUEST_FIELDS`] (code 4).
    InvalidRequest(usize),
    /// The valve rejects the tuning; the detail is the field's index (code 5).
    InvalidTuning(usize),
    /// The bench failed to run the test (code 6).
    Failed,
}

impl Refusal {
    /// The refusal a bench error gives on the wire.
    pub fn of(e: &BenchError) -> Self {
        let index = |name: &str| REQUEST_FIELDS.iter().position(|f| name.ends_with(f)).unwrap_or(0);
        match e {
            BenchError::NoValve { .. } => Self::NoValve,
            BenchError::InvalidTest { field, .. } => Self::InvalidRequest(index(field)),
            BenchError::Tuning(p) => Self::InvalidTuning(index(&p.field)),
            BenchError::Refused(_) | BenchError::Link(_) => Self::Failed,
        }
    }

    /// The payload.
    pub fn to_payload(self) -> [f64; REFUSED_VALUES] {
        let (code, detail) = match self {
            Self::NoBench => (1, 0),
            Self::UnderControl => (2, 0),
            Self::NoValve => (3, 0),
            Self::InvalidRequest(i) => (4, i),
            Self::InvalidTuning(i) => (5, i),
            Self::Failed => (6, 0),
        };
        [f64::from(code), detail as f64]
    }

    /// Read a payload (None for an unknown code).
    pub fn from_payload(p: &[f64]) -> Option<Self> {
        if p.len() != REFUSED_VALUES {
            return None;
        }
        let detail = whole(p, 1, REQUEST_VALUES - 1).ok()?;
        Some(match whole(p, 0, 6).ok()? {
            1 => Self::NoBench,
            2 => Self::UnderControl,
            3 => Self::NoValve,
            4 => Self::InvalidRequest(detail),
            5 => Self::InvalidTuning(detail),
            6 => Self::Failed,
            _ => return None,
        })
    }

    /// What the refusal means, for the operator.
    pub fn describe(self) -> String {
        match self {
            Self::NoBench => "the plant has no valve bench".into(),
            Self::UnderControl => {
                "the table is under control (commands arrived within the plant's quiet time): bench tests run only between control runs".into()
            }
            Self::NoValve => "the plant has no such valve".into(),
            Self::InvalidRequest(i) => format!("the plant rejects the test's `{}`", field_name(i)),
            Self::InvalidTuning(i) => format!("the plant's valve rejects the tuning's `{}`", field_name(i)),
            Self::Failed => "the plant's bench failed to run the test".into(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn test() -> BenchTest {
        BenchTest {
            valve: ValveId {
                table: 1,
                actuator: 7,
            },
            tuning: ValveTuning::tuned(),
            sample_period: 1e-4,
            settle_s: 0.1,
            waveform: BenchWaveform::Sine {
                amplitude: 0.05,
                frequency_hz: 10.5,
            },
            samples: 7000,
        }
    }

    #[test]
    fn requests_round_trip_and_name_their_bad_field() {
        for request in [
            BenchRequest::Test {
                test: test(),
                chunk: 41,
            },
            BenchRequest::Test {
                test: BenchTest {
                    waveform: BenchWaveform::Step { amplitude: -0.1 },
                    ..test()
                },
                chunk: 0,
            },
            BenchRequest::InstalledTuning {
                valve: ValveId {
                    table: 0,
                    actuator: 3,
                },
            },
        ] {
            assert_eq!(BenchRequest::from_payload(&request.to_payload()), Ok(request));
        }
        let mut p = BenchRequest::Test {
            test: test(),
            chunk: 0,
        }
        .to_payload();
        p[14] = 1.5;
        assert_eq!(BenchRequest::from_payload(&p), Err(BadRequestField(14)));
        p[14] = 10.0;
        p[6] = f64::NAN;
        let e = BenchRequest::from_payload(&p).unwrap_err();
        assert_eq!(e, BadRequestField(6));
        assert!(e.to_string().contains("displacement_gain"));
        p[6] = 1.0;
        p[0] = 3.0;
        assert_eq!(BenchRequest::from_payload(&p), Err(BadRequestField(0)));
    }

    #[test]
    fn a_record_goes_in_chunks_and_comes_back_whole() {
        let record = BenchRecord {
            rest_opening: 1e-3,
            rest_loop_error: -2e-4,
            openings: (0..7000).map(|k| (k as f64 * 1e-3).sin()).collect(),
        };
        assert_eq!(chunk_count(7000), 42);
        assert_eq!(chunk_count(0), 1);
        let mut back = Vec::new();
        for k in 0..42 {
            let c = BenchChunk::from_payload(&BenchChunk::of(&record, k).unwrap().to_payload()).unwrap();
            assert_eq!((c.index, c.count, c.total), (k, 42, 7000));
            back.extend_from_slice(&c.samples[..c.len]);
        }
        assert_eq!(back, record.openings);
        assert!(BenchChunk::of(&record, 42).is_none());
        // The last chunk holds the remainder: 7000 - 41 x 168 = 112.
        let last = BenchChunk::of(&record, 41).unwrap();
        assert_eq!(last.len, 112);
        let mut p = last.to_payload();
        p[5] = 168.0;
        assert!(BenchChunk::from_payload(&p).is_none());
        let empty = BenchChunk::of(&BenchRecord::default(), 0).unwrap();
        assert_eq!(BenchChunk::from_payload(&empty.to_payload()), Some(empty));
    }

    #[test]
    fn refusals_and_tunings_round_trip() {
        for r in [
            Refusal::NoBench,
            Refusal::UnderControl,
            Refusal::NoValve,
            Refusal::InvalidRequest(9),
            Refusal::InvalidTuning(6),
            Refusal::Failed,
        ] {
            assert_eq!(Refusal::from_payload(&r.to_payload()), Some(r));
        }
        assert_eq!(Refusal::from_payload(&[7.0, 0.0]), None);
        let mut t = test();
        t.tuning.displacement_gain = -1.0;
        let e = t.validate().unwrap_err();
        assert_eq!(Refusal::of(&e), Refusal::InvalidTuning(6));
        let v = ValveId {
            table: 1,
            actuator: 2,
        };
        let tuning = ValveTuning::untuned();
        assert_eq!(
            tuning_from_payload(&tuning_payload(v, &tuning)),
            Some((v, tuning))
        );
    }
}
