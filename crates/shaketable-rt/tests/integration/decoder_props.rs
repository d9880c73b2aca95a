//! Property tests of the frame decoder: arbitrary bytes and mutated valid frames never panic, and
//! every mutation of a valid frame is rejected (CRC-32 detects every error burst up to 32 bits, so
//! any single changed byte is caught; a changed length is caught by the length checks).

use proptest::prelude::*;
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
