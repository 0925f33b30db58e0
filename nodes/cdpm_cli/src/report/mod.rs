//! `cdpm report runs/<name>`: figures of a recorded run and the data of each, from its MCAP
//! file, in `runs/<name>/report/` with an `index.html` linking them (thesis Fig. 16–21, 24–26
//! and 29–34 for our runs).

mod figures;
mod recording;

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use figures::{Cloud, Curve, Level, Panel};
use recording::{Pair, Recorded};

#[derive(clap::Args)]
pub struct ReportArgs {
    /// A run's directory (with its run.mcap), as `cdpm_launch --runs` writes it.
    run: PathBuf,
}

/// One figure written: its PNG and CSV names and what it shows.
struct Written {
    stem: String,
    caption: String,
}

/// `cdpm report`: reads `<run>/run.mcap`, writes `<run>/report/`.
pub fn run(args: &ReportArgs) -> Result<()> {
    let mcap = args.run.join("run.mcap");
    if !mcap.is_file() {
        bail!(
            "{}: no run.mcap here; give a run's directory, such as runs/default",
            args.run.display()
        );
    }
    let recorded = recording::read(&mcap)?;
    let out = args.run.join("report");
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    figures::register_font()?;
    let mut written = Vec::new();
    for pair in interfering_pairs(&recorded) {
        written.push(pair_figure(&recorded, &pair, &out)?);
    }
    written.push(tensions_figure(&recorded, &out)?);
    written.push(heights_figure(&recorded, &out)?);
    if let Some(figure) = workspace_figure(&recorded, &out)? {
        written.push(figure);
    }
    let index = out.join("index.html");
    std::fs::write(&index, index_html(&recorded, &written))
        .with_context(|| format!("writing {}", index.display()))?;
    if let Some(cut) = &recorded.cut {
        eprintln!("cdpm report: the recording ends early ({cut}): the figures show it up to there");
    }
    say!(
        "{} figures and their CSV in {} ({})",
        written.len(),
        out.display(),
        index.display()
    );
    Ok(())
}

/// The pairs that made a carriage move (or tried to), in the order of their first event.
fn interfering_pairs(recorded: &Recorded) -> Vec<Pair> {
    let mut pairs: Vec<Pair> = Vec::new();
    for event in &recorded.events {
        let pair = Pair::of_event(event);
        if !pairs.contains(&pair) {
            pairs.push(pair);
        }
    }
    pairs
}

fn seconds(recorded: &Recorded, stamp_ns: i64) -> f64 {
    (stamp_ns - recorded.start_ns) as f64 * 1e-9
}

fn span(recorded: &Recorded) -> (f64, f64) {
    let last = recorded
        .heights
        .keys()
        .last()
        .copied()
        .unwrap_or(recorded.start_ns);
    (0.0, seconds(recorded, last))
}

fn holds(recorded: &Recorded) -> Vec<(f64, f64)> {
    recorded
        .holds
        .iter()
        .map(|&(a, b)| (seconds(recorded, a), seconds(recorded, b)))
        .collect()
}

fn held(recorded: &Recorded, stamp_ns: i64) -> bool {
    recorded
        .holds
        .iter()
        .any(|&(a, b)| a <= stamp_ns && stamp_ns < b)
}

/// A figure's data: a header and rows, written as `<stem>.csv`.
fn write_csv(out: &Path, stem: &str, header: &[String], rows: &[Vec<String>]) -> Result<()> {
    let path = out.join(format!("{stem}.csv"));
    let mut writer =
        csv::Writer::from_path(&path).with_context(|| format!("writing {}", path.display()))?;
    writer.write_record(header)?;
    for row in rows {
        writer.write_record(row)?;
    }
    writer.flush()?;
    Ok(())
}

/// The cables a pair's events moved, in cable order.
fn moved_cables(recorded: &Recorded, pair: &Pair) -> Vec<usize> {
    let robot = &recorded.robot;
    (0..robot.cable_count())
        .filter(|&i| {
            recorded
                .events
                .iter()
                .any(|e| Pair::of_event(e) == *pair && e.moved == robot.cables[i].name)
        })
        .collect()
}

fn pair_figure(recorded: &Recorded, pair: &Pair, out: &Path) -> Result<Written> {
    let robot = &recorded.robot;
    let samples = recorded.distances.get(pair).cloned().unwrap_or_default();
    let moved = moved_cables(recorded, pair);
    let names: Vec<&str> = moved
        .iter()
        .map(|&i| robot.cables[i].name.as_str())
        .collect();
    let mut header = vec!["t_s".to_owned(), "distance_m".into(), "threshold_m".into()];
    for name in &names {
        header.push(format!("z_{name}_m"));
        header.push(format!("tension_{name}_n"));
    }
    header.push("held".into());
    let mut rows = Vec::new();
    for (&stamp, &(distance, threshold)) in &samples {
        let mut row = vec![
            seconds(recorded, stamp).to_string(),
            distance.to_string(),
            threshold.to_string(),
        ];
        for &i in &moved {
            let value = |series: &std::collections::BTreeMap<i64, Vec<f64>>| {
                series
                    .get(&stamp)
                    .map_or(String::new(), |v| v[i].to_string())
            };
            row.push(value(&recorded.heights));
            row.push(value(&recorded.tensions));
        }
        row.push(u8::from(held(recorded, stamp)).to_string());
        rows.push(row);
    }
    let stem = pair.file_stem();
    write_csv(out, &stem, &header, &rows)?;
    let threshold = samples.values().map(|s| s.1).next().unwrap_or(f64::NAN);
    let distance = Curve {
        name: "distance".into(),
        points: samples
            .iter()
            .map(|(&t, &(d, _))| (seconds(recorded, t), d))
            .collect(),
    };
    let series_of =
        |series: &std::collections::BTreeMap<i64, Vec<f64>>, i: usize, what: &str| Curve {
            name: format!("{} {what}", robot.cables[i].name),
            points: series
                .iter()
                .map(|(&t, v)| (seconds(recorded, t), v[i]))
                .collect(),
        };
    let tension_levels = limit_levels(moved.iter().map(|&i| robot.cables[i].tension_limits), "N");
    let panels = [
        Panel {
            title: format!("Distance between {}", pair.title()),
            y_label: "distance (m)".into(),
            curves: vec![distance],
            levels: vec![Level {
                name: format!("threshold {threshold} m"),
                value: threshold,
            }],
        },
        Panel {
            title: "Moved carriage".into(),
            y_label: "height (m)".into(),
            curves: moved
                .iter()
                .map(|&i| series_of(&recorded.heights, i, "carriage"))
                .collect(),
            levels: Vec::new(),
        },
        Panel {
            title: "Its cable's tension".into(),
            y_label: "tension (N)".into(),
            curves: moved
                .iter()
                .map(|&i| series_of(&recorded.tensions, i, "tension"))
                .collect(),
            levels: tension_levels,
        },
    ];
    figures::time_series(
        &out.join(format!("{stem}.png")),
        &format!("Interfering pair {} (holds shaded)", pair.title()),
        &panels,
        span(recorded),
        &holds(recorded),
    )?;
    Ok(Written {
        stem,
        caption: format!(
            "{}: distance with its threshold, the moved carriage ({}) and its cable's tension",
            pair.title(),
            names.join(", ")
        ),
    })
}

/// A figure of one value per cable and tick (`series`), with its CSV.
fn per_cable_figure(
    recorded: &Recorded,
    out: &Path,
    (stem, title, y_label, unit): (&str, &str, &str, &str),
    series: &std::collections::BTreeMap<i64, Vec<f64>>,
    levels: Vec<Level>,
) -> Result<Written> {
    let robot = &recorded.robot;
    let mut header = vec!["t_s".to_owned()];
    header.extend(robot.cables.iter().map(|c| format!("{}_{unit}", c.name)));
    header.push("held".into());
    let rows: Vec<Vec<String>> = series
        .iter()
        .map(|(&t, values)| {
            let mut row = vec![seconds(recorded, t).to_string()];
            row.extend(values.iter().map(f64::to_string));
            row.push(u8::from(held(recorded, t)).to_string());
            row
        })
        .collect();
    write_csv(out, stem, &header, &rows)?;
    let curves = (0..robot.cable_count())
        .map(|i| Curve {
            name: robot.cables[i].name.clone(),
            points: series
                .iter()
                .map(|(&t, v)| (seconds(recorded, t), v[i]))
                .collect(),
        })
        .collect();
    let panel = Panel {
        title: title.into(),
        y_label: y_label.into(),
        curves,
        levels,
    };
    figures::time_series(
        &out.join(format!("{stem}.png")),
        &format!("{title} (holds shaded)"),
        &[panel],
        span(recorded),
        &holds(recorded),
    )?;
    Ok(Written {
        stem: stem.into(),
        caption: title.into(),
    })
}

/// The cables' `limits` (in `unit`) as dashed lines, each value once.
fn limit_levels(limits: impl Iterator<Item = cdpm_core::Interval>, unit: &str) -> Vec<Level> {
    let mut levels: Vec<Level> = Vec::new();
    for limits in limits {
        for (name, value) in [("lower limit", limits.min), ("upper limit", limits.max)] {
            if !levels.iter().any(|l| l.value == value) {
                levels.push(Level {
                    name: format!("{name} {value} {unit}"),
                    value,
                });
            }
        }
    }
    levels
}

fn tensions_figure(recorded: &Recorded, out: &Path) -> Result<Written> {
    let levels = limit_levels(recorded.robot.cables.iter().map(|c| c.tension_limits), "N");
    per_cable_figure(
        recorded,
        out,
        (
            "tensions",
            "Cable tensions with their limits",
            "tension (N)",
            "n",
        ),
        &recorded.tensions,
        levels,
    )
}

fn heights_figure(recorded: &Recorded, out: &Path) -> Result<Written> {
    per_cable_figure(
        recorded,
        out,
        (
            "heights",
            "Carriage heights with their limits",
            "height (m)",
            "m",
        ),
        &recorded.heights,
        limit_levels(recorded.robot.cables.iter().map(|c| c.z_limits), "m"),
    )
}

/// The workspace at the carriages of the run's first and last tick (thesis Fig. 29–34), mapped
/// as the summary maps its volumes (level, the robot's box, its step); none without ticks.
fn workspace_figure(recorded: &Recorded, out: &Path) -> Result<Option<Written>> {
    let (Some(first), Some(last)) = (
        recorded.heights.first_key_value(),
        recorded.heights.last_key_value(),
    ) else {
        return Ok(None);
    };
    let robot = &recorded.robot;
    let step = cdpm_core::workspace::SUMMARY_STEP_M;
    let grid = cdpm_core::workspace::Grid::new(robot.workspace_box, step)
        .map_err(|e| anyhow::anyhow!("the workspace figure: {e}"))?;
    let map = |(stamp_ns, heights): (&i64, &Vec<f64>)| {
        let level = nalgebra::UnitQuaternion::identity();
        let margins = cdpm_core::workspace::map_margins(robot, heights, level, &grid);
        let points = margins
            .shell()
            .iter()
            .map(|p| [p.position.x, p.position.y, p.position.z, p.margin_n])
            .collect();
        let cloud = Cloud {
            stamp_ns: *stamp_ns,
            points,
        };
        (cloud, margins.volume_m3())
    };
    let (before, after) = (map(first), map(last));
    let header = ["map", "t_s", "x_m", "y_m", "z_m", "margin_n"].map(str::to_owned);
    let mut rows = Vec::new();
    for (name, (cloud, _)) in [("first", &before), ("last", &after)] {
        for p in &cloud.points {
            let mut row = vec![
                name.to_owned(),
                seconds(recorded, cloud.stamp_ns).to_string(),
            ];
            row.extend(p.iter().map(f64::to_string));
            rows.push(row);
        }
    }
    write_csv(out, "workspace", &header, &rows)?;
    let b = robot.workspace_box;
    let region = [(b.min.x, b.max.x), (b.min.y, b.max.y), (b.min.z, b.max.z)];
    let label = |when: &str, (cloud, volume): &(Cloud, f64)| {
        format!(
            "{when} (t = {:.1} s, {volume:.3} m³)",
            seconds(recorded, cloud.stamp_ns)
        )
    };
    let (before_label, after_label) = (label("start", &before), label("end", &after));
    figures::workspace(
        &out.join("workspace.png"),
        [(&before_label, &before.0), (&after_label, &after.0)],
        region,
    )?;
    Ok(Some(Written {
        stem: "workspace".into(),
        caption: format!(
            "The level wrench-feasible workspace's boundary at step {step} m, at the carriages of \
             the first and the last tick: {before_label}, {after_label}"
        ),
    }))
}

fn index_html(recorded: &Recorded, written: &[Written]) -> String {
    let mut html = String::from(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>cdpm run report</title>\n\
         <style>body{font-family:sans-serif;max-width:1450px;margin:auto}img{width:100%}</style>\n\
         </head><body>\n",
    );
    let ticks = recorded.heights.len();
    let _ = writeln!(
        html,
        "<h1>Run of {}: {ticks} ticks, {} moves</h1>",
        escape(&recorded.robot.name),
        recorded.events.len()
    );
    if let Some(cut) = &recorded.cut {
        let _ = writeln!(
            html,
            "<p><b>The recording ends early</b> ({}).</p>",
            escape(cut)
        );
    }
    for figure in written {
        let _ = writeln!(
            html,
            "<h2>{}</h2>\n<p><a href=\"{stem}.csv\">{stem}.csv</a></p>\n<img src=\"{stem}.png\" alt=\"{}\">",
            escape(&figure.caption),
            escape(&figure.caption),
            stem = figure.stem
        );
    }
    html.push_str("</body></html>\n");
    html
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}
