//! PNG plots of a run like the thesis' figures 5.24-5.26 and 5.29-5.34: the lift against its
//! reference with the sequence states shaded, the control signal, the tracking error, and the
//! chassis x-z trajectory over the obstacle profile.

use crate::sim::nodes::Sample;
use plotters::prelude::*;
use rosi_bus::NegotiationState;
use rosi_kinematics::RobotGeometry;
use rosi_sim::{
    PLATFORM_LENGTH, RAIL_BASE_FRACTION, RAIL_BASE_WIDTH, RAIL_HEAD_FRACTION, RAIL_HEAD_WIDTH,
    RAIL_WEB_WIDTH, STEP_LENGTH, Scenario, ScenarioKind,
};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Where the plot labels' font is looked for (the first that exists), unless `ROSI_PLOT_FONT`
/// names a TrueType file.
const FONT_PATHS: [&str; 3] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
];
/// Size of every plot, pixels.
const SIZE: (u32, u32) = (1000, 500);

/// Why a plot could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// No font for the labels.
    #[error(
        "no TrueType font for the plot labels: install fonts-dejavu-core or set ROSI_PLOT_FONT to a .ttf file"
    )]
    NoFont,
    /// Drawing or encoding failed.
    #[error("{path}: {reason}")]
    Draw {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        reason: String,
    },
}

/// Registers the labels' font once per process.
fn register_font() -> Result<(), PlotError> {
    static FONT: OnceLock<bool> = OnceLock::new();
    let ok = *FONT.get_or_init(|| {
        let candidates = std::env::var("ROSI_PLOT_FONT")
            .ok()
            .into_iter()
            .chain(FONT_PATHS.iter().map(|p| (*p).to_owned()));
        for path in candidates {
            if let Ok(bytes) = std::fs::read(&path) {
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok() {
                    return true;
                }
            }
        }
        false
    });
    if ok { Ok(()) } else { Err(PlotError::NoFont) }
}

/// The colour a state is shaded in.
fn state_colour(state: NegotiationState) -> RGBColor {
    match state {
        NegotiationState::A => RGBColor(120, 170, 230),
        NegotiationState::B => RGBColor(240, 170, 90),
        NegotiationState::C => RGBColor(120, 200, 120),
        NegotiationState::D => RGBColor(190, 130, 210),
        NegotiationState::Idle | NegotiationState::Done => RGBColor(200, 200, 200),
        NegotiationState::Fault => RGBColor(230, 90, 90),
    }
}

/// Contiguous spans of one state: `(start s, end s, state)`.
fn state_spans(samples: &[Sample]) -> Vec<(f64, f64, NegotiationState)> {
    let mut spans: Vec<(f64, f64, NegotiationState)> = Vec::new();
    for s in samples {
        let Some(state) = s.state else { continue };
        match spans.last_mut() {
            Some(last) if last.2 == state => last.1 = s.t,
            _ => spans.push((s.t, s.t, state)),
        }
    }
    spans
}

/// The range of `values` (finite ones) with a margin, or `fallback`.
fn range(values: impl Iterator<Item = f64>, fallback: (f64, f64)) -> std::ops::Range<f64> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    let (lo, hi) = if lo.is_finite() { (lo, hi) } else { fallback };
    let pad = ((hi - lo) * 0.08).max(1e-3);
    (lo - pad)..(hi + pad)
}

/// The obstacle's x-z outline (closed polygons).
fn obstacle_profile(scenario: &Scenario) -> Vec<Vec<(f64, f64)>> {
    let (x0, h) = (scenario.obstacle_distance, scenario.obstacle_height);
    let rect = |xa: f64, xb: f64, za: f64, zb: f64| vec![(xa, za), (xa, zb), (xb, zb), (xb, za)];
    match scenario.kind {
        ScenarioKind::Flat => Vec::new(),
        ScenarioKind::Step => vec![rect(x0, x0 + STEP_LENGTH, 0.0, h)],
        ScenarioKind::Drop => vec![rect(x0 - PLATFORM_LENGTH, x0, -h, 0.0)],
        ScenarioKind::Rail | ScenarioKind::Inspection => {
            let (base, head) = (RAIL_BASE_FRACTION * h, RAIL_HEAD_FRACTION * h);
            vec![
                rect(
                    x0 - RAIL_BASE_WIDTH / 2.0,
                    x0 + RAIL_BASE_WIDTH / 2.0,
                    0.0,
                    base,
                ),
                rect(
                    x0 - RAIL_WEB_WIDTH / 2.0,
                    x0 + RAIL_WEB_WIDTH / 2.0,
                    base,
                    h - head,
                ),
                rect(
                    x0 - RAIL_HEAD_WIDTH / 2.0,
                    x0 + RAIL_HEAD_WIDTH / 2.0,
                    h - head,
                    h,
                ),
            ]
        }
    }
}

/// One line of a chart: label, colour, points.
type Series<'a> = (&'a str, RGBColor, Vec<(f64, f64)>);

/// A plot's drawing area, filled white.
type Root<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;
/// A chart of f64 against f64 on a [`Root`].
type Chart<'r, 'a> = ChartContext<
    'r,
    BitMapBackend<'a>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// A white plot of [`SIZE`] on `path`.
fn root(path: &Path) -> Result<Root<'_>, String> {
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    Ok(root)
}

/// A chart on `root` titled `title`, `x` and `y` its axes' ranges and `desc` their labels,
/// the mesh drawn.
fn chart<'r, 'a>(
    root: &'r Root<'a>,
    title: &str,
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
    desc: (&str, &str),
) -> Result<Chart<'r, 'a>, String> {
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(x, y)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc(desc.0)
        .y_desc(desc.1)
        .draw()
        .map_err(|e| e.to_string())?;
    Ok(chart)
}

/// Draws `points` as a labelled line of `colour`.
fn line(
    chart: &mut Chart<'_, '_>,
    label: &str,
    colour: RGBColor,
    points: impl IntoIterator<Item = (f64, f64)>,
) -> Result<(), String> {
    chart
        .draw_series(LineSeries::new(points, colour.stroke_width(2)))
        .map_err(|e| e.to_string())?
        .label(label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour));
    Ok(())
}

/// Draws the legend of `chart` and writes `root` out.
fn finish<'r, 'a: 'r>(chart: &mut Chart<'r, 'a>, root: &Root<'a>) -> Result<(), String> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())
}

/// A chart on `path` with the time axis of `samples`, the states shaded, and `series`
/// (label, colour, points) drawn over it.
fn time_chart(
    path: &Path,
    title: &str,
    y_label: &str,
    samples: &[Sample],
    series: &[Series<'_>],
) -> Result<(), String> {
    let root = root(path)?;
    let t = range(samples.iter().map(|s| s.t), (0.0, 1.0));
    let y = range(
        series.iter().flat_map(|s| s.2.iter().map(|p| p.1)),
        (0.0, 1.0),
    );
    let mut chart = chart(&root, title, t, y.clone(), ("time (s)", y_label))?;
    for (start, end, state) in state_spans(samples) {
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(start, y.start), (end, y.end)],
                state_colour(state).mix(0.25).filled(),
            )))
            .map_err(|e| e.to_string())?
            .label(format!("{state:?}"))
            .legend(move |(x, y)| {
                Rectangle::new([(x, y - 5), (x + 15, y + 5)], state_colour(state).filled())
            });
    }
    for (label, colour, points) in series {
        let finite = points.iter().copied().filter(|p| p.1.is_finite());
        line(&mut chart, label, *colour, finite)?;
    }
    finish(&mut chart, &root)
}

/// The chassis x-z trajectory (base_link, and the bottom corners of the chassis box) over the
/// obstacle profile, to scale.
fn trajectory_chart(
    path: &Path,
    samples: &[Sample],
    scenario: &Scenario,
    geometry: &RobotGeometry,
) -> Result<(), String> {
    let size = geometry.chassis.size;
    let centre = geometry.chassis.box_pose.translation;
    let corner = |s: &Sample, dx: f64| {
        let (dx, dz) = (centre.x + dx, centre.z - size.z / 2.0);
        let (sin, cos) = s.pitch.sin_cos();
        (
            s.position[0] + cos * dx + sin * dz,
            s.position[2] - sin * dx + cos * dz,
        )
    };
    let base: Vec<(f64, f64)> = samples
        .iter()
        .map(|s| (s.position[0], s.position[2]))
        .collect();
    let front: Vec<(f64, f64)> = samples.iter().map(|s| corner(s, size.x / 2.0)).collect();
    let rear: Vec<(f64, f64)> = samples.iter().map(|s| corner(s, -size.x / 2.0)).collect();
    let profile = obstacle_profile(scenario);
    // Along x the run and the obstacle's near edge (the rest of a step's top or of the drop's
    // platform, metres long, is cut off); down to the lowest floor.
    let x = range(
        base.iter()
            .chain(&front)
            .chain(&rear)
            .map(|p| p.0)
            .chain((!profile.is_empty()).then_some(scenario.obstacle_distance)),
        (0.0, 1.0),
    );
    let z_bottom = profile.iter().flatten().map(|p| p.1).fold(0.0, f64::min) - 0.05;
    let z_top = base.iter().map(|p| p.1).fold(0.5, f64::max) + 0.1;
    let root = root(path)?;
    let mut chart = chart(
        &root,
        "chassis trajectory over the obstacle",
        x,
        z_bottom..z_top,
        ("x (m)", "z (m)"),
    )?;
    chart
        .draw_series(
            profile
                .into_iter()
                .map(|p| Polygon::new(p, RGBColor(110, 110, 110).filled())),
        )
        .map_err(|e| e.to_string())?
        .label("obstacle")
        .legend(|(x, y)| {
            Rectangle::new(
                [(x, y - 5), (x + 15, y + 5)],
                RGBColor(110, 110, 110).filled(),
            )
        });
    for (label, colour, points) in [
        ("base_link", BLUE, base),
        ("chassis bottom, front", RED, front),
        ("chassis bottom, rear", GREEN, rear),
    ] {
        line(&mut chart, label, colour, points)?;
    }
    finish(&mut chart, &root)
}

/// Writes `lift.png`, `control.png`, `error.png` and `trajectory.png` into `dir`; returns
/// their paths.
pub fn write_plots(
    dir: &Path,
    samples: &[Sample],
    scenario: &Scenario,
    geometry: &RobotGeometry,
) -> Result<Vec<PathBuf>, PlotError> {
    register_font()?;
    let series = |f: fn(&Sample) -> f64| samples.iter().map(|s| (s.t, f(s))).collect::<Vec<_>>();
    let command = |i: usize| {
        samples
            .iter()
            .map(|s| (s.t, s.command[i]))
            .collect::<Vec<_>>()
    };
    let mut written = Vec::new();
    let mut write = |name: &str, draw: &dyn Fn(&Path) -> Result<(), String>| {
        let path = dir.join(name);
        draw(&path).map_err(|reason| PlotError::Draw {
            path: path.clone(),
            reason,
        })?;
        written.push(path);
        Ok::<(), PlotError>(())
    };
    write("lift.png", &|p| {
        time_chart(
            p,
            "process output and reference",
            "lift (m)",
            samples,
            &[
                ("reference", BLACK, series(|s| s.reference)),
                ("output (measured)", BLUE, series(|s| s.output)),
                ("model", RED, series(|s| s.predicted)),
            ],
        )
    })?;
    write("control.png", &|p| {
        time_chart(
            p,
            "control signal",
            "flipper speed (rad/s)",
            samples,
            &[
                ("u1 front right", BLUE, command(0)),
                ("u2 rear right", RED, command(1)),
                ("u3 front left", GREEN, command(2)),
                ("u4 rear left", MAGENTA, command(3)),
            ],
        )
    })?;
    write("error.png", &|p| {
        time_chart(
            p,
            "tracking error",
            "reference - output (m)",
            samples,
            &[("error", BLUE, series(|s| s.reference - s.output))],
        )
    })?;
    write("trajectory.png", &|p| {
        trajectory_chart(p, samples, scenario, geometry)
    })?;
    Ok(written)
}
