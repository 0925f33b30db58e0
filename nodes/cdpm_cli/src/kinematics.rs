//! `cdpm ik` and `cdpm fk`: inverse and forward kinematics at one pose.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Result, bail};
use cdpm_core::tension::{Objective, TensionAllocator};
use cdpm_core::{FkOptions, ForwardKinematics, Pose};
use serde_json::json;

use crate::args::{RobotAtPose, heights, load_robot, parse_per_cable, parse_pose};

#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct IkArgs {
    #[command(flatten)]
    at: RobotAtPose,
    /// Print JSON on stdout.
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct FkArgs {
    /// Robot description (YAML).
    #[arg(long)]
    robot: PathBuf,
    /// Cable lengths l1,..,ln (m).
    #[arg(long, allow_hyphen_values = true)]
    lengths: String,
    /// Carriage heights z1,..,zn (m).
    #[arg(long, allow_hyphen_values = true)]
    rails: String,
    /// Initial guess x,y,z[,roll,pitch,yaw]; default: centre of the workspace box, level.
    #[arg(long, allow_hyphen_values = true)]
    initial: Option<String>,
    /// Print JSON on stdout.
    #[arg(long)]
    json: bool,
}

/// `cdpm ik`: lengths, unit vectors, structure matrix and feasibility at the pose.
pub fn run_ik(args: &IkArgs) -> Result<()> {
    let (robot, pose, z, g) = args.at.load()?;
    let feasible = TensionAllocator::new(&robot, Objective::MinimumNorm).is_feasible(&g.structure);
    if args.json {
        let out = json!({
            "robot": robot.name,
            "pose": pose_json(&pose),
            "rails": z,
            "lengths": g.lengths,
            "unit_vectors": g.directions.column_iter().map(|c| [c[0], c[1], c[2]]).collect::<Vec<_>>(),
            "structure_matrix": g.structure.row_iter().map(|r| r.iter().copied().collect::<Vec<_>>()).collect::<Vec<_>>(),
            "wrench_feasible": feasible,
        });
        say!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        say!("{:<10} {:>10} {:>10}", "cable", "z (m)", "length (m)");
        for (i, cable) in robot.cables.iter().enumerate() {
            say!("{:<10} {:>10.4} {:>10.6}", cable.name, z[i], g.lengths[i]);
        }
        say!("wrench-feasible: {}", if feasible { "yes" } else { "no" });
    }
    Ok(())
}

/// `cdpm fk`: the pose that the lengths and heights give.
pub fn run_fk(args: &FkArgs) -> Result<()> {
    let robot = load_robot(&args.robot)?;
    let lengths = parse_per_cable(&robot, "--lengths", &args.lengths)?;
    if let Some(k) = lengths.iter().position(|&l| l <= 0.0) {
        bail!("--lengths: item {} must be > 0, got {}", k + 1, lengths[k]);
    }
    let z = heights(&robot, Some(&args.rails))?;
    let initial = match &args.initial {
        Some(text) => parse_pose("--initial", text)?,
        None => Pose::from_position(robot.workspace_box.center()),
    };
    let sol = ForwardKinematics::new(&robot).solve(
        &robot,
        &lengths,
        &z,
        &initial,
        &FkOptions::new(&robot),
    );
    if args.json {
        let out = json!({
            "pose": pose_json(&sol.pose),
            "iterations": sol.iterations,
            "residual_norm": sol.residual_norm,
            "converged": sol.converged,
        });
        say!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        let p = sol.pose.position;
        let [r, pi, y] = sol.pose.rpy();
        say!("position (m): {:.9} {:.9} {:.9}", p.x, p.y, p.z);
        say!("rpy (rad):    {r:.9} {pi:.9} {y:.9}");
        say!(
            "{} after {} iterations, residual {:.3e} m",
            if sol.converged {
                "converged"
            } else {
                "NOT converged"
            },
            sol.iterations,
            sol.residual_norm
        );
    }
    Ok(())
}

/// A pose as JSON: position, roll-pitch-yaw and the quaternion.
pub fn pose_json(pose: &Pose) -> serde_json::Value {
    let q = pose.orientation.quaternion();
    json!({
        "position": [pose.position.x, pose.position.y, pose.position.z],
        "rpy": pose.rpy(),
        "quaternion_xyzw": [q.i, q.j, q.k, q.w],
    })
}
