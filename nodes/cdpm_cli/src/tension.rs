//! `cdpm tension`: the tension allocation at one pose.

use std::io::Write;

use anyhow::{Result, bail};
use cdpm_core::choice::Choice;
use cdpm_core::tension::{Binding, Method, Objective, TensionAllocator};
use serde_json::json;

use crate::args::{ChoiceParser, RobotAtPose};
use crate::kinematics::pose_json;

#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct TensionArgs {
    #[command(flatten)]
    at: RobotAtPose,
    /// Allocation method.
    #[arg(
        long,
        value_parser = ChoiceParser::new(describe_method),
        default_value = Method::Fast.name()
    )]
    method: Method,
    /// What to minimise among feasible tensions.
    #[arg(
        long,
        value_parser = ChoiceParser::new(describe_objective),
        default_value = Objective::MinimumNorm.name()
    )]
    objective: Objective,
    /// Print JSON on stdout.
    #[arg(long)]
    json: bool,
}

/// What each method does, for `--help`.
fn describe_method(method: Method) -> &'static str {
    match method {
        Method::Fast => "Exact null-space polygon for 8 cables (else clarabel QP)",
        Method::Qp => "clarabel QP",
        Method::Lp => "clarabel LP (the thesis' feasibility LP, as the margin LP)",
    }
}

/// What each objective minimises, for `--help`.
fn describe_objective(objective: Objective) -> &'static str {
    match objective {
        Objective::MinimumNorm => "Smallest 2-norm of the tensions",
        Objective::Centered => "Closest to the middle of each cable's limits",
    }
}

/// `cdpm tension`: the tensions at the pose, their feasibility and margin.
pub fn run(args: &TensionArgs) -> Result<()> {
    let (robot, pose, z, g) = args.at.load()?;
    let mut allocator = TensionAllocator::new(&robot, args.objective);
    let a = allocator.solve(&g.structure, args.method);
    if !a.solved {
        bail!("tension: no solver found tensions at this pose (numerical failure); no verdict");
    }
    if args.json {
        let out = json!({
            "robot": robot.name,
            "pose": pose_json(&pose),
            "rails": z,
            "method": a.method.name(),
            "tensions": a.tensions,
            "feasible": a.feasible,
            "margin": a.margin.is_finite().then_some(a.margin),
            "binding": a.binding,
        });
        say!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        say!("{:<10} {:>12} {:>8}", "cable", "tension (N)", "binds");
        for (i, cable) in robot.cables.iter().enumerate() {
            let binds = match a.binding[i] {
                Binding::Free => "",
                Binding::Lower => "min",
                Binding::Upper => "max",
            };
            say!("{:<10} {:>12.6} {:>8}", cable.name, a.tensions[i], binds);
        }
        say!(
            "{} (method {}), margin {:.6} N",
            if a.feasible { "feasible" } else { "INFEASIBLE" },
            a.method.name(),
            a.margin
        );
    }
    Ok(())
}
