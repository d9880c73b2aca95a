//! The link under attack and under loss, end to end with real processes: a rogue local socket
//! cannot disturb a `control` run; SIGINT on `control` is an operator stop (ramp-down through the
//! interlock, Shutdown to the server, full report, exit 3); a `kill -9`ed plant server trips link
//! loss and the report is still written (exit 3), with `--no-timing-trips` too.
//!
//! Where the expected numbers come from: the rogue run is compared with the same lockstep run
//! without the rogue (lockstep runs are deterministic: `hil::control_in_lockstep_equals_the_offline_run_exactly`);
//! the link-loss count 5 is `InterlockParams::paper_defaults().max_consecutive_stale`; the ramp
//! durations are the `--ramp` given; exit status 3 is `EXIT_TRIPPED` (src/output.rs).

use std::io::{BufRead, BufReader, Read};
use std::net::UdpSocket;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdout, Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use serde_json::Value;
use shaketable::control::interlock::InterlockParams;
use shaketable_rt::protocol::{self, FrameHeader, FrameKind};

const BIN: &str = env!("CARGO_BIN_EXE_shaketable");
/// `EXIT_TRIPPED` of crates/shaketable-cli/src/output.rs.
const EXIT_TRIPPED: i32 = 3;

fn scenario() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/hil-sine.toml")
}

fn out_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("shaketable-link-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// A plant server child (JSON output) and its address.
fn plant_server() -> (Child, BufReader<ChildStdout>, String) {
    let mut child = Command::new(BIN)
        .args([
            "plant-server",
            "--bind",
            "127.0.0.1:0",
            "--idle-timeout",
            "20",
            "--format",
            "json",
        ])
        .arg(scenario())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdout = BufReader::new(child.stdout.take().unwrap());
    let mut line = String::new();
    stdout.read_line(&mut line).unwrap();
    let v: Value = serde_json::from_str(&line).expect("listening line");
    let addr = v["listening"].as_str().unwrap().to_string();
    (child, stdout, addr)
}

/// The server's summary (the JSON document after the listening line) once it has stopped.
fn server_summary(mut child: Child, mut stdout: BufReader<ChildStdout>) -> Value {
    let mut rest = String::new();
    stdout.read_to_string(&mut rest).unwrap();
    assert!(child.wait().unwrap().success(), "plant server failed");
    serde_json::from_str(&rest).expect("summary JSON")
}

fn control(addr: &str, out: &Path, extra: &[&str]) -> Command {
    let mut c = Command::new(BIN);
    c.args([
        "control",
        "--plant",
        addr,
        "--lockstep",
        "--format",
        "json",
        "--no-csv",
    ])
    .args(extra)
    .arg("--out")
    .arg(out)
    .arg(scenario())
    .stdout(Stdio::piped())
    .stderr(Stdio::piped());
    c
}

/// `control` connects to the plant before it creates its output directory: once the directory
/// exists the session is live.
fn wait_until_connected(out: &Path) {
    let start = Instant::now();
    while !out.exists() {
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "control never connected"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn json_of(stdout: &[u8]) -> Value {
    serde_json::from_slice(stdout).expect("JSON on stdout")
}

fn frame(kind: FrameKind, session: u64, sequence: u64) -> Vec<u8> {
    let mut bytes = Vec::new();
    protocol::encode(
        &FrameHeader {
            kind,
            num_tables: 2,
            session,
            sequence,
            timestamp_ns: 0,
            status: 0,
        },
        &vec![0.0; kind.payload_values(2)],
        &mut bytes,
    )
    .unwrap();
    bytes
}

#[test]
fn a_rogue_local_socket_changes_nothing_in_a_control_run() {
    // The run without the rogue: the reference.
    let (server, stdout, addr) = plant_server();
    let clean = control(&addr, &out_dir("clean"), &[]).output().unwrap();
    assert!(
        clean.status.success(),
        "{}",
        String::from_utf8_lossy(&clean.stderr)
    );
    let clean_summary = server_summary(server, stdout);
    assert_eq!(clean_summary["link"]["frames_rejected"], 0);

    // The same run with a rogue sending every kind of frame (Shutdown and Hello included) at
    // sequences 0, 2^63 and u64::MAX, under sessions 0 and a guessed one, all run long.
    let (server, stdout, addr) = plant_server();
    let out = out_dir("rogue");
    let child = control(&addr, &out, &[]).spawn().unwrap();
    wait_until_connected(&out);
    let stop = Arc::new(AtomicBool::new(false));
    let rogue = {
        let (stop, addr) = (Arc::clone(&stop), addr.clone());
        std::thread::spawn(move || {
            let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
            let kinds = [
                FrameKind::Shutdown,
                FrameKind::Command,
                FrameKind::Hello,
                FrameKind::Measurement,
                FrameKind::HelloAck,
                FrameKind::Truth,
            ];
            let mut sent = 0u64;
            while !stop.load(Ordering::Relaxed) {
                let i = sent as usize;
                let seq = [0, 1 << 63, u64::MAX][i % 3];
                let session = [0, 0x5EED_5EED][(i / 3) % 2];
                if sock
                    .send_to(&frame(kinds[i % kinds.len()], session, seq), &addr)
                    .is_ok()
                {
                    sent += 1;
                }
                std::thread::sleep(Duration::from_micros(300));
            }
            sent
        })
    };
    let attacked = child.wait_with_output().unwrap();
    stop.store(true, Ordering::Relaxed);
    let sent = rogue.join().unwrap();
    assert!(
        attacked.status.success(),
        "{}",
        String::from_utf8_lossy(&attacked.stderr)
    );
    let summary = server_summary(server, stdout);

    let (a, b) = (json_of(&clean.stdout), json_of(&attacked.stdout));
    assert_eq!(b["trip"], Value::Null, "no link-loss trip: {}", b["trip"]);
    assert_eq!(b["ticks"], a["ticks"]);
    assert_eq!(b["link"]["stale_steps"], 0);
    for key in ["tracking", "sync", "forces"] {
        assert!(!a["variants"][0][key].is_null(), "{key} missing");
        assert_eq!(
            a["variants"][0][key], b["variants"][0][key],
            "{key} metrics differ with the rogue"
        );
    }
    let link = &summary["link"];
    let rejected = link["frames_rejected"].as_u64().unwrap();
    assert!(rejected >= 50, "the rogue's frames reached the server: {link}");
    assert!(rejected <= sent, "{rejected} counted, {sent} sent");
    assert_eq!(
        rejected,
        link["frames_foreign"].as_u64().unwrap() + link["frames_wrong_session"].as_u64().unwrap(),
        "every rogue frame is foreign (or a Hello refused while the session is live): {link}"
    );
    assert_eq!(summary["stop_reason"], "shutdown");
    assert_eq!(summary["sessions"], 1);
    assert_eq!(summary["steps"], clean_summary["steps"]);
    assert_eq!(link["frames_lost"], 0);
}

fn signal(child: &Child, sig: libc::c_int) {
    // SAFETY: plain kill(2) on our own child's pid.
    let rc = unsafe { libc::kill(child.id() as libc::pid_t, sig) };
    assert_eq!(rc, 0);
}

#[test]
fn sigint_on_control_ramps_down_sends_shutdown_and_writes_the_full_report() {
    let (server, stdout, addr) = plant_server();
    let out = out_dir("sigint");
    // 30 s of reference: the signal surely comes mid-run. The CSV is wanted here.
    let mut cmd = Command::new(BIN);
    cmd.args(["control", "--plant", &addr, "--lockstep", "--format", "json"])
        .args(["--duration", "30", "--ramp", "0.2", "--out"])
        .arg(&out)
        .arg(scenario())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let child = cmd.spawn().unwrap();
    wait_until_connected(&out);
    std::thread::sleep(Duration::from_millis(300));
    signal(&child, libc::SIGINT);
    let done = child.wait_with_output().unwrap();
    assert_eq!(
        done.status.code(),
        Some(EXIT_TRIPPED),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    let doc = json_of(&done.stdout);
    let trip = &doc["trip"];
    assert_eq!(trip["cause"], "operator_stop", "{trip}");
    let (t0, rest) = (
        trip["time_s"].as_f64().unwrap(),
        trip["rest_time_s"].as_f64().unwrap(),
    );
    assert!(t0 > 0.0 && t0 < 30.0, "stopped mid-run at {t0}");
    assert!(
        (rest - t0 - 0.2).abs() < 1.5e-3,
        "ramp of --ramp 0.2 s: {t0} -> {rest}"
    );
    // The ramp was driven through the link and recorded: one CSV row per tick.
    let ticks = doc["ticks"].as_u64().unwrap();
    let csv = std::fs::read_to_string(out.join("asmc.csv")).unwrap();
    assert_eq!(csv.lines().count() as u64, ticks + 1);
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("OperatorStop") || report.contains("operator"),
        "{report}"
    );
    assert!(
        !doc["variants"][0]["tracking"].as_array().unwrap().is_empty(),
        "metrics up to the stop"
    );
    // The server stopped because control said Shutdown, after exactly the ticks run (+1 start,
    // + the hold in which the feedback zero was taken).
    let summary = server_summary(server, stdout);
    assert_eq!(summary["stop_reason"], "shutdown");
    let hold = doc["zero_hold_ticks"].as_u64().unwrap();
    assert_eq!(
        hold,
        shaketable::control::base::DEFAULT_FEEDBACK_ZERO_SAMPLES as u64
    );
    assert_eq!(summary["steps"].as_u64().unwrap(), ticks + hold + 1);
}

#[test]
fn a_second_sigint_ends_control_at_once() {
    let (mut server, _stdout, addr) = plant_server();
    let out = out_dir("sigint2");
    // A 30 s ramp would keep the first stop busy far longer than this test waits.
    let child = control(&addr, &out, &["--duration", "30", "--ramp", "30"])
        .spawn()
        .unwrap();
    wait_until_connected(&out);
    std::thread::sleep(Duration::from_millis(200));
    signal(&child, libc::SIGINT);
    std::thread::sleep(Duration::from_millis(200));
    let second = Instant::now();
    signal(&child, libc::SIGINT);
    let done = child.wait_with_output().unwrap();
    assert!(
        second.elapsed() < Duration::from_secs(2),
        "{:?}",
        second.elapsed()
    );
    assert_eq!(done.status.code(), Some(128 + libc::SIGINT));
    server.kill().unwrap();
    server.wait().unwrap();
}

/// `control` against a plant server that is `kill -9`ed 300 ms into a 30 s run, with `extra`
/// flags: the exit status must be 3 with a `link_loss` trip after `stale_limit` stale ticks, the
/// ramp commanded to its end and recorded as unanswered, and the full report written.
fn killed_plant_server_case(name: &str, extra: &[&str], stale_limit: u32) {
    let (mut server, _stdout, addr) = plant_server();
    let out = out_dir(name);
    // A short reply timeout so a stale tick costs little even if no ICMP error comes back; a
    // 50 ms ramp to nobody.
    let mut cmd = Command::new(BIN);
    cmd.args(["control", "--plant", &addr, "--lockstep", "--format", "json"])
        .args(["--duration", "30", "--ramp", "0.05", "--out"])
        .arg(&out)
        .args(extra)
        .arg(scenario())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let child = cmd.spawn().unwrap();
    wait_until_connected(&out);
    std::thread::sleep(Duration::from_millis(300));
    server.kill().unwrap(); // SIGKILL
    server.wait().unwrap();
    let done = child.wait_with_output().unwrap();
    assert_eq!(
        done.status.code(),
        Some(EXIT_TRIPPED),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    let doc = json_of(&done.stdout);
    let trip = &doc["trip"];
    assert_eq!(trip["cause"], "link_loss", "{trip}");
    assert_eq!(
        trip["value"],
        f64::from(stale_limit),
        "tripped on the configured stale count"
    );
    assert!(
        trip["rest_time_s"].is_number(),
        "the ramp was commanded to its end"
    );
    // Every tick from the loss on is stale: the trip's count, then the 50 ms ramp, in one run
    // (a late answer before the kill, on a loaded host with a short timeout, adds to the total).
    let link = &doc["link"];
    let stale = link["stale_steps"].as_u64().unwrap();
    let run = link["max_consecutive_stale"].as_u64().unwrap();
    assert!(run >= u64::from(stale_limit) + 50, "{link}");
    assert!(stale >= run, "{link}");
    // The report says the ramp did not reach the plant: 50 ms = 50 ramp ticks, none answered.
    let ramp = &doc["ramp_link"];
    assert!(ramp["ticks_commanded"].as_u64().unwrap() >= 50, "{ramp}");
    assert_eq!(ramp["ticks_answered"], 0, "{ramp}");
    assert!(
        !doc["variants"][0]["tracking"].as_array().unwrap().is_empty(),
        "metrics up to the loss"
    );
    assert!(out.join("report.md").exists());
    let csv = std::fs::read_to_string(out.join("asmc.csv")).unwrap();
    assert_eq!(csv.lines().count() as u64, doc["ticks"].as_u64().unwrap() + 1);
}

#[test]
fn a_killed_plant_server_trips_link_loss_and_the_report_is_still_written() {
    killed_plant_server_case(
        "kill9",
        &["--reply-timeout-us", "20000"],
        InterlockParams::paper_defaults(1e-3).max_consecutive_stale,
    );
}

/// With `--no-timing-trips` the link-loss trip waits for 1000 stale ticks (`control`'s
/// `LOST_LINK_STALE_STEPS`, the network plant's own give-up count) and then ends the run as any
/// other loss of the plant. 2 ms per stale tick at most: the 1000 ticks take 2 s or less.
#[test]
fn a_killed_plant_server_trips_link_loss_without_timing_trips_too() {
    killed_plant_server_case(
        "kill9-no-timing",
        &["--reply-timeout-us", "2000", "--no-timing-trips"],
        1000,
    );
}

#[test]
fn beyond_loopback_the_server_needs_the_key_and_every_interface_is_warned_about() {
    // Without a key: refused before binding, naming the option to use.
    let refused = Command::new(BIN)
        .args(["plant-server", "--bind", "0.0.0.0:0"])
        .output()
        .unwrap();
    assert_eq!(refused.status.code(), Some(1));
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(err.contains("--link-key-file"), "{err}");
    // With a key (from the environment): serves, after a warning.
    let mut child = Command::new(BIN)
        .args([
            "plant-server",
            "--bind",
            "0.0.0.0:0",
            "--link-key-env",
            "STBL_TEST_KEY",
        ])
        .env("STBL_TEST_KEY", "a key of at least sixteen bytes")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    assert!(line.starts_with("listening on 0.0.0.0:"), "{line}");
    child.kill().unwrap();
    let mut err = String::new();
    child.stderr.take().unwrap().read_to_string(&mut err).unwrap();
    child.wait().unwrap();
    assert!(
        err.contains("warning: listening on every interface (0.0.0.0)"),
        "{err}"
    );
    assert!(!err.contains("sixteen"), "the key is never printed: {err}");
}

#[test]
fn a_keyed_link_runs_with_the_key_and_refuses_a_controller_without_it() {
    let key_file = std::env::temp_dir().join(format!("shaketable-link-{}.key", std::process::id()));
    std::fs::write(&key_file, "0123456789abcdef0123456789abcdef\n").unwrap();
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&key_file, std::fs::Permissions::from_mode(0o600)).unwrap();
    }
    let mut child = Command::new(BIN)
        .args([
            "plant-server",
            "--bind",
            "127.0.0.1:0",
            "--idle-timeout",
            "20",
            "--format",
            "json",
        ])
        .arg("--link-key-file")
        .arg(&key_file)
        .arg(scenario())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut stdout = BufReader::new(child.stdout.take().unwrap());
    let mut line = String::new();
    stdout.read_line(&mut line).unwrap();
    let addr = serde_json::from_str::<Value>(&line).unwrap()["listening"]
        .as_str()
        .unwrap()
        .to_string();
    // No key: the server never answers (2 s handshake timeout), and the error says why.
    let bare = control(&addr, &out_dir("nokey"), &["--duration", "0.8"])
        .output()
        .unwrap();
    assert_eq!(bare.status.code(), Some(1));
    let err = String::from_utf8_lossy(&bare.stderr);
    assert!(err.contains("requires a link key"), "{err}");
    // The same key: the run completes.
    let key_arg = key_file.to_str().unwrap();
    let keyed = control(
        &addr,
        &out_dir("key"),
        &["--duration", "0.8", "--link-key-file", key_arg],
    )
    .output()
    .unwrap();
    assert!(
        keyed.status.success(),
        "{}",
        String::from_utf8_lossy(&keyed.stderr)
    );
    let doc = json_of(&keyed.stdout);
    assert_eq!(doc["trip"], Value::Null);
    assert_eq!(doc["link"]["frames_unauthenticated"], 0);
    let summary = server_summary(child, stdout);
    assert_eq!(summary["keyed"], true);
    assert_eq!(summary["sessions"], 1);
    assert!(summary["link"]["frames_unauthenticated"].as_u64().unwrap() >= 1);
    let _ = std::fs::remove_file(&key_file);
}
