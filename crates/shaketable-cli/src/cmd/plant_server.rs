//! `shaketable plant-server`: the simulated plant behind the UDP I/O link (hardware in the loop).
//!
//! One controller period per command frame (docs/protocol.md); it sends the plant's ground truth
//! too when the controller asks for it (`Truth` frames), so `control` can score true poses; and
//! between control runs it answers valve-bench tests (`tune-valves --plant`) on the plant's
//! realised valves.
//!
//! Only the controller that opened the session drives the plant; every other frame is counted
//! and dropped (the summary says how many, and why). Beyond loopback the link key is required;
//! listening on every interface (0.0.0.0, [::]) prints a warning.

use std::io::Write;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context;
use shaketable::hydraulics::BENCH_SUBSTEP_S;
use shaketable::plant::MultiTablePlant;
use shaketable_rt::{PlantServer, ServerConfig};

use crate::link_args::LinkArgs;
use crate::output::{Format, print_json};

/// Arguments of `shaketable plant-server`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Address to listen on (UDP). Port 0 picks a free port; the bound address is printed.
    /// An address other than loopback needs the link key (--link-key-file or --link-key-env).
    #[arg(long, default_value = "127.0.0.1:9000")]
    pub bind: String,
    #[command(flatten)]
    pub link: LinkArgs,
    /// A plant file (only a `[plant]` table, as in a scenario) or a scenario file (its `[plant]`
    /// table and seed). Default: the paper's dual-table plant.
    pub config: Option<PathBuf>,
    /// Override the seed of the plant (spreads, sensor noise).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Stop after this many seconds without any frame (above 0, at most 86400).
    #[arg(long, default_value_t = 10.0, value_parser = crate::limits::positive_up_to(86_400.0, "s"))]
    pub idle_timeout: f64,
    /// Output format of the address line and of the summary printed at the end: text or json
    /// (md and csv are refused).
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

/// Run `shaketable plant-server`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if !matches!(args.format, Format::Text | Format::Json) {
        anyhow::bail!("--format: plant-server prints text or json");
    }
    if !(args.idle_timeout.is_finite() && args.idle_timeout > 0.0) {
        anyhow::bail!("--idle-timeout must be > 0 s, got {}", args.idle_timeout);
    }
    let params = crate::scenario_io::plant_source(args.config.as_deref(), args.seed)?;
    let plant = MultiTablePlant::try_new(params).context("invalid plant parameters")?;
    let bench = plant
        .valve_bench(BENCH_SUBSTEP_S)
        .context("invalid plant parameters")?;
    let key = args.link.key()?;
    let addrs: Vec<std::net::SocketAddr> = std::net::ToSocketAddrs::to_socket_addrs(args.bind.as_str())
        .with_context(|| format!("--bind {}: not an address", args.bind))?
        .collect();
    if key.is_none()
        && let Some(open) = addrs.iter().find(|a| !a.ip().is_loopback())
    {
        anyhow::bail!(
            "--bind {}: {open} is reachable beyond this machine, so the link needs a shared key: \
give --link-key-file PATH (or --link-key-env VAR) here and the same key to `control`",
            args.bind
        );
    }
    if let Some(any) = addrs.iter().find(|a| a.ip().is_unspecified()) {
        eprintln!(
            "warning: listening on every interface ({}): any host that reaches this port can send \
frames; only those tagged with the link key are accepted",
            any.ip()
        );
    }
    if let Some(k) = &key {
        eprintln!(
            "link key: sha256 {}.. (the same at both ends when the keys agree)",
            k.fingerprint()
        );
    }
    let config = ServerConfig {
        idle_timeout: Duration::from_secs_f64(args.idle_timeout),
        key,
        ..ServerConfig::default()
    };
    let mut server = PlantServer::new(plant, args.bind.as_str(), config)
        .with_context(|| format!("cannot serve on {}", args.bind))?
        .with_valve_bench(Box::new(bench));
    let addr = server.local_addr()?;
    match args.format {
        Format::Json => println!("{}", serde_json::json!({ "listening": addr.to_string() })),
        _ => println!("listening on {addr}"),
    }
    std::io::stdout().flush().ok();
    let summary = server.serve().context("plant server")?;
    match args.format {
        Format::Json => print_json(&summary)?,
        _ => {
            let l = &summary.link;
            println!(
                "stopped ({:?}): {} steps, {} plant errors, {} sessions, {} malformed frames, {} frames dropped, {} valve-bench tests ({} refused)",
                summary.stop_reason,
                summary.steps,
                summary.plant_errors,
                summary.sessions,
                l.frames_malformed,
                l.frames_rejected,
                summary.bench_tests,
                summary.bench_refused
            );
            if l.frames_rejected > 0 {
                println!(
                    "dropped: {} from other senders, {} of other sessions, {} failed authentication, {} far ahead of the sequence, {} of another protocol version",
                    l.frames_foreign,
                    l.frames_wrong_session,
                    l.frames_unauthenticated,
                    l.frames_too_far_ahead,
                    l.frames_wrong_version
                );
            }
        }
    }
    Ok(())
}
