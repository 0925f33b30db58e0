//! `cdpm_launch FILE [--compose] [--runs DIR]`

use std::path::PathBuf;
use std::process::ExitCode;

use cdpm_launch::run::{Mode, launch};
use clap::Parser;

/// Starts the cdpm graph of a launch file, runs its scenario, records it and writes
/// `runs/<name>/summary.json`.
#[derive(Parser)]
#[command(version)]
struct Cli {
    /// Launch file (launch_scripts/*.yaml).
    file: PathBuf,
    /// Run every node in this process on one DDS participant instead of one process each.
    #[arg(long)]
    compose: bool,
    /// Folder that receives `<name>/summary.json`.
    #[arg(long, default_value = "runs")]
    runs: PathBuf,
}

/// 128 + SIGINT, as a shell reports an interrupted command.
const INTERRUPTED: u8 = 130;

fn main() -> ExitCode {
    let cli = Cli::parse();
    let runtime = match tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
    {
        Ok(runtime) => runtime,
        Err(e) => {
            eprintln!("cdpm_launch: cannot start the async runtime: {e}");
            return ExitCode::FAILURE;
        }
    };
    let mode = if cli.compose {
        Mode::Compose
    } else {
        Mode::Processes
    };
    match runtime.block_on(launch(&cli.file, mode, &cli.runs)) {
        Ok(outcome) => {
            let Some(s) = &outcome.summary else {
                eprintln!(
                    "cdpm_launch: interrupted before the first tick; no summary, the recording is in {}",
                    outcome.directory.display()
                );
                return ExitCode::from(INTERRUPTED);
            };
            let clearance = &s.clearance;
            let waited = if clearance.prepositioning_s > 0.0 {
                format!(
                    " after waiting {} s at the start for the carriages ({} ticks below meanwhile)",
                    clearance.prepositioning_s, clearance.ticks_below_while_prepositioning
                )
            } else {
                String::new()
            };
            let workspace = s.workspace.as_ref().map_or(String::new(), |w| {
                format!(
                    "; workspace {:.3} → {:.3} m³",
                    w.initial_volume_m3, w.final_volume_m3
                )
            });
            println!(
                "{} ticks; {} moves, {} held at a limit; closest pair {:.4} m ({} ticks below {} m{}); \
                 tensions {:.2}–{:.2} N, {} infeasible ticks{}; summary: {}",
                s.ticks,
                s.events.len(),
                s.at_limit.len(),
                clearance.cable_cable_min_m,
                clearance.ticks_below_threshold,
                s.threshold_m,
                waited,
                s.tension.min_n,
                s.tension.max_n,
                s.tension.infeasible_ticks,
                workspace,
                outcome.directory.join("summary.json").display()
            );
            if outcome.interrupted {
                eprintln!("cdpm_launch: interrupted; the summary covers the ticks run until then");
                ExitCode::from(INTERRUPTED)
            } else {
                ExitCode::SUCCESS
            }
        }
        Err(e) => {
            eprintln!("cdpm_launch: {e}");
            ExitCode::FAILURE
        }
    }
}
