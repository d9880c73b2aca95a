//! The I/O link protocol: versioned little-endian binary frames over UDP (see `docs/protocol.md`).
//!
//! ```text
//!  offset size field
//!   0     4    magic        b"STBL"
//!   4     2    version      u16 = 2
//!   6     1    kind         u8  (FrameKind)
//!   7     1    num_tables   u8  (1..=MAX_TABLES)
//!   8     8    session      u64 (0 in Hello; the server's random id in every other frame)
//!  16     8    sequence     u64 (command n is answered by measurement n)
//!  24     8    timestamp_ns u64 (sender's CLOCK_MONOTONIC)
//!  32     4    status       u32 (status bits, see `status`)
//!  36     4    payload_len  u32 (bytes; fixed by kind and num_tables)
//!  40     8k   payload      k f64 (IEEE 754 binary64, little-endian)
//!  40+8k  4    crc32        CRC-32 (IEEE 802.3, as zlib) of bytes [0, 40+8k)
//!  44+8k  32   tag          keyed links only: HMAC-SHA256(key, bytes [0, 44+8k))
//! ```
//!
//! The valve-bench kinds (7-10) carry a fixed number of values whatever the table count; a test's
//! record goes back in chunks of [`crate::bench_frames::CHUNK_SAMPLES`] samples
//! ([`crate::bench_frames`]).
//!
//! The payload is f64, not f32: a 24-bit mantissa cannot carry a 16-bit-plus DAQ reading next to a
//! 25 MPa offset without rounding (f32 resolves 25 MPa to about 2 Pa but an LVDT at 0.1 m only to
//! 7 nm, and the rounding differs between the two ends), and with f64 the simulated plant behind the
//! link gives bit-identical samples to the same plant offline. The cost is small: a dual-table
//! measurement frame is 620 bytes (652 keyed), well inside one Ethernet MTU.
//!
//! Decoding never panics: every malformed input gives a typed [`FrameError`].

use shaketable::io::{COMMAND_CHANNELS, MEASUREMENT_CHANNELS};

pub use crate::auth::{LinkKey, TAG_LEN};

/// First four bytes of every frame.
pub const MAGIC: [u8; 4] = *b"STBL";
/// Protocol version written and accepted (1: no session, no key; 2: session id, optional key).
pub const VERSION: u16 = 2;
/// Header length, bytes.
pub const HEADER_LEN: usize = 40;
/// Trailer (CRC-32) length, bytes.
pub const CRC_LEN: usize = 4;
/// Largest UDP payload that fits one 1500-byte Ethernet frame (1500 - 20 IPv4 - 8 UDP).
pub const MAX_DATAGRAM: usize = 1472;
/// Most tables one frame carries: 4 x 36 f64 = 1152 payload bytes, 1228 in all with the tag
/// (< 1472).
pub const MAX_TABLES: usize = 4;

/// Status bits of the `status` field.
pub mod status {
    /// Command frame: the controller's interlock has tripped (the commands are the ramp-down).
    pub const TRIPPED: u32 = 1 << 0;
    /// Command frame: the measurement the controller used for these commands was stale.
    pub const STALE_INPUT: u32 = 1 << 1;
    /// Measurement frame: the plant returned an error on this step; the payload is the last good
    /// measurement.
    pub const PLANT_ERROR: u32 = 1 << 8;
    /// Measurement frame: a repeat of an earlier answer (the command was a duplicate).
    pub const REPLAY: u32 = 1 << 9;
    /// Measurement frame: commands were missing before this one (sequence gap seen by the server).
    pub const GAP_BEFORE: u32 = 1 << 10;
    /// Hello frame: the controller asks for a `Truth` frame before each measurement (simulated
    /// plants only; a plant without ground truth ignores it).
    pub const WANT_TRUTH: u32 = 1 << 16;
}

/// Values per table in a `Truth` frame: true DOF pose (6), piston forces (8).
pub const TRUTH_VALUES: usize = 14;

/// What a frame carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum FrameKind {
    /// Controller -> plant: 12 command channels per table.
    Command = 1,
    /// Plant -> controller: 36 sensor channels per table.
    Measurement = 2,
    /// Controller -> plant: ask for a session; session id 0, sequence = the client's nonce; no
    /// payload.
    Hello = 3,
    /// Plant -> controller: answer to `Hello`, carrying the new session id and the Hello's
    /// nonce as its sequence; payload = [period_s].
    HelloAck = 4,
    /// Controller -> plant: end the session and stop serving (accepted inside the session
    /// only); no payload.
    Shutdown = 5,
    /// Plant -> controller (simulated plants, on request): the ground truth after step n, sent
    /// just before Measurement n with the same sequence number; [`TRUTH_VALUES`] per table.
    Truth = 6,
    /// Controller -> plant: a valve-bench request (a test, or one chunk of its result; or a
    /// valve's installed tuning), sequence = the request id; [`crate::bench_frames`].
    BenchRequest = 7,
    /// Plant -> controller: one chunk of a bench test's record, sequence = the request id.
    BenchData = 8,
    /// Plant -> controller: a valve's installed tuning, sequence = the request id.
    BenchTuning = 9,
    /// Plant -> controller: the bench request was refused (reason code, detail).
    BenchRefused = 10,
}

impl FrameKind {
    /// Parse the `kind` byte.
    pub fn from_u8(v: u8) -> Option<Self> {
        Some(match v {
            1 => Self::Command,
            2 => Self::Measurement,
            3 => Self::Hello,
            4 => Self::HelloAck,
            5 => Self::Shutdown,
            6 => Self::Truth,
            7 => Self::BenchRequest,
            8 => Self::BenchData,
            9 => Self::BenchTuning,
            10 => Self::BenchRefused,
            _ => return None,
        })
    }

    /// Number of f64 payload values for `num_tables` tables.
    pub fn payload_values(self, num_tables: usize) -> usize {
        match self {
            Self::Command => COMMAND_CHANNELS * num_tables,
            Self::Measurement => MEASUREMENT_CHANNELS * num_tables,
            Self::Truth => TRUTH_VALUES * num_tables,
            Self::HelloAck => 1,
            Self::Hello | Self::Shutdown => 0,
            Self::BenchRequest => crate::bench_frames::REQUEST_VALUES,
            Self::BenchData => crate::bench_frames::DATA_VALUES,
            Self::BenchTuning => crate::bench_frames::TUNING_VALUES,
            Self::BenchRefused => crate::bench_frames::REFUSED_VALUES,
        }
    }

    /// True for the valve-bench kinds (their payload does not depend on the table count).
    pub fn is_bench(self) -> bool {
        matches!(
            self,
            Self::BenchRequest | Self::BenchData | Self::BenchTuning | Self::BenchRefused
        )
    }
}

/// Everything in a frame except the payload.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameHeader {
    /// Frame kind.
    pub kind: FrameKind,
    /// Number of tables (1..=MAX_TABLES).
    pub num_tables: u8,
    /// Session id (0 in Hello; the server's random id in every other frame).
    pub session: u64,
    /// Sequence number.
    pub sequence: u64,
    /// Sender's monotonic clock, ns.
    pub timestamp_ns: u64,
    /// Status bits ([`status`]).
    pub status: u32,
}

/// Why a datagram was not a valid frame.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FrameError {
    /// Shorter than the header plus checksum, or than the header's payload length says.
    #[error("truncated frame: {got} bytes, need {need}")]
    Truncated { got: usize, need: usize },
    /// Longer than the header's payload length says.
    #[error("frame has {got} bytes, header says {expected}")]
    TrailingBytes { got: usize, expected: usize },
    /// First four bytes are not `STBL`.
    #[error("bad magic {0:02x?}")]
    BadMagic([u8; 4]),
    /// Version other than [`VERSION`].
    #[error(
        "protocol version {0} is not spoken here: this build speaks version {VERSION} (session id and optional key); run the same shaketable release at both ends"
    )]
    WrongVersion(u16),
    /// Unknown kind byte.
    #[error("unknown frame kind {0}")]
    UnknownKind(u8),
    /// CRC-32 mismatch.
    #[error("bad checksum: frame says {stored:#010x}, computed {computed:#010x}")]
    BadChecksum { stored: u32, computed: u32 },
    /// Table count is zero, above [`MAX_TABLES`], or not the one this end expects.
    #[error("frame is for {got} tables, expected {expected}")]
    WrongTableCount { got: usize, expected: usize },
    /// Payload length does not match the kind and the table count.
    #[error("payload of {got} bytes, {kind:?} for {num_tables} tables needs {expected}")]
    WrongPayloadLength {
        kind: FrameKind,
        num_tables: usize,
        got: usize,
        expected: usize,
    },
    /// The caller's payload or output buffer has the wrong length.
    #[error("buffer of {got} values, need {need}")]
    BufferLength { got: usize, need: usize },
    /// This end has a key and the frame carries no tag.
    #[error("frame carries no authentication tag but this link requires its shared key")]
    MissingTag,
    /// The frame carries a tag but this end has no key to check it.
    #[error("frame carries an authentication tag but this end has no link key")]
    UnexpectedTag,
    /// The tag is not the HMAC of the frame under this end's key.
    #[error("frame authentication failed (wrong key or altered frame)")]
    BadTag,
}

impl FrameError {
    /// True for the authentication failures (missing, unexpected or wrong tag).
    pub fn is_auth(&self) -> bool {
        matches!(self, Self::MissingTag | Self::UnexpectedTag | Self::BadTag)
    }
}

/// Total frame length in bytes for `kind` and `num_tables`, without a tag (add [`TAG_LEN`] on a
/// keyed link).
pub fn frame_len(kind: FrameKind, num_tables: usize) -> usize {
    HEADER_LEN + 8 * kind.payload_values(num_tables) + CRC_LEN
}

/// Encode `header` and `payload` into `out` without a tag (an unkeyed link). See
/// [`encode_keyed`].
pub fn encode(header: &FrameHeader, payload: &[f64], out: &mut Vec<u8>) -> Result<(), FrameError> {
    encode_keyed(header, payload, None, out)
}

/// Encode `header` and `payload` into `out` (cleared first; reuse it to avoid allocation: its
/// capacity is kept), with the HMAC tag when `key` is given. `payload` must have
/// `header.kind.payload_values(num_tables)` values.
pub fn encode_keyed(
    header: &FrameHeader,
    payload: &[f64],
    key: Option<&LinkKey>,
    out: &mut Vec<u8>,
) -> Result<(), FrameError> {
    let num_tables = usize::from(header.num_tables);
    if num_tables == 0 || num_tables > MAX_TABLES {
        return Err(FrameError::WrongTableCount {
            got: num_tables,
            expected: MAX_TABLES,
        });
    }
    let need = header.kind.payload_values(num_tables);
    if payload.len() != need {
        return Err(FrameError::BufferLength {
            got: payload.len(),
            need,
        });
    }
    out.clear();
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.push(header.kind as u8);
    out.push(header.num_tables);
    out.extend_from_slice(&header.session.to_le_bytes());
    out.extend_from_slice(&header.sequence.to_le_bytes());
    out.extend_from_slice(&header.timestamp_ns.to_le_bytes());
    out.extend_from_slice(&header.status.to_le_bytes());
    out.extend_from_slice(&((8 * need) as u32).to_le_bytes());
    for v in payload {
        out.extend_from_slice(&v.to_le_bytes());
    }
    let crc = crc32fast::hash(out);
    out.extend_from_slice(&crc.to_le_bytes());
    if let Some(key) = key {
        let tag = key.tag(out);
        out.extend_from_slice(&tag);
    }
    Ok(())
}

/// [`decode_header_keyed`] on an unkeyed link (a tagged frame is refused: `UnexpectedTag`).
pub fn decode_header(bytes: &[u8]) -> Result<FrameHeader, FrameError> {
    decode_header_keyed(bytes, None)
}

/// Read the header of `bytes` after checking length, magic, version, payload length, checksum,
/// the tag (present exactly when `key` is given, and right), kind and table count (1..=MAX).
/// The payload is then read with [`payload`].
pub fn decode_header_keyed(bytes: &[u8], key: Option<&LinkKey>) -> Result<FrameHeader, FrameError> {
    // The version is read first (from 6 bytes on) so that a frame of another version gets
    // `WrongVersion`, whatever its own layout.
    if bytes.len() >= 6 && bytes[..4] == MAGIC {
        let version = u16::from_le_bytes([bytes[4], bytes[5]]);
        if version != VERSION {
            return Err(FrameError::WrongVersion(version));
        }
    }
    let min = HEADER_LEN + CRC_LEN;
    if bytes.len() < min {
        return Err(FrameError::Truncated {
            got: bytes.len(),
            need: min,
        });
    }
    let magic = [bytes[0], bytes[1], bytes[2], bytes[3]];
    if magic != MAGIC {
        return Err(FrameError::BadMagic(magic));
    }
    let payload_len = read_u32(bytes, 36) as usize;
    let body = HEADER_LEN + payload_len.min(MAX_DATAGRAM);
    let untagged = body + CRC_LEN;
    let tagged = untagged + TAG_LEN;
    if bytes.len() < untagged {
        return Err(FrameError::Truncated {
            got: bytes.len(),
            need: untagged,
        });
    }
    let has_tag = match bytes.len() {
        n if n == untagged => false,
        n if n == tagged => true,
        // Between the two sizes: a keyed end misses tag bytes, an unkeyed one has extra bytes.
        n if n < tagged && key.is_some() => {
            return Err(FrameError::Truncated { got: n, need: tagged });
        }
        n if n < tagged => {
            return Err(FrameError::TrailingBytes {
                got: n,
                expected: untagged,
            });
        }
        n => {
            return Err(FrameError::TrailingBytes {
                got: n,
                expected: if key.is_some() { tagged } else { untagged },
            });
        }
    };
    let stored = read_u32(bytes, body);
    let computed = crc32fast::hash(&bytes[..body]);
    if stored != computed {
        return Err(FrameError::BadChecksum { stored, computed });
    }
    match (key, has_tag) {
        (Some(_), false) => return Err(FrameError::MissingTag),
        (None, true) => return Err(FrameError::UnexpectedTag),
        (Some(key), true) => {
            if !key.verify(&bytes[..untagged], &bytes[untagged..]) {
                return Err(FrameError::BadTag);
            }
        }
        (None, false) => {}
    }
    let kind = FrameKind::from_u8(bytes[6]).ok_or(FrameError::UnknownKind(bytes[6]))?;
    let num_tables = usize::from(bytes[7]);
    if num_tables == 0 || num_tables > MAX_TABLES {
        return Err(FrameError::WrongTableCount {
            got: num_tables,
            expected: MAX_TABLES,
        });
    }
    let expected = 8 * kind.payload_values(num_tables);
    if payload_len != expected {
        return Err(FrameError::WrongPayloadLength {
            kind,
            num_tables,
            got: payload_len,
            expected,
        });
    }
    Ok(FrameHeader {
        kind,
        num_tables: bytes[7],
        session: read_u64(bytes, 8),
        sequence: read_u64(bytes, 16),
        timestamp_ns: read_u64(bytes, 24),
        status: read_u32(bytes, 32),
    })
}

/// Copy the payload of a frame already checked by [`decode_header`] into `out`, whose length must
/// be the payload's value count.
pub fn payload(bytes: &[u8], out: &mut [f64]) -> Result<(), FrameError> {
    let values = if bytes.len() >= HEADER_LEN {
        (read_u32(bytes, 36) as usize / 8).min(MAX_DATAGRAM / 8)
    } else {
        0
    };
    if out.len() != values {
        return Err(FrameError::BufferLength {
            got: out.len(),
            need: values,
        });
    }
    if bytes.len() < HEADER_LEN + 8 * values {
        return Err(FrameError::Truncated {
            got: bytes.len(),
            need: HEADER_LEN + 8 * values,
        });
    }
    for (i, v) in out.iter_mut().enumerate() {
        *v = f64::from_le_bytes(read_array(bytes, HEADER_LEN + 8 * i));
    }
    Ok(())
}

/// Decode a whole frame of an unkeyed link, checking that it is for `expected_tables` tables.
pub fn decode_into(bytes: &[u8], expected_tables: usize, out: &mut [f64]) -> Result<FrameHeader, FrameError> {
    decode_into_keyed(bytes, None, expected_tables, out)
}

/// Decode a whole frame (tag checked with `key`), checking that it is for `expected_tables`
/// tables; the payload goes to the start of `out`.
pub fn decode_into_keyed(
    bytes: &[u8],
    key: Option<&LinkKey>,
    expected_tables: usize,
    out: &mut [f64],
) -> Result<FrameHeader, FrameError> {
    let header = decode_header_keyed(bytes, key)?;
    let got = usize::from(header.num_tables);
    // Hello and Shutdown carry no per-table data and may be sent before the count is known.
    let per_table = matches!(
        header.kind,
        FrameKind::Command | FrameKind::Measurement | FrameKind::Truth
    );
    if per_table && got != expected_tables {
        return Err(FrameError::WrongTableCount {
            got,
            expected: expected_tables,
        });
    }
    let values = header.kind.payload_values(got);
    let available = out.len();
    let slot = out.get_mut(..values).ok_or(FrameError::BufferLength {
        got: available,
        need: values,
    })?;
    payload(bytes, slot)?;
    Ok(header)
}

fn read_array<const N: usize>(bytes: &[u8], at: usize) -> [u8; N] {
    let mut a = [0u8; N];
    if let Some(src) = bytes.get(at..at + N) {
        a.copy_from_slice(src);
    }
    a
}

fn read_u32(bytes: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(read_array(bytes, at))
}

fn read_u64(bytes: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(read_array(bytes, at))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn command_header(sequence: u64) -> FrameHeader {
        FrameHeader {
            kind: FrameKind::Command,
            num_tables: 2,
            session: 0xDEAD_BEEF_0BAD_F00D,
            sequence,
            timestamp_ns: 123_456_789,
            status: status::TRIPPED,
        }
    }

    #[test]
    fn a_command_frame_round_trips_bit_for_bit() {
        let payload: Vec<f64> = (0..24).map(|i| (i as f64 - 11.5) * 0.1 + 1e-17).collect();
        let mut bytes = Vec::new();
        encode(&command_header(42), &payload, &mut bytes).unwrap();
        assert_eq!(bytes.len(), 40 + 24 * 8 + 4);
        let mut out = [0.0; 24];
        let header = decode_into(&bytes, 2, &mut out).unwrap();
        assert_eq!(header, command_header(42));
        assert!(payload.iter().zip(&out).all(|(a, b)| a.to_bits() == b.to_bits()));
    }

    #[test]
    fn the_layout_matches_the_documented_offsets() {
        // The offsets of docs/protocol.md, "Frame layout", written out byte by byte.
        let mut bytes = Vec::new();
        let h = FrameHeader {
            kind: FrameKind::HelloAck,
            num_tables: 2,
            session: 0x1112_1314_1516_1718,
            sequence: 0x0102_0304_0506_0708,
            timestamp_ns: 9,
            status: 0xA0B0_C0D0,
        };
        encode(&h, &[1.0], &mut bytes).unwrap();
        assert_eq!(bytes.len(), 52);
        assert_eq!(&bytes[0..4], b"STBL");
        assert_eq!(&bytes[4..6], &[2, 0]);
        assert_eq!(bytes[6], 4);
        assert_eq!(bytes[7], 2);
        assert_eq!(&bytes[8..16], &[0x18, 0x17, 0x16, 0x15, 0x14, 0x13, 0x12, 0x11]);
        assert_eq!(&bytes[16..24], &[8, 7, 6, 5, 4, 3, 2, 1]);
        assert_eq!(&bytes[24..32], &[9, 0, 0, 0, 0, 0, 0, 0]);
        assert_eq!(&bytes[32..36], &[0xD0, 0xC0, 0xB0, 0xA0]);
        assert_eq!(&bytes[36..40], &[8, 0, 0, 0]);
        assert_eq!(&bytes[40..48], &1.0f64.to_le_bytes());
        // CRC-32 of "123456789" is the standard check value 0xCBF43926 (IEEE 802.3 / zlib):
        // confirms the checksum is the documented one.
        assert_eq!(crc32fast::hash(b"123456789"), 0xCBF4_3926);
        let crc = crc32fast::hash(&bytes[..48]);
        assert_eq!(&bytes[48..52], &crc.to_le_bytes());
        // Keyed: the same 48 bytes, then HMAC-SHA256 of them (checked against the `hmac` crate
        // directly, not through `LinkKey`).
        let secret = b"a shared key of 32 bytes for HMAC";
        let key = LinkKey::new(secret).unwrap();
        let mut keyed = Vec::new();
        encode_keyed(&h, &[1.0], Some(&key), &mut keyed).unwrap();
        assert_eq!(keyed.len(), 52 + 32);
        assert_eq!(&keyed[..52], &bytes[..]);
        use hmac::Mac;
        let mut mac = <hmac::Hmac<sha2::Sha256> as Mac>::new_from_slice(secret).unwrap();
        mac.update(&bytes);
        assert_eq!(&keyed[52..], &mac.finalize().into_bytes()[..]);
    }

    #[test]
    fn the_layout_table_of_docs_protocol_md_is_the_encoded_one() {
        // Each fixed field's (offset, size) as documented, against where `encode` puts it.
        let doc = include_str!("../../../docs/protocol.md");
        let row = |field: &str| -> (usize, usize) {
            let line = doc
                .lines()
                .find(|l| l.contains(&format!("| `{field}` |")))
                .unwrap_or_else(|| panic!("docs/protocol.md has no row for `{field}`"));
            let cells: Vec<&str> = line.split('|').map(str::trim).collect();
            (cells[1].parse().unwrap(), cells[2].parse().unwrap())
        };
        let fields = [
            ("magic", 0, 4),
            ("version", 4, 2),
            ("kind", 6, 1),
            ("num_tables", 7, 1),
            ("session", 8, 8),
            ("sequence", 16, 8),
            ("timestamp_ns", 24, 8),
            ("status", 32, 4),
            ("payload_len", 36, 4),
        ];
        for (field, offset, size) in fields {
            assert_eq!(row(field), (offset, size), "`{field}`");
        }
        assert_eq!(HEADER_LEN, 40);
        assert!(doc.contains("| 40+8k | 4 | `crc32` |") && doc.contains("| 44+8k | 32 | `tag` |"));
        assert!(doc.contains(&format!("| `u16` = {VERSION} |")));
    }

    #[test]
    fn keyed_frames_are_checked_and_each_key_mismatch_has_its_own_error() {
        let key = LinkKey::new(b"0123456789abcdef0123").unwrap();
        let other = LinkKey::new(b"fedcba98765432100123").unwrap();
        let mut plain = Vec::new();
        encode(&command_header(7), &[0.25; 24], &mut plain).unwrap();
        let mut keyed = Vec::new();
        encode_keyed(&command_header(7), &[0.25; 24], Some(&key), &mut keyed).unwrap();
        let mut out = [0.0; 24];
        let h = decode_into_keyed(&keyed, Some(&key), 2, &mut out).unwrap();
        assert_eq!(h, command_header(7));
        assert_eq!(out, [0.25; 24]);
        assert_eq!(
            decode_into_keyed(&plain, Some(&key), 2, &mut out),
            Err(FrameError::MissingTag)
        );
        assert_eq!(decode_into(&keyed, 2, &mut out), Err(FrameError::UnexpectedTag));
        assert_eq!(
            decode_into_keyed(&keyed, Some(&other), 2, &mut out),
            Err(FrameError::BadTag)
        );
        // A changed sequence number with the CRC recomputed (what a forger can do) fails the tag.
        let mut forged = keyed.clone();
        forged[16] ^= 1;
        let body = forged.len() - TAG_LEN - CRC_LEN;
        let crc = crc32fast::hash(&forged[..body]);
        forged[body..body + 4].copy_from_slice(&crc.to_le_bytes());
        assert_eq!(
            decode_into_keyed(&forged, Some(&key), 2, &mut out),
            Err(FrameError::BadTag)
        );
    }

    #[test]
    fn a_version_1_frame_gets_a_version_error_that_says_what_to_do() {
        // Version 1 layout: 32-byte header (no session), CRC after the payload.
        let mut v1 = Vec::new();
        v1.extend_from_slice(b"STBL");
        v1.extend_from_slice(&1u16.to_le_bytes());
        v1.extend_from_slice(&[FrameKind::Hello as u8, 2]);
        v1.extend_from_slice(&[0u8; 8 + 8 + 4 + 4]);
        let crc = crc32fast::hash(&v1);
        v1.extend_from_slice(&crc.to_le_bytes());
        assert_eq!(v1.len(), 36);
        let err = decode_header(&v1).unwrap_err();
        assert_eq!(err, FrameError::WrongVersion(1));
        let text = err.to_string();
        assert!(
            text.contains("version 1") && text.contains("speaks version 2"),
            "{text}"
        );
    }

    #[test]
    fn each_malformation_has_its_own_error() {
        let mut good = Vec::new();
        encode(&command_header(1), &[0.5; 24], &mut good).unwrap();
        let mut out = [0.0; 24];

        assert!(matches!(
            decode_into(&good[..10], 2, &mut out),
            Err(FrameError::Truncated { got: 10, .. })
        ));
        assert!(matches!(
            decode_into(&good[..good.len() - 1], 2, &mut out),
            Err(FrameError::Truncated { .. })
        ));
        let mut b = good.clone();
        b[0] = b'X';
        assert!(matches!(
            decode_into(&b, 2, &mut out),
            Err(FrameError::BadMagic(_))
        ));
        let mut b = good.clone();
        b[4] = 1;
        assert_eq!(decode_into(&b, 2, &mut out), Err(FrameError::WrongVersion(1)));
        let mut b = good.clone();
        b[48] ^= 0x01;
        assert!(matches!(
            decode_into(&b, 2, &mut out),
            Err(FrameError::BadChecksum { .. })
        ));
        assert_eq!(
            decode_into(&good, 1, &mut out),
            Err(FrameError::WrongTableCount { got: 2, expected: 1 })
        );
        let mut b = good.clone();
        b.push(0);
        assert!(matches!(
            decode_into(&b, 2, &mut out),
            Err(FrameError::TrailingBytes { .. })
        ));
    }

    #[test]
    fn the_header_checks_kind_and_payload_length_after_the_checksum() {
        // A frame whose CRC is right but whose kind byte is unknown (re-encode then patch + re-CRC).
        let mut b = Vec::new();
        encode(&command_header(1), &[0.0; 24], &mut b).unwrap();
        b[6] = 99;
        let body = b.len() - 4;
        let crc = crc32fast::hash(&b[..body]);
        b[body..].copy_from_slice(&crc.to_le_bytes());
        assert_eq!(decode_header(&b), Err(FrameError::UnknownKind(99)));
        // Kind says Measurement but the payload is command-sized.
        b[6] = FrameKind::Measurement as u8;
        let crc = crc32fast::hash(&b[..body]);
        b[body..].copy_from_slice(&crc.to_le_bytes());
        assert!(matches!(
            decode_header(&b),
            Err(FrameError::WrongPayloadLength { .. })
        ));
    }

    #[test]
    fn encode_rejects_wrong_buffers_and_table_counts() {
        let mut b = Vec::new();
        assert!(matches!(
            encode(&command_header(1), &[0.0; 23], &mut b),
            Err(FrameError::BufferLength { got: 23, need: 24 })
        ));
        let mut h = command_header(1);
        h.num_tables = 5;
        assert!(encode(&h, &[0.0; 60], &mut b).is_err());
        h.num_tables = MAX_TABLES as u8;
        encode(
            &FrameHeader {
                kind: FrameKind::Measurement,
                ..h
            },
            &[0.0; MAX_TABLES * MEASUREMENT_CHANNELS],
            &mut b,
        )
        .unwrap();
        assert!(b.len() <= MAX_DATAGRAM);
    }
}
