//! `railmon`: study the railcar, and prove the monitor, on a desktop.

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
use railmon_sim::cli;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "railmon",
    version,
    about = "Railcar vibration models and the railmon onboard monitor, on a desktop."
)]
#[command(
    long_about = "Railcar vibration models and the railmon onboard monitor, on a desktop.\n\nWith no command, runs the built-in AALRT study: the AALRT preset's modes, a half-car run over the thesis's measured AALRT profile (Appendix G) at 40 km/h, and the onboard monitor on the same ride, with files in ./railmon-out/."
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Natural frequencies, mode shapes' dominant coordinates and damped poles.
    Modes(cli::modes::ModesArgs),
    /// Print a built-in vehicle as a vehicle file (TOML), to start one's own.
    Preset {
        /// aalrt or thesis.
        name: String,
    },
    /// Track files: generate synthetic profiles, check and summarise files.
    Track(cli::track::TrackArgs),
    /// Run a model along a track: time series, summary, plots.
    Simulate(Box<cli::simulate::SimulateArgs>),
    /// Many simulations over speeds and one parameter or fault scale, in parallel.
    Sweep(Box<cli::sweep::SweepArgs>),
    /// Rerun a system exported with `simulate --export-model`, and time it.
    Rerun(cli::rerun::RerunArgs),
    /// Magnitude and phase of a frequency weighting (Wk, Wd, Wb, Wc, We) as railmon runs it.
    Weighting(cli::comfort::WeightingArgs),
    /// Ride comfort of an acceleration record: ISO 2631-1, EN 12299, Sperling.
    Comfort(cli::comfort::ComfortArgs),
    /// Run the onboard monitor on a simulated ride and score it against the truth.
    Monitor(Box<cli::monitor::MonitorArgs>),
    /// Run the onboard monitor on measured rides (ride files: the accelerometer on bogie 1 and the speed).
    Analyse(cli::analyse::AnalyseArgs),
    /// Decode the monitor's frames from a byte file: one JSON line per good frame.
    Decode(cli::decode::DecodeArgs),
    /// Record what the ADXL355 on bogie 1 returns over a scenario: its raw data registers, speed and time, for the firmware's replay.
    Record(Box<cli::record::RecordArgs>),
    /// The sensor board's loop on a recording, on the host: the telemetry frames the firmware must emit from it.
    Replay(cli::replay::ReplayArgs),
    /// Which of bogie 1's suspension faults the board can tell from a healthy car within tolerance, and how soon.
    Separability(cli::separability::SeparabilityArgs),
}

/// Every option's value may be negative (`--speed -40` is then refused by
/// the option's own range, not read as an unknown `-4` flag).
fn negative_numbers(cmd: clap::Command) -> clap::Command {
    cmd.mut_args(|a| {
        if a.get_action().takes_values() {
            a.allow_negative_numbers(true)
        } else {
            a
        }
    })
    .mut_subcommands(negative_numbers)
}

fn main() -> ExitCode {
    let parsed = negative_numbers(Cli::command())
        .try_get_matches()
        .and_then(|m| Cli::from_arg_matches(&m));
    let cli = match parsed {
        Ok(cli) => cli,
        Err(e) if e.use_stderr() => {
            // One line, like every other railmon error: clap's first line,
            // and the arguments it lists under it (a missing one's name).
            let text = e.to_string();
            let mut lines = text.lines();
            let first = lines.next().unwrap_or("bad arguments");
            let named: Vec<&str> = lines
                .take_while(|l| !l.trim().is_empty())
                .filter(|l| l.starts_with("  "))
                .map(str::trim)
                .collect();
            let first = first.trim_start_matches("error: ");
            if named.is_empty() {
                eprintln!("railmon: {first} (see railmon --help)");
            } else {
                eprintln!("railmon: {first} {} (see railmon --help)", named.join(", "));
            }
            return ExitCode::from(2);
        }
        Err(e) => {
            // --help and --version.
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
    };
    railmon_sim::io::output_set::install_interrupt_handler();
    let result = match &cli.command {
        Some(Command::Modes(args)) => cli::modes::run_modes(args),
        Some(Command::Preset { name }) => cli::modes::run_preset(name),
        Some(Command::Track(args)) => cli::track::run(args),
        Some(Command::Simulate(args)) => cli::simulate::run(args),
        Some(Command::Sweep(args)) => cli::sweep::run(args),
        Some(Command::Rerun(args)) => cli::rerun::run(args),
        Some(Command::Weighting(args)) => cli::comfort::run_weighting(args),
        Some(Command::Comfort(args)) => cli::comfort::run_comfort(args),
        Some(Command::Monitor(args)) => cli::monitor::run_cmd(args),
        Some(Command::Analyse(args)) => cli::analyse::run(args),
        Some(Command::Decode(args)) => cli::decode::run(args),
        Some(Command::Record(args)) => cli::record::run(args),
        Some(Command::Replay(args)) => cli::replay::run(args),
        Some(Command::Separability(args)) => cli::separability::run(args),
        None => cli::main_job::run(&cli::main_job::default_out()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("railmon: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
