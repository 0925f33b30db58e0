//! `cdpm simulate`: a commanded trajectory under a reconfiguration rule, summarised.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use cdpm_core::Robot;
use cdpm_core::carriages::RailModelKind;
use cdpm_core::choice::Choice;
use cdpm_core::human::{HumanConfig, ScriptedOperator};
use cdpm_core::predictive::PredictiveConfig;
use cdpm_core::reconfig::{OnLimit, OnLimitKind, ThesisRuleConfig};
use cdpm_core::simulate::{Policy, PolicyKind, Run, SimOptions, simulate_with};
use cdpm_core::trajectory::Trajectory;

use crate::args::{ChoiceParser, flag, heights, load_robot};

#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct SimulateArgs {
    /// Robot description (YAML).
    #[arg(long)]
    robot: PathBuf,
    /// Trajectory CSV with header t,x,y,z,roll,pitch,yaw (s, m, rad).
    #[arg(long)]
    trajectory: PathBuf,
    /// Reconfiguration policy.
    #[arg(
        long,
        value_parser = ChoiceParser::new(describe_policy),
        default_value = PolicyKind::Thesis.name()
    )]
    policy: PolicyKind,
    /// Cable pairs closer than this trigger a move (m).
    #[arg(long)]
    threshold: f64,
    /// Carriage step per move (m).
    #[arg(long, default_value_t = 0.1)]
    dq: f64,
    /// Time between decisions (s).
    #[arg(long, default_value_t = 0.1)]
    decision_period: f64,
    /// What to do when the carriage to move is at its limit.
    #[arg(
        long,
        value_parser = ChoiceParser::new(describe_on_limit),
        default_value = OnLimitKind::Hold.name()
    )]
    on_limit: OnLimitKind,
    /// Clearance the predictive rule aims for above the threshold (m).
    #[arg(long, default_value_t = 1e-4)]
    margin: f64,
    /// How far ahead the predictive rule checks the trajectory (s).
    #[arg(long, default_value_t = 2.0)]
    horizon: f64,
    /// The predictive rule returns the carriages home once clear by two margins.
    #[arg(long)]
    return_home: bool,
    /// Repulsive offset per metre of missing clearance (with --on-limit repulsive).
    #[arg(long, default_value_t = 1.0)]
    repulsive_gain: f64,
    /// Longest repulsive offset of the platform (m).
    #[arg(long, default_value_t = 0.05)]
    repulsive_max_offset: f64,
    /// How the carriages follow their set-points, as the plant's `rail_model` (the predictive
    /// rule predicts them).
    #[arg(
        long,
        value_parser = ChoiceParser::new(describe_rail_model),
        default_value = RailModelKind::Ideal.name()
    )]
    rail_model: RailModelKind,
    /// How fast the trajectory slows to a stop and sets off again when the platform waits for
    /// the carriages (1/s), as the trajectory node's `max_speed_change_per_s`.
    #[arg(long, default_value_t = 2.0)]
    max_speed_change: f64,
    /// A scripted operator beside the robot (YAML, as `cdpm_human_sim`'s `operator_file`):
    /// cables closer than --human-threshold to a limb hold the platform and move away.
    #[arg(long)]
    human: Option<PathBuf>,
    /// Cables closer than this to an operator's limb are too close (m).
    #[arg(long, default_value_t = 0.35)]
    human_threshold: f64,
    /// Added to every limb's radius: the tracker's uncertainty (m).
    #[arg(long, default_value_t = 0.05)]
    tracker_uncertainty: f64,
    /// Initial carriage heights z1,..,zn (m); default: the robot's home heights.
    #[arg(long, allow_hyphen_values = true)]
    rails: Option<String>,
    /// Write the JSON summary to this file.
    #[arg(long)]
    summary: Option<PathBuf>,
    /// Write one CSV row per tick (heights, lengths, closest pair, feasibility) to this file.
    #[arg(long)]
    ticks: Option<PathBuf>,
    /// Print the JSON summary on stdout instead of the human summary.
    #[arg(long)]
    json: bool,
}

/// What each policy does, for `--help`.
fn describe_policy(policy: PolicyKind) -> &'static str {
    match policy {
        PolicyKind::Thesis => {
            "Thesis Fig. 15: raise the higher carriage of each close pair by --dq"
        }
        PolicyKind::Predictive => {
            "Look --horizon ahead and move either carriage of a pair that would come close, just \
             enough (plus --margin), within speed, acceleration, limits and wrench feasibility"
        }
    }
}

/// What each rail model does, for `--help`.
fn describe_rail_model(model: RailModelKind) -> &'static str {
    match model {
        RailModelKind::Ideal => "At the set-point by the next tick (within speed and acceleration)",
        RailModelKind::SecondOrder => {
            "Second-order drives with the robot file's damping, natural frequency and limits"
        }
    }
}

/// What each behaviour at a limit does, for `--help`.
fn describe_on_limit(on_limit: OnLimitKind) -> &'static str {
    match on_limit {
        OnLimitKind::Hold => "Keep the carriage at its limit and report it",
        OnLimitKind::Repulsive => {
            "Also push the platform away along the distance gradient (leaves the trajectory)"
        }
    }
}

/// `cdpm simulate`: runs the trajectory and writes or prints its summary.
pub fn run(args: &SimulateArgs) -> Result<()> {
    let robot = load_robot(&args.robot)?;
    let trajectory = Trajectory::load(&args.trajectory)?;
    let config = ThesisRuleConfig {
        threshold_m: args.threshold,
        step_m: args.dq,
        decision_period_s: args.decision_period,
        on_limit: match args.on_limit {
            OnLimitKind::Hold => OnLimit::Hold,
            OnLimitKind::Repulsive => OnLimit::Repulsive {
                gain: args.repulsive_gain,
                max_offset_m: args.repulsive_max_offset,
            },
        },
    };
    // The repulsive values are checked even when unused, so a typo never passes silently.
    let checked = ThesisRuleConfig {
        on_limit: OnLimit::Repulsive {
            gain: args.repulsive_gain,
            max_offset_m: args.repulsive_max_offset,
        },
        ..config
    };
    for candidate in [config, checked] {
        candidate
            .validate()
            .map_err(|e| anyhow::anyhow!("{}: {}", flag(e.field), e.reason))?;
    }
    let policy = match args.policy {
        PolicyKind::Thesis => Policy::Thesis(config),
        PolicyKind::Predictive => Policy::Predictive(PredictiveConfig {
            threshold_m: args.threshold,
            margin_m: args.margin,
            horizon_s: args.horizon,
            return_home: args.return_home,
            rails: args.rail_model,
        }),
    };
    policy
        .validate()
        .map_err(|e| anyhow::anyhow!("{}: {}", flag(e.field), e.reason))?;
    let initial = heights(&robot, args.rails.as_deref())?;
    if !(args.max_speed_change.is_finite() && args.max_speed_change > 0.0) {
        anyhow::bail!(
            "--max-speed-change: must be a finite number > 0, got {}",
            args.max_speed_change
        );
    }
    let operator = args
        .human
        .as_ref()
        .map(|file| ScriptedOperator::load(file).map_err(|e| anyhow::anyhow!("--human {e}")))
        .transpose()?;
    for (name, value, low) in [
        ("--human-threshold", args.human_threshold, 0.05),
        ("--tracker-uncertainty", args.tracker_uncertainty, 0.0),
    ] {
        if !(value.is_finite() && value >= low) {
            anyhow::bail!("{name}: must be a finite number ≥ {low}, got {value}");
        }
    }
    let options = SimOptions {
        rails: args.rail_model,
        max_speed_change_per_s: args.max_speed_change,
        lookahead_step_s: None,
        operator,
        human: HumanConfig {
            threshold_m: args.human_threshold,
            uncertainty_m: args.tracker_uncertainty,
        },
    };
    let mut run = simulate_with(&robot, &trajectory, &policy, &initial, &options);
    run.summary
        .map_workspace(&robot)
        .map_err(|e| anyhow::anyhow!("the robot's workspace_box: {e}"))?;
    let summary = serde_json::to_string_pretty(&run.summary)?;
    if let Some(path) = &args.summary {
        std::fs::write(path, format!("{summary}\n"))
            .with_context(|| format!("writing summary {}", path.display()))?;
    }
    if let Some(path) = &args.ticks {
        write_ticks(path, &run).with_context(|| format!("writing ticks {}", path.display()))?;
    }
    if args.json {
        say!("{summary}");
    } else {
        print_simulation(&robot, args, &run)?;
    }
    Ok(())
}

fn write_ticks(path: &Path, run: &Run) -> Result<()> {
    let mut out = csv::Writer::from_path(path)?;
    let n = run.summary.rails.initial_z.len();
    let mut header = vec!["t".to_owned()];
    header.extend((1..=n).map(|i| format!("z_{i}")));
    header.extend((1..=n).map(|i| format!("length_{i}")));
    header.extend(
        [
            "closest_i",
            "closest_j",
            "closest_distance",
            "feasible",
            "margin_n",
            "deviation_m",
        ]
        .map(String::from),
    );
    header.extend((1..=n).map(|i| format!("tension_{i}")));
    out.write_record(&header)?;
    for tick in &run.ticks {
        let mut row = vec![tick.t.to_string()];
        row.extend(tick.heights.iter().map(f64::to_string));
        row.extend(tick.lengths.iter().map(f64::to_string));
        row.push(tick.closest_pair.0[0].to_string());
        row.push(tick.closest_pair.0[1].to_string());
        row.push(tick.closest_pair.1.to_string());
        row.push(u8::from(tick.feasible).to_string());
        row.push(tick.margin_n.to_string());
        row.push(tick.deviation_m.to_string());
        row.extend(tick.tensions.iter().map(f64::to_string));
        out.write_record(&row)?;
    }
    out.flush()?;
    Ok(())
}

fn print_simulation(robot: &Robot, args: &SimulateArgs, run: &Run) -> Result<()> {
    let s = &run.summary;
    let list = |v: &[f64]| {
        v.iter()
            .map(|z| format!("{z:.3}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    say!(
        "{} on {}: {} ticks, dt {} s, policy {}, threshold {} m",
        robot.name,
        args.trajectory.display(),
        s.ticks,
        s.dt,
        s.policy,
        s.threshold_m
    );
    say!(
        "carriage moves: {} (held at a limit: {})",
        s.events.len(),
        s.at_limit.len()
    );
    say!("initial heights (m): {}", list(&s.rails.initial_z));
    say!("final heights (m):   {}", list(&s.rails.final_z));
    say!("travel (m):          {}", list(&s.rails.travel_m));
    if let Some(w) = &s.workspace {
        say!(
            "workspace (level, step {} m): {:.3} m³ at the start, {:.3} m³ at the end",
            w.step_m,
            w.initial_volume_m3,
            w.final_volume_m3
        );
    }
    say!(
        "min cable-cable clearance: {:.4} m; ticks below threshold: {}",
        s.clearance.cable_cable_min_m,
        s.clearance.ticks_below_threshold
    );
    if let (Some(min), Some(threshold)) =
        (s.clearance.cable_human_min_m, s.clearance.human_threshold_m)
    {
        say!(
            "min cable-human clearance: {min:.4} m; ticks below {threshold} m: {}",
            s.clearance.cable_human_ticks_below
        );
    }
    if s.hold_s > 0.0 {
        say!("platform held {} s", s.hold_s);
    }
    if s.clearance.prepositioning_s > 0.0 {
        say!(
            "waited {} s at the start for the carriages ({} ticks below meanwhile)",
            s.clearance.prepositioning_s,
            s.clearance.ticks_below_while_prepositioning
        );
    }
    say!(
        "wrench-feasible ticks: {}/{}",
        s.tension.feasible_ticks,
        s.ticks
    );
    say!(
        "tensions {:.2}..{:.2} N, largest step {:.3} N, smallest margin {:.3} N",
        s.tension.min_n,
        s.tension.max_n,
        s.tension.max_step_n,
        s.tension.min_margin_n
    );
    say!(
        "max trajectory deviation: {} m",
        s.trajectory.max_deviation_m
    );
    if let Some(path) = &args.summary {
        say!("summary: {}", path.display());
    }
    Ok(())
}
