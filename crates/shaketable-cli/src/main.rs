//! `shaketable`: design, simulate and control multi-table electro-hydraulic shaking tables.

mod cmd;
mod csv;
#[cfg(test)]
mod doc_commands;
mod jobs;
mod limits;
mod link_args;
mod output;
mod plot;
mod progress;
mod report;
mod rig_args;
mod scenario_io;
mod stop_signal;

use clap::{Parser, Subcommand};

/// Design, simulate and control multi-table electro-hydraulic earthquake shaking tables
/// (after Zhang et al., Appl. Sci. 2016, 6, 220).
#[derive(Debug, Parser)]
#[command(
    name = "shaketable",
    version,
    about,
    long_about = None,
    after_help = "Exit status: 0 when everything ran to the end; 3 when a run completed (report written) \
but a controller variant tripped the safety interlocks (`run`, `control`; for `control` also after an \
operator stop by SIGINT/SIGTERM or a lost plant server; for `tune-valves` after an operator stop, \
the valves tuned by then reported); 1 on errors (bad \
input, I/O, a failed plant or link); 2 on usage errors (unknown flag, missing argument, a flag's value outside its range); \
128 + the signal number when `control` gets a second SIGINT/SIGTERM during its ramp-down."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Largest memory a request may need, MB (1 to 16777216): every command estimates what it
    /// will allocate (a run's recording, a drive's samples, ...) and refuses above this,
    /// saying the estimate.
    #[arg(
        long,
        global = true,
        env = limits::ENV_MAX_MEMORY_MB,
        default_value_t = limits::DEFAULT_MAX_MEMORY_MB,
        value_parser = clap::value_parser!(u64).range(1..=limits::MAX_MEMORY_MB)
    )]
    max_memory_mb: u64,
}

/// The error and its causes, joined by `: `, each cause left out when the text so far already
/// ends with it (an error whose message repeats its source would otherwise say it twice).
fn error_text(err: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in err.chain() {
        let part = cause.to_string();
        if text.ends_with(&part) {
            continue;
        }
        if !text.is_empty() {
            text.push_str(": ");
        }
        text.push_str(&part);
    }
    text
}

#[derive(Debug, Subcommand)]
enum Command {
    /// The project's main job on its built-in default: the paper's system, end to end.
    Demo(cmd::demo::Args),
    /// Hydraulic design of section 2 (cylinders, valves, gravity balance, power supply).
    Design(cmd::design::Args),
    /// Run a scenario on the simulated plant and compare controller variants.
    Run(cmd::run::Args),
    /// Run a scenario over a grid or random sample of plant and controller parameters (in
    /// parallel) and tabulate the metrics: how robust is a tuning?
    Sweep(cmd::sweep::Args),
    /// Tune every servo valve of a table to a common step response (paper 4.1).
    TuneValves(cmd::tune_valves::Args),
    /// Tune the synchronization controller (SMC/ASMC) on the simulated plant.
    TuneSync(cmd::tune_sync::Args),
    /// Identify an ARX model from recorded input/output data (RLS and batch least squares).
    Identify(cmd::identify::Args),
    /// Design the ZPETC inverse of a z-domain model.
    Inverse(cmd::inverse::Args),
    /// The five-step commissioning procedure of section 3.
    Commission(cmd::commission::Args),
    /// Iterate the drive offline until the tables reproduce the scenario's reference (TRS vs
    /// RRS, time-history and sync errors): FRF by periodic multisine, regularised inverse
    /// update in common and differential coordinates, at reduced level then full.
    Iterate(cmd::iterate::Args),
    /// Welch H1 frequency response with coherence from a CSV.
    Frf(cmd::frf::Args),
    /// Response spectra of an acceleration record.
    Spectrum(cmd::spectrum::Args),
    /// Turn an acceleration record into a displacement drive the table can play.
    Drive(cmd::drive::Args),
    /// Serve the simulated plant behind the UDP I/O link (hardware in the loop).
    PlantServer(cmd::plant_server::Args),
    /// Write the rig file of a plant: what the gain design reads of each table.
    Describe(cmd::describe::Args),
    /// Run the controller in real time against a plant over the I/O link.
    Control(cmd::control::Args),
}

fn main() -> std::process::ExitCode {
    // Die quietly on a closed pipe (`shaketable ... | head`), as command-line tools do, instead
    // of panicking in println!.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    limits::set_max_memory_mb(cli.max_memory_mb);
    let result = match cli.command {
        Command::Demo(a) => cmd::demo::run(a),
        Command::Design(a) => cmd::design::run(a),
        Command::Run(a) => cmd::run::run(a),
        Command::Sweep(a) => cmd::sweep::run(a),
        Command::TuneValves(a) => cmd::tune_valves::run(a),
        Command::TuneSync(a) => cmd::tune_sync::run(a),
        Command::Identify(a) => cmd::identify::run(a),
        Command::Inverse(a) => cmd::inverse::run(a),
        Command::Commission(a) => cmd::commission::run(a),
        Command::Iterate(a) => cmd::iterate::run(a),
        Command::Frf(a) => cmd::frf::run(a),
        Command::Spectrum(a) => cmd::spectrum::run(a),
        Command::Drive(a) => cmd::drive::run(a),
        Command::PlantServer(a) => cmd::plant_server::run(a),
        Command::Describe(a) => cmd::describe::run(a),
        Command::Control(a) => cmd::control::run(a),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(err)
            if err.downcast_ref::<output::VariantsTripped>().is_some()
                || err.downcast_ref::<output::StoppedByOperator>().is_some() =>
        {
            eprintln!("note: {}", error_text(&err));
            std::process::ExitCode::from(output::EXIT_TRIPPED)
        }
        Err(err) => {
            eprintln!("error: {}", error_text(&err));
            std::process::ExitCode::FAILURE
        }
    }
}
