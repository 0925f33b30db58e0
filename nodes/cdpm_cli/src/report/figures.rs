//! The report's figures, drawn with plotters in the bundled DejaVu Sans: time series with the
//! holds shaded and limits or thresholds dashed, and the workspace before and after.

use std::path::Path;

use anyhow::{Result, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;

/// Figure size, px.
const WIDTH: u32 = 1400;
const PANEL_HEIGHT: u32 = 380;
const FONT: &str = "sans-serif";
const HOLD: RGBColor = RGBColor(225, 225, 225);
const LIMIT: RGBColor = RGBColor(200, 30, 30);
/// Curve colours, none of them the limits' red.
const CURVES: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(23, 190, 207),
];

/// Makes the bundled font the figures' sans-serif; once per process.
pub fn register_font() -> Result<()> {
    static REGISTERED: std::sync::OnceLock<Result<(), String>> = std::sync::OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            plotters::style::register_font(
                FONT,
                FontStyle::Normal,
                include_bytes!("../../assets/DejaVuSans.ttf"),
            )
            .map_err(|_| "the bundled font does not load".to_owned())
        })
        .clone()
        .map_err(|e| anyhow!(e))
}

/// One curve: a name for the legend and its (t, value) points.
pub struct Curve {
    /// Legend entry.
    pub name: String,
    /// (time s, value).
    pub points: Vec<(f64, f64)>,
}

/// A horizontal line: a threshold or a limit.
pub struct Level {
    /// Legend entry.
    pub name: String,
    /// Its value.
    pub value: f64,
}

/// One panel of a time-series figure.
pub struct Panel {
    /// Its title.
    pub title: String,
    /// The y axis' label, with its unit.
    pub y_label: String,
    /// Its curves.
    pub curves: Vec<Curve>,
    /// Its dashed lines.
    pub levels: Vec<Level>,
}

/// Draws `panels` one above the other over `span` seconds, the intervals of `holds` shaded,
/// into the PNG at `path`.
pub fn time_series(
    path: &Path,
    title: &str,
    panels: &[Panel],
    span: (f64, f64),
    holds: &[(f64, f64)],
) -> Result<()> {
    let height = PANEL_HEIGHT * panels.len() as u32 + 50;
    let root = BitMapBackend::new(path, (WIDTH, height)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_error)?;
    let root = root.titled(title, (FONT, 28)).map_err(plot_error)?;
    let areas = root.split_evenly((panels.len(), 1));
    for (panel, area) in panels.iter().zip(&areas) {
        draw_panel(area, panel, span, holds)?;
    }
    root.present().map_err(plot_error)
}

fn draw_panel(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    panel: &Panel,
    (t0, t1): (f64, f64),
    holds: &[(f64, f64)],
) -> Result<()> {
    let values = panel
        .curves
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p.1))
        .chain(panel.levels.iter().map(|l| l.value));
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) };
    let pad = ((hi - lo) * 0.08).max(1e-3);
    let (y0, y1) = (lo - pad, hi + pad);
    let t1 = if t1 > t0 { t1 } else { t0 + 1.0 };
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, (FONT, 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d(t0..t1, y0..y1)
        .map_err(plot_error)?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc(&panel.y_label)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .draw()
        .map_err(plot_error)?;
    chart
        .draw_series(
            holds
                .iter()
                .map(|&(a, b)| Rectangle::new([(a, y0), (b, y1)], HOLD.filled())),
        )
        .map_err(plot_error)?;
    for (k, curve) in panel.curves.iter().enumerate() {
        let colour = CURVES[k % CURVES.len()];
        chart
            .draw_series(LineSeries::new(
                curve.points.iter().copied(),
                colour.stroke_width(2),
            ))
            .map_err(plot_error)?
            .label(&curve.name)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
    }
    for level in &panel.levels {
        chart
            .draw_series(DashedLineSeries::new(
                [(t0, level.value), (t1, level.value)],
                10,
                6,
                LIMIT.stroke_width(2),
            ))
            .map_err(plot_error)?
            .label(&level.name)
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], LIMIT.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .label_font((FONT, 14))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(plot_error)?;
    Ok(())
}

/// One workspace boundary: the stamp of its carriages and its points (x, y, z, margin).
#[derive(Clone, Debug)]
pub struct Cloud {
    /// The `joint_states` stamp of its carriages, ns.
    pub stamp_ns: i64,
    /// x, y, z (m) and the tension margin (N).
    pub points: Vec<[f64; 4]>,
}

/// The workspace's boundary before (first row) and after (second row): a 3-D view, then the
/// front (x–z), side (y–z) and top (x–y) views, points coloured by tension margin.
pub fn workspace(path: &Path, clouds: [(&str, &Cloud); 2], region: [(f64, f64); 3]) -> Result<()> {
    let root = BitMapBackend::new(path, (1800, 960)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_error)?;
    let root = root
        .titled(
            "Wrench-feasible workspace, boundary coloured by tension margin (blue low, yellow high)",
            (FONT, 26),
        )
        .map_err(plot_error)?;
    let margins = clouds
        .iter()
        .flat_map(|(_, c)| c.points.iter().map(|p| p[3]));
    let top = margins.fold(0.0_f64, f64::max).max(1e-9);
    let colour = |m: f64| ViridisRGB::get_color_normalized(m, 0.0, top).filled();
    let rows = root.split_evenly((2, 1));
    let [(x0, x1), (y0, y1), (z0, z1)] = region;
    for ((name, cloud), row) in clouds.iter().zip(&rows) {
        let areas = row.split_evenly((1, 4));
        let mut chart = ChartBuilder::on(&areas[0])
            .caption(format!("{name}: 3-D (x, y across, z up; m)"), (FONT, 18))
            .margin(10)
            .build_cartesian_3d(x0..x1, z0..z1, y0..y1)
            .map_err(plot_error)?;
        chart.with_projection(|mut p| {
            p.yaw = 0.7;
            p.pitch = 0.35;
            p.scale = 0.85;
            p.into_matrix()
        });
        chart
            .configure_axes()
            .label_style((FONT, 12))
            .draw()
            .map_err(plot_error)?;
        chart
            .draw_series(
                cloud
                    .points
                    .iter()
                    .map(|p| Circle::new((p[0], p[2], p[1]), 1, colour(p[3]))),
            )
            .map_err(plot_error)?;
        let views = [
            ("front", "x (m)", "z (m)", (x0, x1), (z0, z1), [0, 2]),
            ("side", "y (m)", "z (m)", (y0, y1), (z0, z1), [1, 2]),
            ("top", "x (m)", "y (m)", (x0, x1), (y0, y1), [0, 1]),
        ];
        for ((view, h, v, (a0, a1), (b0, b1), [i, j]), area) in views.iter().zip(&areas[1..]) {
            let mut chart = ChartBuilder::on(area)
                .caption(format!("{name}: {view}"), (FONT, 18))
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(50)
                .build_cartesian_2d(*a0..*a1, *b0..*b1)
                .map_err(plot_error)?;
            chart
                .configure_mesh()
                .x_desc(*h)
                .y_desc(*v)
                .label_style((FONT, 13))
                .axis_desc_style((FONT, 15))
                .draw()
                .map_err(plot_error)?;
            chart
                .draw_series(
                    cloud
                        .points
                        .iter()
                        .map(|p| Circle::new((p[*i], p[*j]), 1, colour(p[3]))),
                )
                .map_err(plot_error)?;
        }
    }
    root.present().map_err(plot_error)
}

fn plot_error<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("drawing a figure: {e:?}")
}
