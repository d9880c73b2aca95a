//! Protocol v2: only the controller that opened the session drives the plant. Frames from other
//! sockets, of other sessions, far ahead of the sequence window, with a wrong or missing key or
//! of protocol version 1 are counted and dropped, never answered, never stepped.
//!
//! The independent reference of "changes nothing" is the same closed loop run offline on an
//! identical fixture plant (`loopback::closed_loop`): with a rogue sender blasting every kind of
//! frame at the server, the samples over the link must still equal it bit for bit.

use std::net::{SocketAddr, UdpSocket};
use std::time::Duration;

use crate::common::LagPlant;
use crate::loopback::{STEPS, closed_loop};
use shaketable::Plant;
use shaketable::io::{TableCommand, TableMeasurement};
use shaketable_rt::protocol::{self, FrameError, FrameHeader, FrameKind, status};
use shaketable_rt::{
    LinkKey, NetworkPlant, NetworkPlantConfig, PlantServer, RtError, ServeSummary, ServerConfig, StopReason,
};

fn server_with(config: ServerConfig) -> (SocketAddr, std::thread::JoinHandle<ServeSummary>) {
    let mut server = PlantServer::new(LagPlant::dual(), "127.0.0.1:0", config).unwrap();
    let addr = server.local_addr().unwrap();
    (addr, std::thread::spawn(move || server.serve().unwrap()))
}

fn server() -> (SocketAddr, std::thread::JoinHandle<ServeSummary>) {
    server_with(ServerConfig {
        idle_timeout: Duration::from_secs(5),
        ..Default::default()
    })
}

fn frame(kind: FrameKind, session: u64, sequence: u64) -> Vec<u8> {
    let mut bytes = Vec::new();
    let values = kind.payload_values(2);
    protocol::encode(
        &FrameHeader {
            kind,
            num_tables: 2,
            session,
            sequence,
            timestamp_ns: 0,
            status: 0,
        },
        &vec![0.0; values],
        &mut bytes,
    )
    .unwrap();
    bytes
}

/// The next frame on `sock` within `wait` (its header), or None.
fn recv(sock: &UdpSocket, wait: Duration) -> Option<FrameHeader> {
    sock.set_read_timeout(Some(wait)).unwrap();
    let mut buf = [0u8; 2048];
    loop {
        let len = sock.recv(&mut buf).ok()?;
        let h = protocol::decode_header(&buf[..len]).unwrap();
        if h.kind != FrameKind::Truth {
            return Some(h);
        }
    }
}

/// A hand-made session on a raw socket: Hello, HelloAck; returns the socket and the session id.
fn raw_session(addr: SocketAddr) -> (UdpSocket, u64) {
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    sock.connect(addr).unwrap();
    sock.send(&frame(FrameKind::Hello, 0, 77)).unwrap();
    let ack = recv(&sock, Duration::from_secs(2)).expect("HelloAck");
    assert_eq!(ack.kind, FrameKind::HelloAck);
    assert_eq!(ack.sequence, 77, "the HelloAck echoes the Hello's nonce");
    assert_ne!(ack.session, 0);
    (sock, ack.session)
}

#[test]
fn one_far_ahead_command_is_dropped_and_the_session_goes_on() {
    // Version 1 adopted a command numbered 2^63 and then dropped every real command as too old.
    let (addr, server) = server();
    let (sock, id) = raw_session(addr);
    let answer = |seq: u64| {
        sock.send(&frame(FrameKind::Command, id, seq)).unwrap();
        recv(&sock, Duration::from_millis(200))
    };
    assert_eq!(answer(1).map(|h| h.sequence), Some(1));
    assert_eq!(answer(2).map(|h| h.sequence), Some(2));
    assert_eq!(answer(1 << 63), None, "never answered");
    assert_eq!(answer(u64::MAX), None, "never answered");
    let third = answer(3).expect("the next real command is answered");
    assert_eq!(third.sequence, 3);
    assert_eq!(third.session, id);
    assert_eq!(
        third.status & status::GAP_BEFORE,
        0,
        "no gap: nothing was adopted"
    );
    // A Shutdown of another session does not stop the server; the session's own does.
    sock.send(&frame(FrameKind::Shutdown, id ^ 1, 4)).unwrap();
    sock.send(&frame(FrameKind::Shutdown, id, 4)).unwrap();
    let summary = server.join().unwrap();
    assert_eq!(summary.stop_reason, StopReason::Shutdown);
    assert_eq!(summary.steps, 3);
    assert_eq!(summary.link.frames_lost, 0);
    assert_eq!(summary.link.frames_too_far_ahead, 2);
    assert_eq!(summary.link.frames_wrong_session, 1);
    assert_eq!(summary.link.frames_rejected, 3);
}

/// The network plant with a rogue socket that sends one frame to the server before each step
/// (every kind, sessions {right, 0, other}, sequences {0, 1, 2, 2^63, u64::MAX} in turn), so
/// rogue frames interleave with the session's deterministically.
struct WithRogue {
    net: NetworkPlant,
    rogue: UdpSocket,
    server: SocketAddr,
    sent: usize,
    hellos: u64,
    others: u64,
}

impl Plant for WithRogue {
    type Command = TableCommand;
    type Measurement = TableMeasurement;
    type Error = RtError;
    fn num_tables(&self) -> usize {
        self.net.num_tables()
    }
    fn period(&self) -> f64 {
        self.net.period()
    }
    fn step(&mut self, c: &[TableCommand], m: &mut [TableMeasurement]) -> Result<(), RtError> {
        const KINDS: [FrameKind; 6] = [
            FrameKind::Command,
            FrameKind::Shutdown,
            FrameKind::Hello,
            FrameKind::Measurement,
            FrameKind::HelloAck,
            FrameKind::Truth,
        ];
        let i = self.sent;
        let kind = KINDS[i % KINDS.len()];
        // Worst case first: the right session id (as if read off the wire).
        let id = self.net.session_id();
        let session = [id, 0, id ^ 1][(i / KINDS.len()) % 3];
        let seq = [0, 1, 2, 1 << 63, u64::MAX][i % 5];
        self.rogue
            .send_to(&frame(kind, session, seq), self.server)
            .unwrap();
        self.sent += 1;
        if kind == FrameKind::Hello {
            self.hellos += 1;
        } else {
            self.others += 1;
        }
        self.net.step(c, m)
    }
}

#[test]
fn a_rogue_socket_sending_every_kind_of_frame_changes_nothing() {
    let offline = closed_loop(&mut LagPlant::dual());
    let (addr, server) = server();
    let net = NetworkPlant::connect(
        addr,
        NetworkPlantConfig {
            reply_timeout: Duration::from_secs(1),
            ..Default::default()
        },
    )
    .unwrap();
    let mut plant = WithRogue {
        net,
        rogue: UdpSocket::bind("127.0.0.1:0").unwrap(),
        server: addr,
        sent: 0,
        hellos: 0,
        others: 0,
    };
    let remote = closed_loop(&mut plant);
    let WithRogue {
        mut net,
        hellos,
        others,
        ..
    } = plant;
    net.shutdown().unwrap();
    let summary = server.join().unwrap();
    assert_eq!(hellos + others, STEPS as u64);
    assert_eq!(summary.stop_reason, StopReason::Shutdown);
    assert_eq!(summary.steps, STEPS as u64);
    assert_eq!(summary.sessions, 1);
    assert_eq!(net.stats().stale_steps, 0);
    // Every rogue frame counted: Hellos as another session's, the rest as foreign.
    assert_eq!(summary.link.frames_wrong_session, hellos);
    assert_eq!(summary.link.frames_foreign, others, "{:?}", summary.link);
    assert_eq!(summary.link.frames_rejected, hellos + others);
    assert_eq!(summary.link.frames_lost, 0);
    for (k, (a, b)) in offline.iter().zip(&remote).enumerate() {
        for j in 0..2 {
            let (mut ca, mut cb) = ([0.0; 36], [0.0; 36]);
            a[j].to_channels(&mut ca);
            b[j].to_channels(&mut cb);
            assert!(
                ca.iter().zip(&cb).all(|(x, y)| x.to_bits() == y.to_bits()),
                "step {k} table {j} differs from the offline run"
            );
        }
    }
}

#[test]
fn a_second_controller_is_refused_while_the_session_is_live_and_admitted_after() {
    let (addr, server) = server_with(ServerConfig {
        idle_timeout: Duration::from_secs(5),
        session_takeover: Duration::from_millis(300),
        ..Default::default()
    });
    let quick = || NetworkPlantConfig {
        handshake_timeout: Duration::from_millis(250),
        ..Default::default()
    };
    let mut first = NetworkPlant::connect(addr, quick()).unwrap();
    let mut m = [TableMeasurement::default(); 2];
    first.step(&[TableCommand::default(); 2], &mut m).unwrap();
    // The first controller was heard from under 300 ms ago during the whole attempt: refused.
    let err = NetworkPlant::connect(addr, quick()).err().unwrap();
    assert!(matches!(err, RtError::HandshakeTimeout { .. }), "{err}");
    // After 300 ms of silence the session may be taken over.
    std::thread::sleep(Duration::from_millis(350));
    let mut second = NetworkPlant::connect(addr, quick()).unwrap();
    assert_ne!(second.session_id(), first.session_id());
    second.step(&[TableCommand::default(); 2], &mut m).unwrap();
    // The first one's frames are now foreign: its Shutdown does not stop the server.
    first.shutdown().unwrap();
    second.shutdown().unwrap();
    let summary = server.join().unwrap();
    assert_eq!(summary.sessions, 2);
    assert_eq!(summary.steps, 2);
    assert_eq!(summary.link.frames_foreign, 1, "the first controller's Shutdown");
    assert!(
        summary.link.frames_wrong_session >= 2,
        "the refused Hellos: {:?}",
        summary.link
    );
}

#[test]
fn frames_replayed_from_an_ended_session_are_dropped_and_never_step_the_plant() {
    // A recording of a real session's Command frames (the right socket, the right sequence
    // numbers, valid CRCs) replayed after the session was taken over by a new controller: the
    // new session's id differs, so every replayed frame is foreign, dropped, unanswered, and
    // the plant steps only for the live controller.
    let (addr, server) = server_with(ServerConfig {
        idle_timeout: Duration::from_secs(5),
        session_takeover: Duration::from_millis(200),
        ..Default::default()
    });
    let (sock, old) = raw_session(addr);
    let recorded: Vec<Vec<u8>> = (1..=5).map(|seq| frame(FrameKind::Command, old, seq)).collect();
    for f in &recorded {
        sock.send(f).unwrap();
        assert!(
            recv(&sock, Duration::from_millis(200)).is_some(),
            "the live session is answered"
        );
    }
    std::thread::sleep(Duration::from_millis(250));
    let mut live = NetworkPlant::connect(addr, NetworkPlantConfig::default()).unwrap();
    assert_ne!(live.session_id(), old);
    let mut m = [TableMeasurement::default(); 2];
    for f in &recorded {
        sock.send(f).unwrap();
        assert_eq!(
            recv(&sock, Duration::from_millis(100)),
            None,
            "a replayed frame is never answered"
        );
        live.step(&[TableCommand::default(); 2], &mut m).unwrap();
    }
    live.shutdown().unwrap();
    let summary = server.join().unwrap();
    assert_eq!(
        summary.steps,
        5 + 5,
        "the old session's 5 live steps and the new one's 5"
    );
    // Counted as foreign: the old session's socket is no longer the session's peer.
    assert_eq!(summary.link.frames_foreign, 5, "{:?}", summary.link);
    assert_eq!(summary.link.frames_rejected, 5, "{:?}", summary.link);
}

#[test]
fn a_keyed_link_runs_and_drops_frames_without_the_key_or_with_another() {
    let key = LinkKey::new(b"the shared key of this test link").unwrap();
    let (addr, server) = server_with(ServerConfig {
        idle_timeout: Duration::from_secs(5),
        key: Some(key.clone()),
        ..Default::default()
    });
    let attempt = |key: Option<LinkKey>| {
        NetworkPlant::connect(
            addr,
            NetworkPlantConfig {
                handshake_timeout: Duration::from_millis(150),
                key,
                ..Default::default()
            },
        )
    };
    let no_key = attempt(None).err().unwrap();
    assert!(matches!(no_key, RtError::HandshakeTimeout { .. }), "{no_key}");
    let wrong = attempt(Some(LinkKey::new(b"another key, same length as it!!").unwrap()))
        .err()
        .unwrap();
    assert!(matches!(wrong, RtError::HandshakeTimeout { .. }), "{wrong}");
    let mut net = attempt(Some(key)).unwrap();
    let mut m = [TableMeasurement::default(); 2];
    for _ in 0..50 {
        net.step(&[TableCommand::default(); 2], &mut m).unwrap();
    }
    assert_eq!(net.stats().fresh_steps, 50);
    // An untagged Shutdown carrying the right session id from the right port would need the
    // key; from another socket it is dropped before that.
    let raw = UdpSocket::bind("127.0.0.1:0").unwrap();
    raw.send_to(&frame(FrameKind::Shutdown, net.session_id(), 51), addr)
        .unwrap();
    net.shutdown().unwrap();
    let summary = server.join().unwrap();
    assert!(summary.keyed);
    assert_eq!(summary.steps, 50);
    assert_eq!(summary.sessions, 1);
    // 2 refused connects x at least 2 Hellos each (sent at 0 and 100 ms within 150 ms), plus the
    // untagged Shutdown.
    assert!(summary.link.frames_unauthenticated >= 5, "{:?}", summary.link);
    assert_eq!(summary.link.frames_foreign, 0);
    assert_eq!(summary.link.frames_rejected, summary.link.frames_unauthenticated);
}

#[test]
fn serving_beyond_loopback_needs_a_key() {
    let err = PlantServer::new(LagPlant::dual(), "0.0.0.0:0", ServerConfig::default())
        .err()
        .unwrap();
    assert!(matches!(err, RtError::Config { field: "key", .. }), "{err}");
    let keyed = ServerConfig {
        key: Some(LinkKey::new(&[7u8; 32]).unwrap()),
        ..Default::default()
    };
    assert!(PlantServer::new(LagPlant::dual(), "0.0.0.0:0", keyed).is_ok());
}

/// A version 1 Hello, as the previous release sends it (32-byte header, no session).
fn v1_frame(kind: FrameKind, num_tables: u8, payload: &[f64]) -> Vec<u8> {
    let mut b = Vec::new();
    b.extend_from_slice(b"STBL");
    b.extend_from_slice(&1u16.to_le_bytes());
    b.extend_from_slice(&[kind as u8, num_tables]);
    b.extend_from_slice(&[0u8; 8 + 8 + 4]);
    b.extend_from_slice(&((8 * payload.len()) as u32).to_le_bytes());
    for v in payload {
        b.extend_from_slice(&v.to_le_bytes());
    }
    let crc = crc32fast_hash(&b);
    b.extend_from_slice(&crc.to_le_bytes());
    b
}

/// CRC-32 (IEEE 802.3, reflected, as zlib), bitwise: an independent implementation.
fn crc32fast_hash(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

#[test]
fn version_1_frames_are_counted_by_the_server_and_refused_by_name_by_the_client() {
    assert_eq!(crc32fast_hash(b"123456789"), 0xCBF4_3926);
    let (addr, server) = server_with(ServerConfig {
        idle_timeout: Duration::from_millis(300),
        ..Default::default()
    });
    let old = UdpSocket::bind("127.0.0.1:0").unwrap();
    old.send_to(&v1_frame(FrameKind::Hello, 2, &[]), addr).unwrap();
    assert_eq!(recv(&old, Duration::from_millis(100)), None, "not answered");
    let summary = server.join().unwrap();
    assert_eq!(summary.link.frames_wrong_version, 1);
    assert_eq!(summary.sessions, 0);

    // A version 1 server answering our Hello: the client says so instead of timing out.
    let fake = UdpSocket::bind("127.0.0.1:0").unwrap();
    let fake_addr = fake.local_addr().unwrap();
    let answerer = std::thread::spawn(move || {
        let mut buf = [0u8; 2048];
        fake.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
        if let Ok((_, from)) = fake.recv_from(&mut buf) {
            fake.send_to(&v1_frame(FrameKind::HelloAck, 2, &[1e-3]), from)
                .unwrap();
        }
    });
    let err = NetworkPlant::connect(
        fake_addr,
        NetworkPlantConfig {
            handshake_timeout: Duration::from_millis(300),
            ..Default::default()
        },
    )
    .err()
    .unwrap();
    answerer.join().unwrap();
    assert!(
        matches!(
            err,
            RtError::HandshakeRefused {
                reason: FrameError::WrongVersion(1),
                ..
            }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("version 1"), "{err}");
}
