//! The `main` of every cdpm node: parse the command line, start the node, run its body until it
//! ends or SIGINT/SIGTERM arrives, then drop the node so DDS peers hear it leave.
//!
//! Exit codes: 0 on a clean stop, 1 when the node cannot start or its body fails, 2 for a bad
//! command line. Every failure is one line on stderr naming the node and what was wrong.

use std::process::ExitCode;

use crate::args::{self, CommandLine};
use crate::node::{NodeSetup, RosContext, RosNode};
use crate::params::NodeConfig;
use crate::shutdown::{StopSignal, StopSignals};

/// How long a stopping node waits for its last reliable samples to be delivered.
pub const STOP_GRACE: std::time::Duration = std::time::Duration::from_millis(200);

/// Worker threads of a node process: the machine has two cores and DDS has its own threads.
const WORKER_THREADS: usize = 2;

/// Runs node `default_name` with config `C`; `body` gets the started node and the user
/// (non-ROS) arguments and runs until it returns or the process is asked to stop.
pub fn run_node<C, F>(default_name: &str, body: F) -> ExitCode
where
    C: NodeConfig,
    F: AsyncFnOnce(&mut RosNode<C>, Vec<String>) -> Result<(), String>,
{
    let CommandLine { user_args, ros } = match args::parse(std::env::args().skip(1)) {
        Ok(line) => line,
        Err(e) => {
            eprintln!("{default_name}: {e}");
            return ExitCode::from(2);
        }
    };
    init_library_logs(ros.external_lib_logs);
    let runtime = match tokio::runtime::Builder::new_multi_thread()
        .worker_threads(WORKER_THREADS)
        .enable_all()
        .build()
    {
        Ok(runtime) => runtime,
        Err(e) => {
            eprintln!("{default_name}: cannot start the async runtime: {e}");
            return ExitCode::FAILURE;
        }
    };
    runtime.block_on(async move {
        // Caught from the start: a node told to stop while it starts (a body that has not yet
        // come to its first wait) stops in order once it does, instead of dying of the signal.
        let mut signals = match StopSignals::catch() {
            Ok(signals) => signals,
            Err(e) => {
                eprintln!("{default_name}: cannot catch SIGINT and SIGTERM: {e}");
                return ExitCode::FAILURE;
            }
        };
        // Name and parameters first: a bad value stops the node before any DDS traffic.
        let started = NodeSetup::<C>::resolve(default_name, &ros).and_then(|setup| {
            RosContext::from_process_environment().and_then(|context| setup.start(&context))
        });
        let mut node = match started {
            Ok(node) => node,
            Err(e) => {
                eprintln!("{default_name}: {e}");
                return ExitCode::FAILURE;
            }
        };
        let log = node.log().clone();
        let name = node.fully_qualified_name();
        log.info(format!("started {name}"));
        let code = tokio::select! {
            ended = body(&mut node, user_args) => match ended {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    log.error(&e);
                    ExitCode::FAILURE
                }
            },
            signal = signals.next() => {
                let name = match signal {
                    StopSignal::Interrupt => "SIGINT",
                    StopSignal::Terminate => "SIGTERM",
                };
                log.info(format!("stopping on {name}"));
                ExitCode::SUCCESS
            }
        };
        // Reliable samples already written (the last log lines) get a moment to reach their
        // readers before the writers go.
        tokio::time::sleep(STOP_GRACE).await;
        // The body (and what it created) is gone; now the node leaves the graph in order.
        // RustDDS reports its own teardown steps as errors (writers removed after its event
        // loop stopped); they say nothing about the run, so they are not shown.
        log::set_max_level(log::LevelFilter::Off);
        node.shutdown().await;
        code
    })
}

/// Routes the DDS libraries' own `log` records to stderr: errors only by default, since RustDDS
/// warns on routine events (a peer without locators yet, no multicast on `lo`), or everything
/// from info up with `--enable-external-lib-logs`. `RUST_LOG` overrides both.
fn init_library_logs(verbose: bool) {
    let mut builder = env_logger::Builder::new();
    if verbose {
        builder.filter_level(log::LevelFilter::Info);
    } else {
        builder.filter_level(log::LevelFilter::Error);
    }
    builder.parse_default_env().try_init().ok();
}
