//! Property tests of the frame decoder: arbitrary bytes and mutated valid frames never panic, and
//! every mutation of a valid frame is rejected (CRC-32 detects every error burst up to 32 bits, so
//! any single changed byte is caught; a changed length is caught by the length checks). The
//! valve-bench payloads read any values without panicking and round-trip through frames.

use proptest::prelude::*;
use shaketable::io::ValveTuning;
use shaketable::io::valve_bench::{BenchRecord, BenchTest, BenchWaveform, ValveId};
use shaketable_rt::bench_frames::{self, BenchChunk, BenchRequest, Refusal};
use shaketable_rt::protocol::{self, FrameHeader, FrameKind, MAX_DATAGRAM};

fn valid_frame(seq: u64, status: u32, values: &[f64]) -> Vec<u8> {
    let mut bytes = Vec::new();
    protocol::encode(
        &FrameHeader {
            kind: FrameKind::Measurement,
            num_tables: 2,
            session: 0,
            sequence: seq,
            timestamp_ns: seq.wrapping_mul(1_000_000),
            status,
        },
        values,
        &mut bytes,
    )
    .unwrap();
    bytes
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 2_000,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..MAX_DATAGRAM + 8)) {
        let mut out = [0.0; 72];
        let _ = protocol::decode_into(&bytes, 2, &mut out);
        let _ = protocol::decode_header(&bytes);
    }

    #[test]
    fn arbitrary_bytes_behind_a_valid_magic_and_version_never_panic(
        tail in proptest::collection::vec(any::<u8>(), 0..800),
    ) {
        let mut bytes = b"STBL".to_vec();
        bytes.extend_from_slice(&protocol::VERSION.to_le_bytes());
        bytes.extend_from_slice(&tail);
        let mut out = [0.0; 72];
        let _ = protocol::decode_into(&bytes, 2, &mut out);
        // Keyed decoding goes through the tag check too.
        let key = protocol::LinkKey::new(b"a property-test key").unwrap();
        let _ = protocol::decode_into_keyed(&bytes, Some(&key), 2, &mut out);
    }

    #[test]
    fn a_changed_byte_is_always_rejected(
        seq in any::<u64>(),
        status in any::<u32>(),
        values in proptest::collection::vec(any::<f64>(), 72),
        index in any::<prop::sample::Index>(),
        flip in 1u8..=255,
    ) {
        let mut bytes = valid_frame(seq, status, &values);
        let mut out = [0.0; 72];
        prop_assert!(protocol::decode_into(&bytes, 2, &mut out).is_ok());
        let i = index.index(bytes.len());
        bytes[i] ^= flip;
        prop_assert!(protocol::decode_into(&bytes, 2, &mut out).is_err());
    }

    #[test]
    fn truncated_or_extended_frames_are_rejected(
        values in proptest::collection::vec(-1e9f64..1e9, 72),
        cut in 1usize..612,
        extra in proptest::collection::vec(any::<u8>(), 1..16),
    ) {
        let bytes = valid_frame(7, 0, &values);
        let mut out = [0.0; 72];
        prop_assert!(protocol::decode_into(&bytes[..bytes.len() - cut], 2, &mut out).is_err());
        let mut longer = bytes.clone();
        longer.extend_from_slice(&extra);
        prop_assert!(protocol::decode_into(&longer, 2, &mut out).is_err());
    }

    #[test]
    fn valid_frames_round_trip(
        seq in any::<u64>(),
        status in any::<u32>(),
        values in proptest::collection::vec(any::<f64>(), 72),
    ) {
        let bytes = valid_frame(seq, status, &values);
        let mut out = [0.0; 72];
        let h = protocol::decode_into(&bytes, 2, &mut out).unwrap();
        prop_assert_eq!((h.sequence, h.status), (seq, status));
        for (a, b) in values.iter().zip(&out) {
            prop_assert_eq!(a.to_bits(), b.to_bits());
        }
    }
}

/// A valid bench frame of `kind` with `values`.
fn bench_frame(kind: FrameKind, seq: u64, values: &[f64]) -> Vec<u8> {
    let mut bytes = Vec::new();
    protocol::encode(
        &FrameHeader {
            kind,
            num_tables: 2,
            session: 9,
            sequence: seq,
            timestamp_ns: 0,
            status: 0,
        },
        values,
        &mut bytes,
    )
    .unwrap();
    bytes
}

fn waveform() -> impl Strategy<Value = BenchWaveform> {
    prop_oneof![
        Just(BenchWaveform::Zero),
        (-1.0f64..=1.0).prop_map(|amplitude| BenchWaveform::Step { amplitude }),
        (1e-3f64..=1.0, 0.1f64..2000.0).prop_map(|(amplitude, frequency_hz)| BenchWaveform::Sine {
            amplitude,
            frequency_hz
        }),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 2_000,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn bench_payloads_of_any_values_never_panic(
        request in proptest::collection::vec(any::<f64>(), bench_frames::REQUEST_VALUES),
        data in proptest::collection::vec(any::<f64>(), bench_frames::DATA_VALUES),
        small in proptest::collection::vec(-1e3f64..1e3, bench_frames::TUNING_VALUES),
    ) {
        let _ = BenchRequest::from_payload(&request);
        let _ = BenchChunk::from_payload(&data);
        let _ = bench_frames::tuning_from_payload(&small);
        let _ = bench_frames::tuning_from_payload(&request[..bench_frames::TUNING_VALUES]);
        let _ = Refusal::from_payload(&small[..bench_frames::REFUSED_VALUES]);
        let _ = Refusal::from_payload(&request[..bench_frames::REFUSED_VALUES]);
        // Whole numbers in the count fields reach the consistency checks.
        let mut counts = data.clone();
        counts[..3].copy_from_slice(&[small[0].abs().floor(), small[1].abs().floor(), small[2].abs().floor()]);
        counts[5] = small[3].abs().floor();
        let _ = BenchChunk::from_payload(&counts);
    }

    #[test]
    fn bench_requests_and_chunks_round_trip_through_frames(
        seq in any::<u64>(),
        table in 0usize..4,
        actuator in 0usize..8,
        gains in (1e-3f64..10.0, -1e-3f64..1e-3, -1e-3f64..1e-3),
        sample_period in 1e-6f64..1e-2,
        settle_s in 0.0f64..1.0,
        waveform in waveform(),
        samples in 0usize..20_000,
        chunk in 0usize..200,
        openings in proptest::collection::vec(-1.0f64..=1.0, 0..1000),
        index in any::<prop::sample::Index>(),
        flip in 1u8..=255,
    ) {
        let test = BenchTest {
            valve: ValveId { table, actuator },
            tuning: ValveTuning {
                displacement_gain: gains.0,
                velocity_gain: gains.1,
                feedforward_gain: gains.2,
                ..ValveTuning::untuned()
            },
            sample_period,
            settle_s,
            waveform,
            samples,
        };
        let request = BenchRequest::Test { test, chunk };
        let bytes = bench_frame(FrameKind::BenchRequest, seq, &request.to_payload());
        prop_assert!(bytes.len() <= MAX_DATAGRAM);
        let mut out = [0.0; bench_frames::REQUEST_VALUES];
        let h = protocol::decode_into(&bytes, 2, &mut out).unwrap();
        prop_assert_eq!((h.kind, h.sequence), (FrameKind::BenchRequest, seq));
        prop_assert_eq!(BenchRequest::from_payload(&out), Ok(request));

        let record = BenchRecord { rest_opening: 1e-3, rest_loop_error: -1e-4, openings };
        let k = index.index(bench_frames::chunk_count(record.openings.len()));
        let chunk = BenchChunk::of(&record, k).unwrap();
        let mut bytes = bench_frame(FrameKind::BenchData, seq, &chunk.to_payload());
        let key = protocol::LinkKey::new(b"a property-test key").unwrap();
        let mut keyed = Vec::new();
        protocol::encode_keyed(
            &protocol::decode_header(&bytes).unwrap(),
            &chunk.to_payload(),
            Some(&key),
            &mut keyed,
        )
        .unwrap();
        prop_assert!(keyed.len() <= MAX_DATAGRAM, "a keyed chunk is {} bytes", keyed.len());
        let mut out = [0.0; bench_frames::DATA_VALUES];
        protocol::decode_into(&bytes, 2, &mut out).unwrap();
        prop_assert_eq!(BenchChunk::from_payload(&out), Some(chunk));
        // Any changed byte is caught by the decoder.
        let i = index.index(bytes.len());
        bytes[i] ^= flip;
        prop_assert!(protocol::decode_into(&bytes, 2, &mut out).is_err());
    }
}
