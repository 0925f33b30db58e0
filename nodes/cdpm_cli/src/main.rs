//! `cdpm`: offline tools over the core library — simulate a trajectory under a reconfiguration
//! rule, inverse and forward kinematics. Every command prints a human summary, or JSON on
//! stdout with `--json`; errors go to stderr with a non-zero exit code.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// `println!` that returns an error instead of panicking when stdout is closed or full.
macro_rules! say {
    ($($arg:tt)*) => {
        writeln!(std::io::stdout().lock(), $($arg)*)?
    };
}

// Declared after `say!`, which they use.
mod args;
mod kinematics;
mod report;
mod simulate;
mod tension;
mod workspace;

#[derive(Parser)]
#[command(
    name = "cdpm",
    version,
    about = "Reconfigurable cable-driven parallel mechanism: offline tools"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a commanded trajectory under a reconfiguration rule and summarise it.
    Simulate(simulate::SimulateArgs),
    /// Inverse kinematics: cable lengths, unit vectors and structure matrix at a pose.
    Ik(kinematics::IkArgs),
    /// Forward kinematics: the pose from cable lengths and carriage heights.
    Fk(kinematics::FkArgs),
    /// Tension allocation at a pose: tensions, feasibility, margin, binding limits.
    Tension(tension::TensionArgs),
    /// Constant-orientation wrench-feasible workspace on a grid.
    Workspace(workspace::WorkspaceArgs),
    /// Figures and their CSV from a recorded run (`runs/<name>`), with an index.html.
    Report(report::ReportArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Simulate(args) => simulate::run(args),
        Command::Ik(args) => kinematics::run_ik(args),
        Command::Fk(args) => kinematics::run_fk(args),
        Command::Tension(args) => tension::run(args),
        Command::Workspace(args) => workspace::run(args),
        Command::Report(args) => report::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        // A reader that went away (`cdpm … | head`) is not an error of ours.
        Err(e)
            if e.downcast_ref::<std::io::Error>()
                .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe) =>
        {
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
