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
use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::Context;
use shaketable::hydraulics::BENCH_SUBSTEP_S;
use shaketable::plant::{MultiTablePlant, PlantParams};
use shaketable_rt::{PlantServer, ServerConfig};

use crate::link_args::LinkArgs;
use crate::output::{Format, print_json, read_text};
use crate::scenario_io::{Overrides, from_text};

/// Arguments of `shaketable plant-server`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Address to listen on (UDP). Port 0 picks a free port; the bound address is printed.
    /// An address other than loopback needs the link key (--link-key-file or --link-key-env).
    #[arg(long, default_value = "127.0.0.1:9000")]
    pub bind: String,
    #[command(flatten)]
    pub link: LinkArgs,
    /// Plant parameters (TOML, the `PlantParams` fields) or a scenario file (its `[plant]` table
    /// and seed are used). Default: the paper's dual-table plant.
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

/// Plant parameters from a plant file or a scenario file (told apart by its keys).
pub fn plant_params(path: Option<&Path>, seed: Option<u64>) -> anyhow::Result<PlantParams> {
    let Some(path) = path else {
        let mut p = PlantParams::default();
        if let Some(s) = seed {
            p.seed = s;
        }
        return Ok(p);
    };
    let text = read_text(path)?;
    let value: toml::Table =
        crate::scenario_io::parse_toml(&text).with_context(|| format!("{}: invalid TOML", path.display()))?;
    let is_scenario = ["variant", "reference", "duration_s"]
        .iter()
        .any(|k| value.contains_key(*k));
    let mut params = if is_scenario {
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let overrides = Overrides {
            seed,
            ..Overrides::default()
        };
        from_text(&text, &path.display().to_string(), &dir, &overrides)?.plant
    } else {
        toml::Value::Table(value).try_into::<PlantParams>().map_err(|e| {
            anyhow::anyhow!(
                "{}: invalid plant parameters: {}",
                path.display(),
                shaketable::limits::clip_to(e.message().trim(), shaketable::limits::MESSAGE_CHARS)
            )
        })?
    };
    if let (Some(s), false) = (seed, is_scenario) {
        params.seed = s;
    }
    params
        .validate()
        .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    Ok(params)
}

/// Run `shaketable plant-server`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if !matches!(args.format, Format::Text | Format::Json) {
        anyhow::bail!("--format: plant-server prints text or json");
    }
    if !(args.idle_timeout.is_finite() && args.idle_timeout > 0.0) {
        anyhow::bail!("--idle-timeout must be > 0 s, got {}", args.idle_timeout);
    }
    let params = plant_params(args.config.as_deref(), args.seed)?;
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
