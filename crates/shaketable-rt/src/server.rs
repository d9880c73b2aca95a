//! `PlantServer`: a plant behind the UDP link (hardware in the loop).
//!
//! ```text
//!  controller ── Command n ──► PlantServer ── plant.step(one period) ──► Measurement n ──► controller
//!             ── Hello ──────►             ── HelloAck [period_s] ─────────────────────►
//!             ── Shutdown ───►  stop (also after `idle_timeout` without any frame)
//!             ── BenchRequest n ─► valve bench (never the plant) ── BenchData n (chunk k) ──►
//! ```
//!
//! Each accepted command frame advances the plant by exactly one controller period, so plant time
//! is tied to the controller's ticks, not to the server's clock. Duplicates of the last command
//! are answered again from the cache (status `REPLAY`) without stepping; older commands
//! (reordered) are dropped, never applied (the plant cannot step backwards); skipped sequence
//! numbers are counted as lost commands. Malformed datagrams are counted and dropped.
//!
//! Only the controller that opened the session drives the plant: the HelloAck carries a random
//! session id; every later frame must come from the same address and port, carry that id (and,
//! on a keyed link, a valid HMAC tag), and stay inside the sequence window. Anything else is
//! counted in [`LinkStats`] (`frames_rejected` and its parts) and dropped: never answered,
//! never stepped, never a reason to stop. A new Hello from another address is refused while the
//! session is live (a frame from its controller within `session_takeover`).
//!
//! **Valve bench.** A server given a [`ValveBench`] ([`PlantServer::with_valve_bench`]) runs the
//! session's bench tests on it (`bench_frames`): the first request of an id runs the test and
//! keeps its record, every request of that id (a later chunk, or the same chunk again after a
//! lost reply) is answered from the kept record. Bench requests follow the session's rules (its
//! address, id and key; ids in a window of their own); they never step the plant, and are
//! refused (`BenchRefused`, counted in `bench_refused`) within `bench_quiet` of the session's
//! last command: bench tests run only between control runs.

use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};
use std::time::Duration;

use serde::Serialize;
use shaketable::Plant;
use shaketable::io::GroundTruth;
use shaketable::io::{COMMAND_CHANNELS, MEASUREMENT_CHANNELS};
use shaketable::io::{TableCommand, TableMeasurement};

use shaketable::io::ValveTuning;
use shaketable::io::valve_bench::{BenchRecord, ValveBench, ValveId};

use crate::RtError;
use crate::auth::{LinkKey, random_session_id};
use crate::bench_frames::{self, BenchChunk, BenchRequest, Refusal};
use crate::clock::monotonic_ns;
use crate::fault::{FaultAction, FaultPlan, corrupt};
use crate::link_stats::{Arrival, LinkStats, MAX_AHEAD, Rejection, SequenceWindow};
use crate::protocol::{self, FrameError, FrameHeader, FrameKind, MAX_DATAGRAM, MAX_TABLES, status};

/// Configuration of a [`PlantServer`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServerConfig {
    /// Stop when no frame has arrived for this long.
    pub idle_timeout: Duration,
    /// Faults to inject into the measurement frames sent (tests only; empty by default).
    pub faults: FaultPlan,
    /// Shared key: every frame must carry its HMAC-SHA256 tag. Required when binding an
    /// address other than loopback.
    pub key: Option<LinkKey>,
    /// A Hello from another address may replace the session only after its controller has
    /// been silent this long.
    pub session_takeover: Duration,
    /// Bench requests are refused until this long after the session's last command.
    pub bench_quiet: Duration,
}

impl Default for ServerConfig {
    fn default() -> Self {
        Self {
            idle_timeout: Duration::from_secs(10),
            faults: FaultPlan::default(),
            key: None,
            session_takeover: Duration::from_secs(1),
            bench_quiet: Duration::from_secs(1),
        }
    }
}

/// The live session: who may drive the plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Session {
    id: u64,
    peer: SocketAddr,
    /// The controller's Hello nonce (a repeated Hello with it is answered with the same id).
    nonce: u64,
    /// Last accepted frame of this session, CLOCK_MONOTONIC ns.
    last_seen_ns: u64,
}

/// Why [`PlantServer::serve`] returned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// A shutdown frame arrived from the session's controller.
    Shutdown,
    /// No frame for `idle_timeout`.
    IdleTimeout,
}

/// What a serve session did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct ServeSummary {
    /// Plant steps taken (accepted command frames).
    pub steps: u64,
    /// Steps on which the plant returned an error.
    pub plant_errors: u64,
    /// Hello frames answered.
    pub sessions: u64,
    /// Why it stopped.
    pub stop_reason: StopReason,
    /// Server-side link counters (`frames_lost` = command sequence numbers skipped;
    /// `frames_rejected` = frames dropped because they were not the session's).
    pub link: LinkStats,
    /// Whether frames had to carry the shared key's tag.
    pub keyed: bool,
    /// Valve-bench tests run (each once, whatever number of chunk requests it took).
    pub bench_tests: u64,
    /// Valve-bench requests refused (no bench, under control, out of range).
    pub bench_refused: u64,
}

/// The answer to the last bench request id, kept for the requests that repeat it.
#[derive(Debug, Clone, PartialEq)]
enum BenchOutcome {
    Record(BenchRecord),
    Tuning(ValveId, ValveTuning),
    Refused(Refusal),
}

/// A plant served over UDP. All buffers are allocated in [`PlantServer::new`].
pub struct PlantServer<P>
where
    P: Plant<Command = TableCommand, Measurement = TableMeasurement> + GroundTruth,
{
    plant: P,
    socket: UdpSocket,
    config: ServerConfig,
    num_tables: usize,
    commands: Vec<TableCommand>,
    measurements: Vec<TableMeasurement>,
    last_good: Vec<TableMeasurement>,
    rx: Box<[u8]>,
    tx: Vec<u8>,
    payload_in: Vec<f64>,
    payload_out: Vec<f64>,
    window: SequenceWindow,
    stats: LinkStats,
    last_reply_seq: Option<u64>,
    last_reply_status: u32,
    delayed: Vec<u8>,
    delayed_until: Option<(u64, SocketAddr)>,
    steps: u64,
    plant_errors: u64,
    sessions: u64,
    /// The session asked for truth frames and the plant has ground truth.
    want_truth: bool,
    session: Option<Session>,
    truth_out: Vec<f64>,
    truth_tx: Vec<u8>,
    bench: Option<Box<dyn ValveBench + Send>>,
    bench_window: SequenceWindow,
    /// The last bench request id and its answer.
    bench_cache: Option<(u64, BenchOutcome)>,
    /// Last accepted command of the session, CLOCK_MONOTONIC ns.
    last_command_ns: Option<u64>,
    bench_tests: u64,
    bench_refused: u64,
}

impl<P> PlantServer<P>
where
    P: Plant<Command = TableCommand, Measurement = TableMeasurement> + GroundTruth,
{
    /// Bind `bind` (e.g. `127.0.0.1:0` for any free port) and get ready to serve `plant`.
    pub fn new(plant: P, bind: impl ToSocketAddrs, config: ServerConfig) -> Result<Self, RtError> {
        let num_tables = plant.num_tables();
        if num_tables == 0 || num_tables > MAX_TABLES {
            return Err(RtError::TableCount {
                what: "plant",
                got: num_tables,
                expected: MAX_TABLES,
            });
        }
        if config.idle_timeout.is_zero() {
            return Err(RtError::Config {
                field: "idle_timeout",
                reason: "must be > 0".into(),
            });
        }
        if config.session_takeover.is_zero() {
            return Err(RtError::Config {
                field: "session_takeover",
                reason: "must be > 0".into(),
            });
        }
        let socket = UdpSocket::bind(bind).map_err(RtError::io("binding the plant server socket"))?;
        let local = socket
            .local_addr()
            .map_err(RtError::io("reading the server address"))?;
        if !local.ip().is_loopback() && config.key.is_none() {
            return Err(RtError::Config {
                field: "key",
                reason: format!(
                    "a shared link key is required to serve on {local}, which is not a loopback address"
                ),
            });
        }
        let measurement_len = protocol::frame_len(FrameKind::Measurement, num_tables);
        Ok(Self {
            plant,
            socket,
            config,
            num_tables,
            commands: vec![TableCommand::default(); num_tables],
            measurements: vec![TableMeasurement::default(); num_tables],
            last_good: vec![TableMeasurement::default(); num_tables],
            rx: vec![0u8; MAX_DATAGRAM + 1].into_boxed_slice(),
            tx: Vec::with_capacity(measurement_len),
            payload_in: vec![0.0; COMMAND_CHANNELS * num_tables],
            payload_out: vec![0.0; MEASUREMENT_CHANNELS * num_tables],
            window: SequenceWindow::with_max_ahead(MAX_AHEAD),
            stats: LinkStats::default(),
            last_reply_seq: None,
            last_reply_status: 0,
            delayed: Vec::with_capacity(measurement_len),
            delayed_until: None,
            steps: 0,
            plant_errors: 0,
            sessions: 0,
            want_truth: false,
            session: None,
            truth_out: vec![0.0; protocol::TRUTH_VALUES * num_tables],
            truth_tx: Vec::with_capacity(protocol::frame_len(FrameKind::Truth, num_tables)),
            bench: None,
            bench_window: SequenceWindow::with_max_ahead(MAX_AHEAD),
            bench_cache: None,
            last_command_ns: None,
            bench_tests: 0,
            bench_refused: 0,
        })
    }

    /// Answer the session's valve-bench requests on `bench` (the plant's own valves: for a
    /// simulated plant, `MultiTablePlant::valve_bench`). Without one they are refused.
    pub fn with_valve_bench(mut self, bench: Box<dyn ValveBench + Send>) -> Self {
        self.bench = Some(bench);
        self
    }

    /// The bound address (with the actual port when bound to port 0).
    pub fn local_addr(&self) -> Result<SocketAddr, RtError> {
        self.socket
            .local_addr()
            .map_err(RtError::io("reading the server address"))
    }

    /// The served plant.
    pub fn plant(&self) -> &P {
        &self.plant
    }

    /// Give the plant back.
    pub fn into_plant(self) -> P {
        self.plant
    }

    /// Serve until a shutdown frame or the idle timeout. Malformed frames never stop it.
    pub fn serve(&mut self) -> Result<ServeSummary, RtError> {
        let idle_ns = self.config.idle_timeout.as_nanos().min(u128::from(u64::MAX)) as u64;
        let mut last_activity = monotonic_ns();
        loop {
            let now = monotonic_ns();
            self.release_delayed(now)?;
            let mut wait = idle_ns.saturating_sub(now.saturating_sub(last_activity));
            if let Some((release, _)) = self.delayed_until {
                wait = wait.min(release.saturating_sub(now));
            }
            if wait == 0 && self.delayed_until.is_none() {
                return Ok(self.summary(StopReason::IdleTimeout));
            }
            self.socket
                .set_read_timeout(Some(Duration::from_nanos(wait.max(1_000))))
                .map_err(RtError::io("setting the server read timeout"))?;
            match self.socket.recv_from(&mut self.rx) {
                Ok((len, from)) => match self.handle(len, from)? {
                    Handled::Shutdown => return Ok(self.summary(StopReason::Shutdown)),
                    // Only the session's frames (and a Hello that opens one) keep the server up.
                    Handled::Accepted => last_activity = monotonic_ns(),
                    Handled::Dropped => {}
                },
                Err(e)
                    if is_timeout(&e)
                        || matches!(
                            e.kind(),
                            std::io::ErrorKind::ConnectionRefused | std::io::ErrorKind::Interrupted
                        ) => {}
                Err(e) => return Err(RtError::io("receiving a frame")(e)),
            }
        }
    }

    fn summary(&self, stop_reason: StopReason) -> ServeSummary {
        ServeSummary {
            steps: self.steps,
            plant_errors: self.plant_errors,
            sessions: self.sessions,
            stop_reason,
            link: self.stats,
            keyed: self.config.key.is_some(),
            bench_tests: self.bench_tests,
            bench_refused: self.bench_refused,
        }
    }

    fn handle(&mut self, len: usize, from: SocketAddr) -> Result<Handled, RtError> {
        let Some(frame) = self.rx.get(..len) else {
            self.stats.frames_malformed = self.stats.frames_malformed.saturating_add(1);
            return Ok(Handled::Dropped);
        };
        // The header first (checksum, tag, layout); the payload only of a session's command.
        let header = match protocol::decode_header_keyed(frame, self.config.key.as_ref()) {
            Ok(h)
                if matches!(
                    h.kind,
                    FrameKind::Command | FrameKind::Measurement | FrameKind::Truth | FrameKind::BenchRequest
                ) && usize::from(h.num_tables) != self.num_tables =>
            {
                self.stats.frames_malformed = self.stats.frames_malformed.saturating_add(1);
                return Ok(Handled::Dropped);
            }
            Ok(h) => h,
            Err(FrameError::WrongVersion(_)) => {
                self.stats.reject(Rejection::WrongVersion);
                return Ok(Handled::Dropped);
            }
            Err(e) if e.is_auth() => {
                self.stats.reject(Rejection::Unauthenticated);
                return Ok(Handled::Dropped);
            }
            Err(_) => {
                self.stats.frames_malformed = self.stats.frames_malformed.saturating_add(1);
                return Ok(Handled::Dropped);
            }
        };
        let now = monotonic_ns();
        if header.kind == FrameKind::Hello {
            return self.hello(&header, from, now);
        }
        // Every other frame belongs to the live session, or to nobody.
        let Some(session) = self.session.as_mut() else {
            self.stats.reject(Rejection::WrongSession);
            return Ok(Handled::Dropped);
        };
        if from != session.peer {
            self.stats.reject(Rejection::Foreign);
            return Ok(Handled::Dropped);
        }
        if header.session != session.id {
            self.stats.reject(Rejection::WrongSession);
            return Ok(Handled::Dropped);
        }
        match header.kind {
            FrameKind::Shutdown => {
                self.stats.frames_received = self.stats.frames_received.saturating_add(1);
                Ok(Handled::Shutdown)
            }
            FrameKind::Command => {
                if protocol::payload(frame, &mut self.payload_in).is_err() {
                    self.stats.frames_malformed = self.stats.frames_malformed.saturating_add(1);
                    return Ok(Handled::Dropped);
                }
                let arrival = self.window.record(header.sequence);
                if arrival == Arrival::TooFarAhead {
                    self.stats.reject(Rejection::TooFarAhead);
                    return Ok(Handled::Dropped);
                }
                session.last_seen_ns = now;
                self.last_command_ns = Some(now);
                self.stats.frames_received = self.stats.frames_received.saturating_add(1);
                match arrival {
                    Arrival::InOrder => self.step_and_reply(header.sequence, 0, from)?,
                    Arrival::Gap { missing } => {
                        self.stats.frames_lost = self.stats.frames_lost.saturating_add(missing);
                        self.step_and_reply(header.sequence, status::GAP_BEFORE, from)?;
                    }
                    Arrival::Duplicate => {
                        self.stats.frames_duplicated = self.stats.frames_duplicated.saturating_add(1);
                        if self.last_reply_seq == Some(header.sequence) {
                            self.reply(header.sequence, self.last_reply_status | status::REPLAY, from)?;
                        }
                    }
                    Arrival::Reordered | Arrival::TooOld => {
                        self.stats.frames_reordered = self.stats.frames_reordered.saturating_add(1);
                    }
                    Arrival::TooFarAhead => {}
                }
                Ok(Handled::Accepted)
            }
            FrameKind::BenchRequest => {
                let mut p = [0.0; bench_frames::REQUEST_VALUES];
                if protocol::payload(frame, &mut p).is_err() {
                    self.stats.frames_malformed = self.stats.frames_malformed.saturating_add(1);
                    return Ok(Handled::Dropped);
                }
                let arrival = self.bench_window.record(header.sequence);
                if arrival == Arrival::TooFarAhead {
                    self.stats.reject(Rejection::TooFarAhead);
                    return Ok(Handled::Dropped);
                }
                session.last_seen_ns = now;
                self.stats.frames_received = self.stats.frames_received.saturating_add(1);
                self.bench_request(header.sequence, arrival, &p, now, from)?;
                Ok(Handled::Accepted)
            }
            // Frames a server should never receive.
            FrameKind::Measurement
            | FrameKind::HelloAck
            | FrameKind::Truth
            | FrameKind::Hello
            | FrameKind::BenchData
            | FrameKind::BenchTuning
            | FrameKind::BenchRefused => {
                self.stats.frames_malformed = self.stats.frames_malformed.saturating_add(1);
                Ok(Handled::Dropped)
            }
        }
    }

    /// A Hello: opens a session when none is live (or its controller has been silent for
    /// `session_takeover`); repeated by the session's controller with the same nonce, it is
    /// answered again with the same id; from anyone else while the session is live, dropped.
    fn hello(&mut self, header: &FrameHeader, from: SocketAddr, now: u64) -> Result<Handled, RtError> {
        let takeover_ns = self.config.session_takeover.as_nanos().min(u128::from(u64::MAX)) as u64;
        let id = match self.session {
            Some(s) if s.peer == from && s.nonce == header.sequence => s.id,
            Some(s) if s.peer != from && now.saturating_sub(s.last_seen_ns) < takeover_ns => {
                self.stats.reject(Rejection::WrongSession);
                return Ok(Handled::Dropped);
            }
            _ => {
                let id = random_session_id().map_err(|e| RtError::Random(e.to_string()))?;
                self.window.reset();
                self.last_reply_seq = None;
                self.bench_window.reset();
                self.bench_cache = None;
                self.last_command_ns = None;
                self.sessions = self.sessions.saturating_add(1);
                self.want_truth =
                    header.status & status::WANT_TRUTH != 0 && self.plant.ground_truth(0).is_some();
                id
            }
        };
        self.session = Some(Session {
            id,
            peer: from,
            nonce: header.sequence,
            last_seen_ns: now,
        });
        self.stats.frames_received = self.stats.frames_received.saturating_add(1);
        let reply = FrameHeader {
            kind: FrameKind::HelloAck,
            num_tables: self.num_tables as u8,
            session: id,
            sequence: header.sequence,
            timestamp_ns: monotonic_ns(),
            status: 0,
        };
        protocol::encode_keyed(
            &reply,
            &[self.plant.period()],
            self.config.key.as_ref(),
            &mut self.tx,
        )?;
        self.send_tx(from)?;
        Ok(Handled::Accepted)
    }

    /// A bench request of the session: a new id is run (or refused) and its answer kept; a
    /// repeat of the kept id is answered from it (chunk as asked); anything older is dropped.
    fn bench_request(
        &mut self,
        id: u64,
        arrival: Arrival,
        payload: &[f64],
        now: u64,
        from: SocketAddr,
    ) -> Result<(), RtError> {
        let request = BenchRequest::from_payload(payload);
        match arrival {
            Arrival::InOrder | Arrival::Gap { .. } => {
                let outcome = self.bench_outcome(request, now);
                if matches!(outcome, BenchOutcome::Refused(_)) {
                    self.bench_refused = self.bench_refused.saturating_add(1);
                }
                self.bench_cache = Some((id, outcome));
            }
            Arrival::Duplicate if self.bench_cache.as_ref().is_some_and(|(k, _)| *k == id) => {}
            _ => {
                self.stats.frames_reordered = self.stats.frames_reordered.saturating_add(1);
                return Ok(());
            }
        }
        let chunk = match request {
            Ok(BenchRequest::Test { chunk, .. }) => chunk,
            _ => 0,
        };
        let Some((_, outcome)) = &self.bench_cache else {
            return Ok(());
        };
        let reply: (FrameKind, Vec<f64>) = match outcome {
            BenchOutcome::Record(record) => match BenchChunk::of(record, chunk) {
                Some(c) => (FrameKind::BenchData, c.to_payload().to_vec()),
                None => (
                    FrameKind::BenchRefused,
                    Refusal::InvalidRequest(1).to_payload().to_vec(),
                ),
            },
            BenchOutcome::Tuning(valve, tuning) => (
                FrameKind::BenchTuning,
                bench_frames::tuning_payload(*valve, tuning).to_vec(),
            ),
            BenchOutcome::Refused(r) => (FrameKind::BenchRefused, r.to_payload().to_vec()),
        };
        let header = FrameHeader {
            kind: reply.0,
            num_tables: self.num_tables as u8,
            session: self.session_id(),
            sequence: id,
            timestamp_ns: monotonic_ns(),
            status: 0,
        };
        protocol::encode_keyed(&header, &reply.1, self.config.key.as_ref(), &mut self.tx)?;
        self.send_tx(from)
    }

    /// Run a new bench request (never on the plant: on the valve bench).
    fn bench_outcome(
        &mut self,
        request: Result<BenchRequest, bench_frames::BadRequestField>,
        now: u64,
    ) -> BenchOutcome {
        let quiet_ns = self.config.bench_quiet.as_nanos().min(u128::from(u64::MAX)) as u64;
        let Some(bench) = self.bench.as_mut() else {
            return BenchOutcome::Refused(Refusal::NoBench);
        };
        if self
            .last_command_ns
            .is_some_and(|t| now.saturating_sub(t) < quiet_ns)
        {
            return BenchOutcome::Refused(Refusal::UnderControl);
        }
        match request {
            Err(bench_frames::BadRequestField(i)) => BenchOutcome::Refused(Refusal::InvalidRequest(i)),
            Ok(BenchRequest::InstalledTuning { valve }) => match bench.installed_tuning(valve) {
                Ok(t) => BenchOutcome::Tuning(valve, t),
                Err(e) => BenchOutcome::Refused(Refusal::of(&e)),
            },
            Ok(BenchRequest::Test { test, .. }) => match bench.run_test(&test) {
                Ok(record) => {
                    self.bench_tests = self.bench_tests.saturating_add(1);
                    BenchOutcome::Record(record)
                }
                Err(e) => BenchOutcome::Refused(Refusal::of(&e)),
            },
        }
    }

    fn session_id(&self) -> u64 {
        self.session.map_or(0, |s| s.id)
    }

    fn step_and_reply(&mut self, sequence: u64, mut flags: u32, from: SocketAddr) -> Result<(), RtError> {
        for (j, c) in self.commands.iter_mut().enumerate() {
            let mut ch = [0.0; COMMAND_CHANNELS];
            ch.copy_from_slice(&self.payload_in[j * COMMAND_CHANNELS..(j + 1) * COMMAND_CHANNELS]);
            *c = TableCommand::from_channels(&ch);
        }
        self.steps = self.steps.saturating_add(1);
        match self.plant.step(&self.commands, &mut self.measurements) {
            Ok(()) => self.last_good.copy_from_slice(&self.measurements),
            Err(_) => {
                self.plant_errors = self.plant_errors.saturating_add(1);
                flags |= status::PLANT_ERROR;
            }
        }
        for (j, m) in self.last_good.iter().enumerate() {
            let mut ch = [0.0; MEASUREMENT_CHANNELS];
            m.to_channels(&mut ch);
            self.payload_out[j * MEASUREMENT_CHANNELS..(j + 1) * MEASUREMENT_CHANNELS].copy_from_slice(&ch);
        }
        self.last_reply_seq = Some(sequence);
        self.last_reply_status = flags;
        if self.want_truth && flags & status::PLANT_ERROR == 0 {
            self.send_truth(sequence, from)?;
        }
        self.reply(sequence, flags, from)
    }

    /// The ground truth of this step, just before its measurement (not subject to the fault
    /// plan: it is the simulation's instrument, not part of the I/O being tested).
    fn send_truth(&mut self, sequence: u64, to: SocketAddr) -> Result<(), RtError> {
        for (j, chunk) in self
            .truth_out
            .chunks_exact_mut(protocol::TRUTH_VALUES)
            .enumerate()
        {
            let truth = self.plant.ground_truth(j).unwrap_or_default();
            chunk[..6].copy_from_slice(truth.pose.as_slice());
            chunk[6..].copy_from_slice(truth.piston_force.as_slice());
        }
        let header = FrameHeader {
            kind: FrameKind::Truth,
            num_tables: self.num_tables as u8,
            session: self.session_id(),
            sequence,
            timestamp_ns: monotonic_ns(),
            status: 0,
        };
        protocol::encode_keyed(
            &header,
            &self.truth_out,
            self.config.key.as_ref(),
            &mut self.truth_tx,
        )?;
        self.stats.frames_sent = self.stats.frames_sent.saturating_add(1);
        send_ignoring_refused(&self.socket, &self.truth_tx, to)
    }

    fn reply(&mut self, sequence: u64, flags: u32, to: SocketAddr) -> Result<(), RtError> {
        let header = FrameHeader {
            kind: FrameKind::Measurement,
            num_tables: self.num_tables as u8,
            session: self.session_id(),
            sequence,
            timestamp_ns: monotonic_ns(),
            status: flags,
        };
        protocol::encode_keyed(&header, &self.payload_out, self.config.key.as_ref(), &mut self.tx)?;
        match self.config.faults.action(sequence) {
            FaultAction::Send => self.send_tx(to),
            FaultAction::Drop => Ok(()),
            FaultAction::Duplicate => {
                self.send_tx(to)?;
                self.send_tx(to)
            }
            FaultAction::Corrupt => {
                corrupt(&mut self.tx);
                self.send_tx(to)
            }
            FaultAction::Delay(ns) => {
                // One delayed frame at a time; a newer delay flushes the older one first.
                if let Some((_, addr)) = self.delayed_until.take() {
                    self.stats.frames_sent = self.stats.frames_sent.saturating_add(1);
                    let _ = self.socket.send_to(&self.delayed, addr);
                }
                self.delayed.clear();
                self.delayed.extend_from_slice(&self.tx);
                self.delayed_until = Some((monotonic_ns().saturating_add(ns), to));
                Ok(())
            }
        }
    }

    fn release_delayed(&mut self, now: u64) -> Result<(), RtError> {
        if let Some((release, addr)) = self.delayed_until
            && now >= release
        {
            self.delayed_until = None;
            self.stats.frames_sent = self.stats.frames_sent.saturating_add(1);
            send_ignoring_refused(&self.socket, &self.delayed, addr)?;
        }
        Ok(())
    }

    fn send_tx(&mut self, to: SocketAddr) -> Result<(), RtError> {
        self.stats.frames_sent = self.stats.frames_sent.saturating_add(1);
        send_ignoring_refused(&self.socket, &self.tx, to)
    }
}

#[derive(Debug, PartialEq, Eq)]
enum Handled {
    /// A frame of the session (or a Hello that opened or repeated it).
    Accepted,
    /// Counted and dropped.
    Dropped,
    /// The session's controller asked to stop.
    Shutdown,
}

/// A client that went away makes the kernel report ECONNREFUSED on a later call: not our error.
fn send_ignoring_refused(socket: &UdpSocket, bytes: &[u8], to: SocketAddr) -> Result<(), RtError> {
    match socket.send_to(bytes, to) {
        Ok(_) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => Ok(()),
        Err(e) => Err(RtError::io("sending a measurement frame")(e)),
    }
}

pub(crate) fn is_timeout(e: &std::io::Error) -> bool {
    matches!(
        e.kind(),
        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
    )
}
