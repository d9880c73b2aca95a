//! `NetworkPlant`: the client end of the link, a [`shaketable::Plant`] whose table is far away.
//!
//! ```text
//!  step(commands):  send Command n ─► wait for Measurement n until now + reply_timeout
//!                   fresh  ─► copy it out, consecutive_stale = 0
//!                   timeout ─► copy the last good measurement out (held), consecutive_stale += 1,
//!                              Ok(()) so the controller keeps its rhythm; the interlock trips on
//!                              `link_flags().consecutive_stale`; after `fail_after_consecutive_stale`
//!                              the step returns `RtError::LinkLost`.
//! ```
//!
//! Older answers arriving later are counted as late (and reordered if a newer one was already
//! in), repeats as duplicates, undecodable datagrams as malformed, frames of another session or
//! with a bad tag as rejected; none of them stop the loop. The socket is connected to the
//! server, so the kernel drops datagrams from any other address.
//!
//! The network plant is also the plant's [`ValveBench`]: a bench test is one request id, its
//! record fetched chunk by chunk (`bench_frames`), each request sent again when its reply does
//! not come within `bench_timeout` (plus the test's own duration for the first chunk), up to
//! `bench_attempts` times. Bench tests are for between control runs: the server refuses them
//! while commands are coming.

use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};
use std::time::Duration;

use shaketable::Plant;
use shaketable::io::LinkFlags;
use shaketable::io::{COMMAND_CHANNELS, MEASUREMENT_CHANNELS};
use shaketable::io::{GroundTruth, LinkHealth, TrueState};
use shaketable::io::{TableCommand, TableMeasurement};
use shaketable::types::{ActVec, DofVec};

use shaketable::io::ValveTuning;
use shaketable::io::valve_bench::{BenchError, BenchRecord, BenchTest, ValveBench, ValveId};
use shaketable::types::N_ACT;

use crate::RtError;
use crate::auth::{LinkKey, TAG_LEN};
use crate::bench_frames::{self, BenchChunk, BenchRequest, Refusal};
use crate::clock::monotonic_ns;
use crate::fault::{FaultAction, FaultPlan, corrupt};
use crate::link_stats::{Arrival, LinkStats, Rejection, SequenceWindow};
use crate::protocol::{self, FrameError, FrameHeader, FrameKind, MAX_DATAGRAM, MAX_TABLES, status};
use crate::server::is_timeout;

/// Configuration of a [`NetworkPlant`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NetworkPlantConfig {
    /// Number of tables expected behind the link (checked against the server's HelloAck).
    pub num_tables: usize,
    /// How long a step waits for its measurement (default 800 µs: inside one 1 ms tick).
    pub reply_timeout: Duration,
    /// How long `connect` waits for the server's HelloAck (Hello is resent every 100 ms).
    pub handshake_timeout: Duration,
    /// Return `RtError::LinkLost` after this many consecutive stale steps (None: never, hold the
    /// last measurement for ever and let the interlock decide).
    pub fail_after_consecutive_stale: Option<u32>,
    /// Faults to inject into the command frames sent (tests only; `delay` is ignored here).
    pub faults: FaultPlan,
    /// Ask the server for the plant's ground truth (a `Truth` frame per step; simulated plants
    /// only). [`GroundTruth::ground_truth`] then returns it.
    pub want_truth: bool,
    /// Shared key of the link (the server's must be the same): every frame carries its
    /// HMAC-SHA256 tag, and answers without a valid one are dropped.
    pub key: Option<LinkKey>,
    /// How long a valve-bench request waits for its reply before it is sent again (the first
    /// chunk of a test waits the test's duration on top).
    pub bench_timeout: Duration,
    /// Sends of one valve-bench request before the bench is given up as unreachable.
    pub bench_attempts: u32,
}

impl Default for NetworkPlantConfig {
    fn default() -> Self {
        Self {
            num_tables: 2,
            reply_timeout: Duration::from_micros(800),
            handshake_timeout: Duration::from_secs(2),
            fail_after_consecutive_stale: Some(1_000),
            faults: FaultPlan::default(),
            want_truth: false,
            key: None,
            bench_timeout: Duration::from_millis(100),
            bench_attempts: 10,
        }
    }
}

/// Whether the last step's measurement came fresh over the link.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Freshness {
    /// The answer to this step's command.
    Fresh,
    /// No answer in time: the last good measurement, held.
    Stale,
}

/// The plant at the other end of the link. All buffers are allocated in `connect`.
pub struct NetworkPlant {
    socket: UdpSocket,
    config: NetworkPlantConfig,
    period_s: f64,
    next_seq: u64,
    tx: Vec<u8>,
    rx: Box<[u8]>,
    payload_out: Vec<f64>,
    payload_in: Vec<f64>,
    last: Vec<TableMeasurement>,
    window: SequenceWindow,
    stats: LinkStats,
    consecutive_stale: u32,
    freshness: Freshness,
    command_status: u32,
    truth_in: Vec<f64>,
    truth: Vec<TrueState>,
    /// Sequence number of the last truth frame received (None: the server sends none).
    truth_seq: Option<u64>,
    /// The session id the server gave in its HelloAck.
    session: u64,
    /// Id of the next valve-bench request.
    next_bench_id: u64,
    bench_payload: Vec<f64>,
}

impl NetworkPlant {
    /// Connect to a plant server and shake hands (learns the period and checks the table count).
    pub fn connect(server: impl ToSocketAddrs, config: NetworkPlantConfig) -> Result<Self, RtError> {
        if config.num_tables == 0 || config.num_tables > MAX_TABLES {
            return Err(RtError::Config {
                field: "num_tables",
                reason: format!("must be 1..={MAX_TABLES}, got {}", config.num_tables),
            });
        }
        if config.bench_timeout.is_zero() || config.bench_attempts == 0 {
            return Err(RtError::Config {
                field: "bench_timeout",
                reason: "the bench timeout and attempts must be > 0".into(),
            });
        }
        if config.reply_timeout.is_zero() {
            return Err(RtError::Config {
                field: "reply_timeout",
                reason: "must be > 0".into(),
            });
        }
        let server: SocketAddr = server
            .to_socket_addrs()
            .map_err(RtError::io("resolving the plant server address"))?
            .next()
            .ok_or_else(|| RtError::Config {
                field: "server",
                reason: "address resolves to nothing".into(),
            })?;
        let local: SocketAddr = if server.is_ipv4() {
            "0.0.0.0:0".parse().expect("literal address")
        } else {
            "[::]:0".parse().expect("literal address")
        };
        let socket = UdpSocket::bind(local).map_err(RtError::io("binding the client socket"))?;
        socket
            .connect(server)
            .map_err(RtError::io("connecting to the plant server"))?;
        let n = config.num_tables;
        let mut plant = Self {
            socket,
            period_s: 0.0,
            next_seq: 1,
            tx: Vec::with_capacity(protocol::frame_len(FrameKind::Command, n) + TAG_LEN),
            rx: vec![0u8; MAX_DATAGRAM + 1].into_boxed_slice(),
            payload_out: vec![0.0; COMMAND_CHANNELS * n],
            payload_in: vec![0.0; MEASUREMENT_CHANNELS * n],
            last: vec![TableMeasurement::default(); n],
            window: SequenceWindow::new(),
            stats: LinkStats::default(),
            consecutive_stale: 0,
            freshness: Freshness::Fresh,
            command_status: 0,
            truth_in: vec![0.0; protocol::TRUTH_VALUES * n],
            truth: vec![TrueState::default(); n],
            truth_seq: None,
            session: 0,
            next_bench_id: 1,
            bench_payload: vec![0.0; bench_frames::DATA_VALUES],
            config,
        };
        plant.handshake(server)?;
        Ok(plant)
    }

    fn handshake(&mut self, server: SocketAddr) -> Result<(), RtError> {
        // The nonce ties the HelloAck to this connect (the server echoes it as the sequence).
        let nonce = crate::auth::random_session_id().map_err(|e| RtError::Random(e.to_string()))?;
        let hello = FrameHeader {
            kind: FrameKind::Hello,
            num_tables: self.config.num_tables as u8,
            session: 0,
            sequence: nonce,
            timestamp_ns: monotonic_ns(),
            status: if self.config.want_truth {
                status::WANT_TRUTH
            } else {
                0
            },
        };
        let start = monotonic_ns();
        let limit = u64::try_from(self.config.handshake_timeout.as_nanos()).unwrap_or(u64::MAX);
        // The first reason an answer was refused, to say instead of a bare timeout.
        let mut refused: Option<FrameError> = None;
        while monotonic_ns().saturating_sub(start) < limit {
            protocol::encode_keyed(&hello, &[], self.config.key.as_ref(), &mut self.tx)?;
            self.send_tx()?;
            let resend_at = monotonic_ns().saturating_add(100_000_000);
            loop {
                let now = monotonic_ns();
                if now >= resend_at {
                    break;
                }
                let Some(len) = self.recv_until(resend_at)? else {
                    break;
                };
                let h = match protocol::decode_header_keyed(&self.rx[..len], self.config.key.as_ref()) {
                    Ok(h) => h,
                    Err(e) => {
                        count_bad(&mut self.stats, &e);
                        if matches!(e, FrameError::WrongVersion(_)) || e.is_auth() {
                            refused.get_or_insert(e);
                        }
                        continue;
                    }
                };
                if h.kind != FrameKind::HelloAck || h.sequence != nonce || h.session == 0 {
                    self.stats.reject(Rejection::WrongSession);
                    continue;
                }
                self.stats.frames_received = self.stats.frames_received.saturating_add(1);
                let got = usize::from(h.num_tables);
                if got != self.config.num_tables {
                    return Err(RtError::TableCount {
                        what: "plant server",
                        got,
                        expected: self.config.num_tables,
                    });
                }
                let mut period = [0.0];
                protocol::payload(&self.rx[..len], &mut period)?;
                if !(period[0].is_finite() && period[0] > 0.0) {
                    return Err(RtError::Config {
                        field: "period (from the server)",
                        reason: format!("must be > 0, got {}", period[0]),
                    });
                }
                self.period_s = period[0];
                self.session = h.session;
                return Ok(());
            }
        }
        if let Some(reason) = refused {
            return Err(RtError::HandshakeRefused {
                addr: server.to_string(),
                reason,
            });
        }
        Err(RtError::HandshakeTimeout {
            addr: server.to_string(),
            timeout_ms: self.config.handshake_timeout.as_millis(),
        })
    }

    /// The session id the server gave (non-zero once connected).
    pub fn session_id(&self) -> u64 {
        self.session
    }

    /// Receive one datagram before `deadline_ns`; None on timeout. Connection-refused (no server
    /// yet) counts as nothing received.
    fn recv_until(&mut self, deadline_ns: u64) -> Result<Option<usize>, RtError> {
        loop {
            let now = monotonic_ns();
            if now >= deadline_ns {
                return Ok(None);
            }
            self.socket
                .set_read_timeout(Some(Duration::from_nanos((deadline_ns - now).max(1_000))))
                .map_err(RtError::io("setting the client read timeout"))?;
            return match self.socket.recv(&mut self.rx) {
                Ok(len) => Ok(Some(len)),
                Err(e) if is_timeout(&e) => Ok(None),
                // A signal (the operator's stop) interrupted the wait: wait out the rest.
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => {
                    // Nobody listens (yet, or any more): wait out the rest of the slot rather
                    // than spin.
                    crate::clock::sleep_until(deadline_ns.min(monotonic_ns().saturating_add(100_000)));
                    Ok(None)
                }
                Err(e) => Err(RtError::io("receiving a frame")(e)),
            };
        }
    }

    fn send_tx(&mut self) -> Result<(), RtError> {
        self.stats.frames_sent = self.stats.frames_sent.saturating_add(1);
        match self.socket.send(&self.tx) {
            Ok(_) => Ok(()),
            Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => Ok(()),
            Err(e) => Err(RtError::io("sending a command frame")(e)),
        }
    }

    /// Link counters; `frames_lost` = stale steps whose answer never came.
    pub fn stats(&self) -> LinkStats {
        let mut s = self.stats;
        s.frames_lost = s.stale_steps.saturating_sub(s.frames_late);
        s
    }

    /// Link health for the interlock.
    pub fn link_flags(&self) -> LinkFlags {
        LinkFlags {
            consecutive_stale: self.consecutive_stale,
            late_frames: self.stats.frames_late,
        }
    }

    /// Freshness of the last step's measurement.
    pub fn freshness(&self) -> Freshness {
        self.freshness
    }

    /// Status bits sent with the next command frames (e.g. `status::TRIPPED` during ramp-down).
    pub fn set_command_status(&mut self, bits: u32) {
        self.command_status = bits;
    }

    /// Tell the server to stop serving.
    pub fn shutdown(&mut self) -> Result<(), RtError> {
        let header = FrameHeader {
            kind: FrameKind::Shutdown,
            num_tables: self.config.num_tables as u8,
            session: self.session,
            sequence: self.next_seq,
            timestamp_ns: monotonic_ns(),
            status: self.command_status,
        };
        protocol::encode_keyed(&header, &[], self.config.key.as_ref(), &mut self.tx)?;
        self.send_tx()
    }

    fn send_command(&mut self, sequence: u64) -> Result<(), RtError> {
        let mut flags = self.command_status;
        if self.freshness == Freshness::Stale {
            flags |= status::STALE_INPUT;
        }
        let header = FrameHeader {
            kind: FrameKind::Command,
            num_tables: self.config.num_tables as u8,
            session: self.session,
            sequence,
            timestamp_ns: monotonic_ns(),
            status: flags,
        };
        protocol::encode_keyed(&header, &self.payload_out, self.config.key.as_ref(), &mut self.tx)?;
        match self.config.faults.action(sequence) {
            FaultAction::Send | FaultAction::Delay(_) => self.send_tx(),
            FaultAction::Drop => Ok(()),
            FaultAction::Duplicate => {
                self.send_tx()?;
                self.send_tx()
            }
            FaultAction::Corrupt => {
                corrupt(&mut self.tx);
                self.send_tx()
            }
        }
    }
}

/// Count a datagram that did not decode.
fn count_bad(stats: &mut LinkStats, e: &FrameError) {
    match e {
        FrameError::WrongVersion(_) => stats.reject(Rejection::WrongVersion),
        e if e.is_auth() => stats.reject(Rejection::Unauthenticated),
        _ => stats.frames_malformed = stats.frames_malformed.saturating_add(1),
    }
}

impl NetworkPlant {
    /// Sequence number of the last step whose ground truth arrived (None: no truth frames).
    pub fn truth_sequence(&self) -> Option<u64> {
        self.truth_seq
    }
}

/// The ground truth sent by a simulated plant server (when `want_truth`); `None` from a DAQ.
/// If a step's truth frame is lost, the previous one is held (as measurements are).
impl GroundTruth for NetworkPlant {
    fn ground_truth(&self, table: usize) -> Option<TrueState> {
        self.truth_seq.and_then(|_| self.truth.get(table).copied())
    }
}

/// Link health for the interlock (as [`NetworkPlant::link_flags`]).
impl LinkHealth for NetworkPlant {
    fn link_flags(&self) -> LinkFlags {
        NetworkPlant::link_flags(self)
    }
}

impl Plant for NetworkPlant {
    type Command = TableCommand;
    type Measurement = TableMeasurement;
    type Error = RtError;

    fn num_tables(&self) -> usize {
        self.config.num_tables
    }

    fn period(&self) -> f64 {
        self.period_s
    }

    fn step(
        &mut self,
        commands: &[TableCommand],
        measurements: &mut [TableMeasurement],
    ) -> Result<(), RtError> {
        let n = self.config.num_tables;
        for (what, got) in [("commands", commands.len()), ("measurements", measurements.len())] {
            if got != n {
                return Err(RtError::TableCount {
                    what,
                    got,
                    expected: n,
                });
            }
        }
        for (j, c) in commands.iter().enumerate() {
            let mut ch = [0.0; COMMAND_CHANNELS];
            c.to_channels(&mut ch);
            self.payload_out[j * COMMAND_CHANNELS..(j + 1) * COMMAND_CHANNELS].copy_from_slice(&ch);
        }
        let sequence = self.next_seq;
        self.next_seq = self.next_seq.saturating_add(1);
        let sent_at = monotonic_ns();
        self.send_command(sequence)?;
        let deadline =
            sent_at.saturating_add(u64::try_from(self.config.reply_timeout.as_nanos()).unwrap_or(u64::MAX));
        let mut remote_error = false;
        let fresh = loop {
            let Some(len) = self.recv_until(deadline)? else {
                break false;
            };
            let frame = &self.rx[..len];
            let key = self.config.key.as_ref();
            let header = match protocol::decode_header_keyed(frame, key) {
                Ok(h) => h,
                Err(e) => {
                    count_bad(&mut self.stats, &e);
                    continue;
                }
            };
            if header.session != self.session {
                self.stats.reject(Rejection::WrongSession);
                continue;
            }
            if header.kind.is_bench() {
                // A late valve-bench answer: nothing to do with this step.
                continue;
            }
            if header.kind == FrameKind::Truth {
                if protocol::decode_into_keyed(frame, key, n, &mut self.truth_in).is_ok()
                    && header.sequence == sequence
                {
                    for (t, chunk) in self
                        .truth
                        .iter_mut()
                        .zip(self.truth_in.chunks_exact(protocol::TRUTH_VALUES))
                    {
                        t.pose = DofVec::from_column_slice(&chunk[..6]);
                        t.piston_force = ActVec::from_column_slice(&chunk[6..]);
                    }
                    self.truth_seq = Some(sequence);
                }
                continue;
            }
            match protocol::decode_into_keyed(frame, key, n, &mut self.payload_in) {
                Ok(h) if h.kind == FrameKind::Measurement => {}
                Ok(_) => continue, // e.g. a late HelloAck: harmless
                Err(_) => {
                    self.stats.frames_malformed = self.stats.frames_malformed.saturating_add(1);
                    continue;
                }
            }
            if header.sequence > sequence {
                // Never sent: a confused peer. Not recorded (it would move the window).
                self.stats.reject(Rejection::TooFarAhead);
                continue;
            }
            self.stats.frames_received = self.stats.frames_received.saturating_add(1);
            match self.window.record(header.sequence) {
                Arrival::Duplicate => {
                    self.stats.frames_duplicated = self.stats.frames_duplicated.saturating_add(1);
                    continue;
                }
                Arrival::Reordered | Arrival::TooOld => {
                    self.stats.frames_reordered = self.stats.frames_reordered.saturating_add(1);
                }
                Arrival::InOrder | Arrival::Gap { .. } | Arrival::TooFarAhead => {}
            }
            if header.sequence < sequence {
                self.stats.frames_late = self.stats.frames_late.saturating_add(1);
                continue;
            }
            remote_error = header.status & status::PLANT_ERROR != 0;
            break true;
        };
        if fresh {
            let rtt = monotonic_ns().saturating_sub(sent_at);
            self.stats.rtt_last_ns = rtt;
            self.stats.rtt_max_ns = self.stats.rtt_max_ns.max(rtt);
            self.stats.rtt_sum_ns = self.stats.rtt_sum_ns.saturating_add(rtt);
            self.stats.fresh_steps = self.stats.fresh_steps.saturating_add(1);
            for (j, m) in self.last.iter_mut().enumerate() {
                let mut ch = [0.0; MEASUREMENT_CHANNELS];
                ch.copy_from_slice(
                    &self.payload_in[j * MEASUREMENT_CHANNELS..(j + 1) * MEASUREMENT_CHANNELS],
                );
                *m = TableMeasurement::from_channels(&ch);
            }
            self.consecutive_stale = 0;
            self.freshness = Freshness::Fresh;
        } else {
            self.stats.stale_steps = self.stats.stale_steps.saturating_add(1);
            self.consecutive_stale = self.consecutive_stale.saturating_add(1);
            self.stats.max_consecutive_stale = self.stats.max_consecutive_stale.max(self.consecutive_stale);
            self.freshness = Freshness::Stale;
        }
        measurements.copy_from_slice(&self.last);
        if remote_error {
            return Err(RtError::RemotePlant { sequence });
        }
        if let Some(limit) = self.config.fail_after_consecutive_stale
            && self.consecutive_stale >= limit
        {
            return Err(RtError::LinkLost {
                consecutive_stale: self.consecutive_stale,
            });
        }
        Ok(())
    }
}

/// What a valve-bench request got back.
enum BenchReply {
    Chunk(Box<BenchChunk>),
    Tuning(ValveId, ValveTuning),
    Refused(Refusal),
}

impl NetworkPlant {
    /// Send bench request `id` and wait for its reply (for a test, the chunk it asks for);
    /// sent again after `wait` without one, `bench_attempts` times in all.
    fn bench_exchange(
        &mut self,
        id: u64,
        request: &BenchRequest,
        wait: Duration,
    ) -> Result<BenchReply, RtError> {
        let header = FrameHeader {
            kind: FrameKind::BenchRequest,
            num_tables: self.config.num_tables as u8,
            session: self.session,
            sequence: id,
            timestamp_ns: monotonic_ns(),
            status: 0,
        };
        let want_chunk = match request {
            BenchRequest::Test { chunk, .. } => Some(*chunk),
            BenchRequest::InstalledTuning { .. } => None,
        };
        let payload = request.to_payload();
        let wait_ns = u64::try_from(wait.as_nanos()).unwrap_or(u64::MAX);
        for _ in 0..self.config.bench_attempts {
            protocol::encode_keyed(&header, &payload, self.config.key.as_ref(), &mut self.tx)?;
            self.send_tx()?;
            let deadline = monotonic_ns().saturating_add(wait_ns);
            while let Some(len) = self.recv_until(deadline)? {
                if let Some(reply) = self.bench_reply(len, id, want_chunk) {
                    return Ok(reply);
                }
            }
        }
        Err(RtError::BenchLost {
            request: id,
            attempts: self.config.bench_attempts,
        })
    }

    /// The datagram of `len` bytes as the reply to bench request `id` (None: something else,
    /// counted as the step loop counts it).
    fn bench_reply(&mut self, len: usize, id: u64, want_chunk: Option<usize>) -> Option<BenchReply> {
        let frame = &self.rx[..len];
        let key = self.config.key.as_ref();
        let header = match protocol::decode_header_keyed(frame, key) {
            Ok(h) => h,
            Err(e) => {
                count_bad(&mut self.stats, &e);
                return None;
            }
        };
        if header.session != self.session {
            self.stats.reject(Rejection::WrongSession);
            return None;
        }
        if !header.kind.is_bench() {
            // The answer of an earlier step that came after its deadline (a truth frame with it
            // is not counted).
            if header.kind == FrameKind::Measurement {
                self.stats.frames_late = self.stats.frames_late.saturating_add(1);
            }
            return None;
        }
        if header.sequence != id {
            // The answer to an earlier request, which came after the request was sent again.
            self.stats.frames_duplicated = self.stats.frames_duplicated.saturating_add(1);
            return None;
        }
        let values = header.kind.payload_values(usize::from(header.num_tables));
        let slot = &mut self.bench_payload[..values];
        if protocol::payload(frame, slot).is_err() {
            self.stats.frames_malformed = self.stats.frames_malformed.saturating_add(1);
            return None;
        }
        let reply = match (header.kind, want_chunk) {
            (FrameKind::BenchData, Some(k)) => BenchChunk::from_payload(slot)
                .filter(|c| c.index == k)
                .map(|c| BenchReply::Chunk(Box::new(c))),
            (FrameKind::BenchTuning, None) => {
                bench_frames::tuning_from_payload(slot).map(|(v, t)| BenchReply::Tuning(v, t))
            }
            (FrameKind::BenchRefused, _) => Refusal::from_payload(slot).map(BenchReply::Refused),
            _ => None,
        };
        match reply {
            Some(r) => {
                self.stats.frames_received = self.stats.frames_received.saturating_add(1);
                Some(r)
            }
            None => {
                // The same chunk twice (a request sent again) or an undecodable payload.
                self.stats.frames_duplicated = self.stats.frames_duplicated.saturating_add(1);
                None
            }
        }
    }

    fn take_bench_id(&mut self) -> u64 {
        let id = self.next_bench_id;
        self.next_bench_id = self.next_bench_id.saturating_add(1);
        id
    }
}

fn link_error(e: RtError) -> BenchError {
    BenchError::Link(e.to_string())
}

fn refused(r: Refusal, valve: ValveId, tables: usize) -> BenchError {
    match r {
        Refusal::NoValve => BenchError::NoValve {
            valve,
            tables,
            valves: N_ACT,
        },
        other => BenchError::Refused(other.describe()),
    }
}

/// The plant's valve bench over the link: the server runs each test on the valve's amplifier
/// (a simulated plant-server: on its realised valves), never on the running table.
impl ValveBench for NetworkPlant {
    fn num_tables(&self) -> usize {
        self.config.num_tables
    }

    fn valves_per_table(&self) -> usize {
        N_ACT
    }

    fn installed_tuning(&mut self, valve: ValveId) -> Result<ValveTuning, BenchError> {
        self.check_valve(valve)?;
        let id = self.take_bench_id();
        let wait = self.config.bench_timeout;
        match self
            .bench_exchange(id, &BenchRequest::InstalledTuning { valve }, wait)
            .map_err(link_error)?
        {
            BenchReply::Tuning(v, t) if v == valve => Ok(t),
            BenchReply::Refused(r) => Err(refused(r, valve, self.config.num_tables)),
            _ => Err(BenchError::Link(format!(
                "the plant answered the tuning of table {} valve {} for another valve",
                valve.table, valve.actuator
            ))),
        }
    }

    fn run_test(&mut self, test: &BenchTest) -> Result<BenchRecord, BenchError> {
        test.validate()?;
        self.check_valve(test.valve)?;
        let id = self.take_bench_id();
        let tables = self.config.num_tables;
        let mut record = BenchRecord {
            openings: Vec::with_capacity(test.samples),
            ..BenchRecord::default()
        };
        let chunks = bench_frames::chunk_count(test.samples);
        for chunk in 0..chunks {
            // The first chunk comes once the test has run: wait its duration on top.
            let wait = if chunk == 0 {
                self.config.bench_timeout + Duration::from_secs_f64(test.duration_s())
            } else {
                self.config.bench_timeout
            };
            let c = match self
                .bench_exchange(id, &BenchRequest::Test { test: *test, chunk }, wait)
                .map_err(link_error)?
            {
                BenchReply::Chunk(c) => c,
                BenchReply::Refused(r) => return Err(refused(r, test.valve, tables)),
                BenchReply::Tuning(..) => {
                    return Err(BenchError::Link("the plant answered a test with a tuning".into()));
                }
            };
            if c.total != test.samples
                || (chunk > 0
                    && (c.rest_opening.to_bits() != record.rest_opening.to_bits()
                        || c.rest_loop_error.to_bits() != record.rest_loop_error.to_bits()))
            {
                return Err(BenchError::Link(format!(
                    "bench test {id}: chunk {chunk} does not belong to the test ({} samples, {} asked)",
                    c.total, test.samples
                )));
            }
            record.rest_opening = c.rest_opening;
            record.rest_loop_error = c.rest_loop_error;
            record.openings.extend_from_slice(&c.samples[..c.len]);
        }
        Ok(record)
    }
}
