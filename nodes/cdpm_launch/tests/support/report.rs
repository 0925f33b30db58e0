//! `cdpm report` of a recorded run, checked against what the independent MCAP reader found in
//! the same recording.

use std::collections::BTreeMap;
use std::path::Path;

use serde_json::Value;

/// A CSV file: its header and rows of fields.
fn csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text
        .lines()
        .map(|l| l.split(',').map(str::to_owned).collect::<Vec<_>>());
    let header = lines.next().unwrap();
    (header, lines.collect())
}

fn number(field: &str) -> f64 {
    field
        .parse()
        .unwrap_or_else(|_| panic!("{field:?} is not a number"))
}

/// Whether the platform was held at `stamp`: a `motion_hold` or `plant_hold` said so at or
/// before it and no release came between.
fn held(found: &Value, stamp: i64) -> bool {
    ["motion_holds", "plant_holds"].iter().any(|key| {
        found[key]
            .as_array()
            .unwrap()
            .iter()
            .filter(|h| h[0].as_i64().unwrap() <= stamp)
            .max_by_key(|h| h[0].as_i64().unwrap())
            .is_some_and(|h| h[1] == true && h[0].as_i64().unwrap() <= stamp)
    })
}

/// Runs `cdpm report` on the run directory `run` and checks it: an `index.html` linking each
/// figure and its CSV; every figure a real PNG over 10 kB; each CSV's values those of the
/// recording `found` (decoded by the independent reader) at the same stamps: the carriage
/// heights, the tensions, each interfering pair's distance and threshold (a pair per moved
/// pair of `events`), the holds, and the workspace at the first and the last tick's carriages.
pub fn check_report(run: &Path, found: &Value) {
    super::cdpm(&["report".as_ref(), run.as_os_str()]);
    let out = run.join("report");
    let index = std::fs::read_to_string(out.join("index.html")).unwrap();
    let robot = super::thesis_robot();
    let stamps: Vec<i64> = found["joint_state_stamps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_i64().unwrap())
        .collect();
    let start = stamps[0];
    let t_of = |stamp: i64| (stamp - start) as f64 * 1e-9;
    // Stamps of the rows, by their time column.
    let stamp_of = |t: f64| -> i64 {
        *stamps
            .iter()
            .min_by(|a, b| (t_of(**a) - t).abs().total_cmp(&(t_of(**b) - t).abs()))
            .unwrap()
    };
    let mut figures = vec![
        "heights".to_owned(),
        "tensions".to_owned(),
        "workspace".to_owned(),
    ];
    // Carriage heights.
    let heights: BTreeMap<i64, &Value> = found["carriage_heights"]
        .as_array()
        .unwrap()
        .iter()
        .map(|h| (h[0].as_i64().unwrap(), &h[1]))
        .collect();
    let (header, rows) = csv(&out.join("heights.csv"));
    assert_eq!(header.len(), robot.cable_count() + 2);
    assert_eq!(rows.len(), heights.len());
    for row in &rows {
        let stamp = stamp_of(number(&row[0]));
        assert!((t_of(stamp) - number(&row[0])).abs() < 1e-9);
        for (k, cable) in robot.cables.iter().enumerate() {
            let want = heights[&stamp][format!("{}_carriage", cable.name)]
                .as_f64()
                .unwrap();
            assert_eq!(
                number(&row[k + 1]),
                want,
                "heights.csv at {stamp}, {}",
                cable.name
            );
        }
        assert_eq!(
            row[robot.cable_count() + 1] == "1",
            held(found, stamp),
            "held at {stamp}"
        );
    }
    // Tensions.
    let tensions = found["tensions"].as_array().unwrap();
    let (_, rows) = csv(&out.join("tensions.csv"));
    assert_eq!(rows.len(), tensions.len());
    for (row, message) in rows.iter().zip(tensions) {
        let stamp = message[0].as_i64().unwrap();
        assert!((t_of(stamp) - number(&row[0])).abs() < 1e-9);
        for (k, cable) in robot.cables.iter().enumerate() {
            let at = message[2]
                .as_array()
                .unwrap()
                .iter()
                .position(|n| *n == *cable.name)
                .unwrap();
            assert_eq!(number(&row[k + 1]), message[1][at].as_f64().unwrap());
        }
    }
    // Each pair a move was made for (cable–cable in these runs).
    let mut interfering: Vec<(String, String)> = found["events"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| {
            (
                e[2].as_str().unwrap().to_owned(),
                e[3].as_str().unwrap().to_owned(),
            )
        })
        .collect();
    interfering.sort();
    interfering.dedup();
    assert!(!interfering.is_empty(), "no move in the run");
    let pairs = found["pairs"].as_array().unwrap();
    for (a, b) in &interfering {
        let stem = format!("pair_{a}-{b}");
        figures.push(stem.clone());
        let (header, rows) = csv(&out.join(format!("{stem}.csv")));
        assert_eq!(header[..3], ["t_s", "distance_m", "threshold_m"]);
        let samples: Vec<&Value> = pairs
            .iter()
            .filter(|p| p[1] == 0 && p[2] == a.as_str() && p[3] == b.as_str())
            .collect();
        assert_eq!(rows.len(), samples.len(), "{stem}");
        for (row, sample) in rows.iter().zip(&samples) {
            let stamp = sample[0].as_i64().unwrap();
            assert!((t_of(stamp) - number(&row[0])).abs() < 1e-9);
            assert_eq!(
                number(&row[1]),
                sample[6].as_f64().unwrap(),
                "{stem} at {stamp}"
            );
            assert_eq!(
                number(&row[2]),
                sample[7].as_f64().unwrap(),
                "{stem} at {stamp}"
            );
        }
    }
    // The workspace: the boundary shell of what `cdpm workspace --points` finds feasible at the
    // summary's step, at the carriages of the first and the last recorded tick.
    let states = found["carriage_heights"].as_array().unwrap();
    let (_, rows) = csv(&out.join("workspace.csv"));
    for (name, state) in [("first", &states[0]), ("last", states.last().unwrap())] {
        let heights: Vec<f64> = super::thesis_robot()
            .cables
            .iter()
            .map(|c| state[1][format!("{}_carriage", c.name)].as_f64().unwrap())
            .collect();
        let expected = super::views::boundary_at(&heights, 0.1);
        let points: Vec<&Vec<String>> = rows.iter().filter(|r| r[0] == name).collect();
        assert_eq!(points.len(), expected.len(), "{name} map");
        for (row, want) in points.iter().zip(&expected) {
            for k in 0..3 {
                assert!(
                    (number(&row[k + 2]) - want[k]).abs() < 1e-9,
                    "{name} map: {row:?} vs {want:?}"
                );
            }
            assert!(number(&row[5]) >= 0.0, "{name} map: a margin below 0");
        }
        let stamp = state[0].as_i64().unwrap();
        assert!((t_of(stamp) - number(&points[0][1])).abs() < 1e-9);
    }
    for stem in &figures {
        assert!(
            index.contains(&format!("src=\"{stem}.png\"")),
            "{stem}.png not in the index"
        );
        assert!(
            index.contains(&format!("href=\"{stem}.csv\"")),
            "{stem}.csv not in the index"
        );
        let png = std::fs::read(out.join(format!("{stem}.png"))).unwrap();
        assert_eq!(png[..8], *b"\x89PNG\r\n\x1a\n", "{stem}.png");
        assert!(png.len() > 10_000, "{stem}.png: {} bytes", png.len());
        let width = u32::from_be_bytes(png[16..20].try_into().unwrap());
        let height = u32::from_be_bytes(png[20..24].try_into().unwrap());
        assert!(
            width >= 1000 && height >= 400,
            "{stem}.png: {width} × {height}"
        );
    }
}
