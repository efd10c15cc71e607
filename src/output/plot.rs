//! Figures as SVG text (plotters' SVG backend, no system fonts needed): the field with its
//! obstacles and paths (the paper's Figs. 2–5), and convergence curves.

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::evaluation::cpu::PathTrace;

use crate::model::scenario::Scenario;
use crate::planning::opt::{Progress, RunResult};

/// A caption that fits `width_px`: 18 px where it fits (about 0.55 em a character in the
/// sans-serif faces the figures use), smaller down to 10 px for a long scenario name, cut
/// with an ellipsis beyond that (a centred caption wider than its figure loses both ends).
pub(crate) fn fitted(text: String, width_px: u32) -> (String, (&'static str, f64)) {
    let room = 0.94 * width_px as f64;
    let chars = text.chars().count().max(1) as f64;
    let size = (room / (0.55 * chars)).clamp(10.0, 18.0).floor();
    let fits = (room / (0.55 * size)) as usize;
    let text = if text.chars().count() > fits {
        let mut t: String = text.chars().take(fits.saturating_sub(1)).collect();
        t.push('…');
        t
    } else {
        text
    };
    (text, ("sans-serif", size))
}

/// A path to draw, with its legend label.
#[derive(Debug, Clone)]
pub struct PlotPath {
    pub label: String,
    pub trace: PathTrace,
}

const SIZE: (u32, u32) = (900, 820);
/// Cells of the speed colour map along the longer side.
const SPEED_GRID: usize = 60;
/// Arrows along the longer side.
const ARROW_GRID: usize = 20;
/// Times at which moving or growing obstacles are drawn.
const OBSTACLE_SNAPSHOTS: usize = 5;
/// Fixed obstacles' discs: dark orange.
const OBSTACLE: RGBColor = RGBColor(190, 100, 0);
/// Land cells of a gridded current: a sand colour, as charts draw it.
const LAND: RGBColor = RGBColor(214, 196, 150);
/// The sea floor of a depth section: slate, far from the obstacles' orange depth ranges
/// (a sandy floor was nearly their colour).
const SEA_FLOOR: RGBColor = RGBColor(96, 104, 116);
/// The graph baseline's colour, in every figure (drawn dashed on maps and curves).
const BASELINE: RGBColor = RGBColor(70, 70, 70);
/// The level set's least time `T*` on a study's figures: dotted, below every run.
const OPTIMUM: RGBColor = RGBColor(0, 120, 120);

/// Blue (early) to red (late).
fn time_colour(f: f64) -> RGBColor {
    let f = f.clamp(0.0, 1.0);
    let lerp = |a: f64, b: f64| (a + (b - a) * f).round() as u8;
    RGBColor(lerp(30.0, 215.0), lerp(90.0, 40.0), lerp(210.0, 50.0))
}

/// Green (slow) to purple (fast): a path's through-water speed where speed is a gene
/// (MODEL.md §21); apart from the blue-to-red of time, which moving obstacles keep.
fn speed_colour(f: f64) -> RGBColor {
    let f = f.clamp(0.0, 1.0);
    let lerp = |a: f64, b: f64| (a + (b - a) * f).round() as u8;
    RGBColor(lerp(20.0, 125.0), lerp(155.0, 20.0), lerp(60.0, 175.0))
}

/// Teal at 0 to magenta at 1: the order of several references (a mission's plans).
fn order_colour(f: f64) -> RGBColor {
    let f = f.clamp(0.0, 1.0);
    let mix = |a: f64, b: f64| (a + f * (b - a)).round() as u8;
    RGBColor(mix(0.0, 210.0), mix(150.0, 0.0), mix(140.0, 200.0))
}

/// What a lone path with a travel time is coloured by: its arrival time over the horizon
/// (s), or, where speed is a gene and varies along it, its through-water speed over
/// `vehicle.speed_range_mps` (so that two plans' colours mean the same).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Lone {
    Time(f64),
    Speed([f64; 2]),
}

impl Lone {
    /// `None` for several paths, or one without a travel time (`horizon` 0).
    fn of(scenario: &Scenario, paths: &[PlotPath], horizon: f64) -> Option<Lone> {
        if paths.len() != 1 || horizon <= 0.0 {
            return None;
        }
        let range = scenario.endurance.speed_range_mps;
        let speeds = paths[0].trace.speeds_mps.as_deref().unwrap_or_default();
        let (lo, hi) = speeds
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
        match range {
            Some([v_min, v_max]) if hi - lo > 1e-6 * hi && v_max > v_min => {
                Some(Lone::Speed([v_min, v_max]))
            }
            _ => Some(Lone::Time(horizon)),
        }
    }

    /// The colour of a segment entered at `time_s` at `speed_mps`.
    fn colour(self, time_s: f64, speed_mps: f64) -> RGBColor {
        match self {
            Lone::Time(h) => time_colour(time_s / h),
            Lone::Speed([lo, hi]) => speed_colour((speed_mps - lo) / (hi - lo)),
        }
    }

    fn key(self) -> RGBColor {
        match self {
            Lone::Time(_) => time_colour(0.5),
            Lone::Speed(_) => speed_colour(0.5),
        }
    }
}

/// The figure size that makes the plot area as wide as the domain is high (discs stay
/// round): 900 px wide, the height from the domain's aspect plus the caption, margins and
/// axis labels (about 74 px across and 100 px down).
fn plan_size(d: &crate::model::scenario::Domain) -> (u32, u32) {
    let plot_w = (SIZE.0 - 74) as f64;
    (
        SIZE.0 + BAR_STRIP,
        (plot_w * d.height / d.width + 100.0)
            .round()
            .clamp(300.0, 2000.0) as u32,
    )
}

/// Width (px) of the strip right of a map that holds its colour bars.
const BAR_STRIP: u32 = 120;
/// Height (px) of one legend row, and the padding of the strip below a map that holds the
/// legend (below the x axis's labels, so it covers no part of the field).
const LEGEND_ROW: u32 = 17;
const LEGEND_PAD: u32 = 16;

/// A map chart's margin and the label areas below and left of its plot area (px): the
/// legend strip sits under the x labels and lines up with the plot's left edge.
const MAP_MARGIN: u32 = 12;
const MAP_X_LABELS: u32 = 40;
const MAP_Y_LABELS: u32 = 50;

/// Height of the legend strip for `rows` entries.
fn legend_strip(rows: usize) -> u32 {
    rows as u32 * LEGEND_ROW + LEGEND_PAD
}

/// How a legend entry of a map is marked.
#[derive(Clone, Copy)]
enum Mark {
    Line(ShapeStyle),
    Square(RGBColor),
    Disc(RGBAColor),
    Triangle(RGBColor),
    Dashed(ShapeStyle),
    Cross,
}

/// Draws a map's legend, one row per `(label, mark)`, into the strip below it, aligned with
/// the plot area's left edge (`x0` px).
fn draw_keys(
    area: &DrawingArea<SVGBackend, plotters::coord::Shift>,
    x0: i32,
    keys: &[(String, Mark)],
) -> Drawn {
    let font = ("sans-serif", 12).into_font().color(&BLACK);
    for (i, (label, mark)) in keys.iter().enumerate() {
        let y = (LEGEND_PAD / 2 + LEGEND_ROW / 2) as i32 + i as i32 * LEGEND_ROW as i32;
        match *mark {
            Mark::Line(style) => {
                area.draw(&PathElement::new(vec![(x0, y), (x0 + 14, y)], style))?
            }
            Mark::Square(c) => {
                let corners = [(x0, y - 5), (x0 + 14, y + 5)];
                area.draw(&Rectangle::new(corners, c.filled()))?;
                // Outlined, so a white square (still water) still shows.
                area.draw(&Rectangle::new(
                    corners,
                    RGBColor(90, 90, 90).stroke_width(1),
                ))?
            }
            Mark::Dashed(style) => {
                area.draw(&PathElement::new(vec![(x0, y), (x0 + 5, y)], style))?;
                area.draw(&PathElement::new(vec![(x0 + 9, y), (x0 + 14, y)], style))?
            }
            Mark::Cross => area.draw(&Cross::new((x0 + 7, y), 5, BLACK.stroke_width(2)))?,
            Mark::Disc(c) => area.draw(&Circle::new((x0 + 7, y), 5, c.filled()))?,
            Mark::Triangle(c) => area.draw(&TriangleMarker::new((x0 + 7, y), 6, c.filled()))?,
        }
        area.draw_text(label, &font, (x0 + 22, y - 7))?;
    }
    Ok(())
}

/// A vertical colour bar in `area` at `x` px: `colour(f)` from `f = 0` (bottom) to 1 (top),
/// labelled with `lo` and `hi` at its ends and `title` above.
fn colour_bar(
    area: &DrawingArea<SVGBackend, plotters::coord::Shift>,
    x: i32,
    title: &str,
    lo: &str,
    hi: &str,
    colour: impl Fn(f64) -> RGBColor,
) -> Drawn {
    let (_, h) = area.dim_in_pixel();
    let (top, bottom) = (60i32, h as i32 - 60);
    let steps = 64;
    for k in 0..steps {
        let f = (k as f64 + 0.5) / steps as f64;
        let y1 = bottom - (bottom - top) * k / steps;
        let y0 = bottom - (bottom - top) * (k + 1) / steps;
        area.draw(&Rectangle::new([(x, y0), (x + 14, y1)], colour(f).filled()))?;
    }
    area.draw(&Rectangle::new(
        [(x, top), (x + 14, bottom)],
        BLACK.stroke_width(1),
    ))?;
    let font = ("sans-serif", 11).into_font().color(&BLACK);
    area.draw_text(hi, &font, (x + 17, top - 4))?;
    area.draw_text(lo, &font, (x + 17, bottom - 8))?;
    area.draw_text(title, &font, (x - 4, top - 22))?;
    Ok(())
}

/// `[x0, x1, y0, y1]` (cells) holding the domain and every obstacle disc at the times a
/// figure draws it (`OBSTACLE_SNAPSHOTS` over `horizon` for one that moves or grows).
fn extent(scenario: &Scenario, horizon: f64) -> [f64; 4] {
    let d = &scenario.domain;
    let mut e = [0.0, d.width, 0.0, d.height];
    for o in &scenario.obstacles {
        for k in 0..OBSTACLE_SNAPSHOTS {
            let t = horizon * k as f64 / (OBSTACLE_SNAPSHOTS - 1) as f64;
            let (c, r) = o.disc_at(t, d.cell_size_m);
            e = [
                e[0].min(c[0] - r),
                e[1].max(c[0] + r),
                e[2].min(c[1] - r),
                e[3].max(c[1] + r),
            ];
        }
    }
    // At most a quarter of the domain more on each side, so that a fast obstacle does not
    // shrink the domain to a corner of the figure.
    let (mx, my) = (0.25 * d.width, 0.25 * d.height);
    [
        e[0].max(-mx),
        e[1].min(d.width + mx),
        e[2].max(-my),
        e[3].min(d.height + my),
    ]
}

/// The paper's colours by scheme (FS blue, CC black, ASD red), from a label such as
/// `QPSO-ASD`; other paths take the distinct colours in turn.
fn scheme_colour(label: &str, n: usize) -> RGBColor {
    let scheme = label.split([' ', '(']).next().unwrap_or("");
    if scheme.ends_with("-FS") {
        RGBColor(20, 70, 200)
    } else if scheme.ends_with("-CC") {
        RGBColor(0, 0, 0)
    } else if scheme.ends_with("-ASD") {
        RGBColor(200, 30, 30)
    } else {
        PATH_COLOURS[n % PATH_COLOURS.len()]
    }
}

/// Distinct colours for several paths in one figure.
const PATH_COLOURS: [RGBColor; 6] = [
    RGBColor(200, 30, 30),
    RGBColor(20, 70, 200),
    RGBColor(20, 140, 40),
    RGBColor(150, 40, 170),
    RGBColor(230, 120, 0),
    RGBColor(0, 0, 0),
];

/// Points of a drawn disc: enough that a ring the size of the domain stays round.
const CIRCLE_POINTS: usize = 240;

fn circle(c: [f64; 2], r: f64, km: f64) -> Vec<(f64, f64)> {
    (0..=CIRCLE_POINTS)
        .map(|i| {
            let a = i as f64 / CIRCLE_POINTS as f64 * std::f64::consts::TAU;
            ((c[0] + r * a.cos()) * km, (c[1] + r * a.sin()) * km)
        })
        .collect()
}

/// What a figure drawn in part carries, followed by why and ` -->`: the library prints
/// nothing, so the note travels with the figure and the message naming the written files
/// says so ([`crate::output::describe`]).
const INCOMPLETE: &str = "<!-- asdplan: drawn in part: ";

/// `svg` as drawn; where plotters failed part-way (drawing into a String has no I/O to
/// fail, so only a degenerate range or an unmeasurable font), the partial figure is kept
/// rather than failing the run, with a note of why ([`incomplete`] reads it).
pub(crate) fn whole(figure: &str, mut svg: String, drawn: Drawn) -> String {
    if let Err(e) = drawn {
        let why = e.to_string().replace("--", "- -");
        svg.push_str(&format!("\n{INCOMPLETE}the {figure} figure: {why} -->\n"));
    }
    svg
}

/// Why a figure was drawn in part, where it was (every `*_svg` keeps a note of why).
pub fn incomplete(svg: &[u8]) -> Option<String> {
    let text = std::str::from_utf8(svg).ok()?;
    let at = text.rfind(INCOMPLETE)? + INCOMPLETE.len();
    let end = text[at..].find(" -->").map_or(text.len(), |e| at + e);
    Some(text[at..end].to_string())
}

type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;
pub(crate) type Drawn = Result<(), Box<dyn std::error::Error>>;

/// A polyline with its legend entry (a short stroke of the same style).
fn labelled_line(
    chart: &mut Chart,
    points: impl IntoIterator<Item = (f64, f64)>,
    style: ShapeStyle,
    label: &str,
) -> Drawn {
    chart
        .draw_series(LineSeries::new(points, style))?
        .label(label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], style));
    Ok(())
}

/// Every how many points a path of `len` points is drawn: about 400 in all, whatever its
/// knots, so that figures stay small.
fn stride(len: usize) -> usize {
    (len / 400).max(1)
}

/// A path's points (cells) as figure coordinates (km), thinned by [`stride`].
fn path_km(points: &[[f64; 2]], km: f64) -> impl Iterator<Item = (f64, f64)> + '_ {
    points
        .iter()
        .step_by(stride(points.len()))
        .chain(points.last())
        .map(move |q| (q[0] * km, q[1] * km))
}

/// The legend box every figure draws.
fn legend<'a, 'b: 'a>(chart: &mut Chart<'a, 'b>, position: SeriesLabelPosition) -> Drawn {
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

/// The field (speed colour map and arrows), obstacles (discs at several times when they
/// move or grow, coloured by time) and the paths. One path is coloured by arrival time;
/// several get a colour each.
pub fn plan_svg(scenario: &Scenario, paths: &[PlotPath]) -> String {
    plan_svg_with_reference(scenario, paths, None)
}

/// [`plan_svg`] with a reference path drawn in grey beneath the others (the graph
/// baseline's refined path beside a planner's), leaving their colours as they are.
pub fn plan_svg_with_reference(
    scenario: &Scenario,
    paths: &[PlotPath],
    reference: Option<&PlotPath>,
) -> String {
    plan_svg_with_references(scenario, paths, reference.as_slice(), None)
}

/// [`plan_svg`] with reference paths drawn dashed over the others: one in grey (the graph
/// baseline beside a planner's path), several coloured by their order from blue to red with
/// a dot where each begins (a mission's plans over its executed tracks), named `grey_label`
/// in the legend when given.
pub fn plan_svg_with_references(
    scenario: &Scenario,
    paths: &[PlotPath],
    references: &[&PlotPath],
    grey_label: Option<&str>,
) -> String {
    let mut svg = String::new();
    let r = draw_plan(scenario, paths, references, grey_label, None, &mut svg);
    whole("plan", svg, r)
}

/// The level set's reachable fronts at several times (MODEL.md §18), as segments in cells.
#[derive(Debug, Clone, Default)]
pub struct Fronts {
    /// `T*`: the fronts are coloured by their time over it, as the path is.
    pub horizon_s: f64,
    pub lines: Vec<(f64, Vec<[[f64; 2]; 2]>)>,
}

/// [`plan_svg_with_references`] with the reachable fronts drawn over the field beneath
/// the paths, as Lolla et al.'s figures draw them.
pub fn plan_svg_with_fronts(
    scenario: &Scenario,
    paths: &[PlotPath],
    references: &[&PlotPath],
    fronts: &Fronts,
) -> String {
    let mut svg = String::new();
    let r = draw_plan(scenario, paths, references, None, Some(fronts), &mut svg);
    whole("level-set plan", svg, r)
}

/// What a plan figure's axes are: east/north in MODEL.md's frame (and §15's about
/// `origin_lonlat`), but a projected grid's own X/Y, which may be turned from north
/// (NorKyst's are 65 degrees); with a grid mapping, the angle from +Y to true north at the
/// domain's centre, which a north arrow shows.
struct Axes {
    names: [&'static str; 2],
    north_deg: Option<f64>,
}

impl Axes {
    fn of(scenario: &Scenario) -> Axes {
        let projected = scenario
            .current
            .grid
            .as_ref()
            .is_some_and(|g| !g.origin.geographic);
        let centre = [scenario.domain.width / 2.0, scenario.domain.height / 2.0];
        match &scenario.georef {
            Some(g @ crate::model::geo::Georef::Mapped { .. }) => Axes {
                names: ["grid X (km)", "grid Y (km)"],
                north_deg: g.north_deg(centre).ok(),
            },
            _ if projected => Axes {
                names: ["grid X (km)", "grid Y (km)"],
                north_deg: None,
            },
            _ => Axes {
                names: ["east (km)", "north (km)"],
                north_deg: None,
            },
        }
    }
}

/// A north arrow on a white disc in the plot's upper left corner (S and D, often at the
/// lower left and upper right, stay clear), `deg` clockwise from +Y.
fn north_arrow(
    chart: &mut Chart<'_, '_>,
    ext: [f64; 4],
    km: f64,
    deg: f64,
) -> Result<(), Box<dyn std::error::Error>> {
    let (w, h) = ((ext[1] - ext[0]) * km, (ext[3] - ext[2]) * km);
    let len = 0.045 * w.min(h);
    let centre = (ext[0] * km + 2.0 * len, ext[3] * km - 2.0 * len);
    chart.draw_series([Polygon::new(
        circle([centre.0 / km, centre.1 / km], 1.7 * len / km, km),
        WHITE.mix(0.85).filled(),
    )])?;
    let (sa, ca) = deg.to_radians().sin_cos();
    let tip = (centre.0 + len * sa, centre.1 + len * ca);
    let tail = (centre.0 - len * sa, centre.1 - len * ca);
    // The head's two barbs, 25 degrees either side of the shaft, a third of its length.
    let barb = |turn: f64| {
        let (s, c) = (deg + 180.0 + turn).to_radians().sin_cos();
        (tip.0 + 0.6 * len * s, tip.1 + 0.6 * len * c)
    };
    let style = BLACK.stroke_width(2);
    chart.draw_series([
        PathElement::new(vec![tail, tip], style),
        PathElement::new(vec![barb(-25.0), tip, barb(25.0)], style),
    ])?;
    let label = (centre.0 + 1.3 * len * sa, centre.1 + 1.3 * len * ca);
    chart.draw_series([Text::new(
        "N",
        label,
        ("sans-serif", 14)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Center)),
    )])?;
    Ok(())
}

/// For each obstacle, where a drawn 3-D path enters its disc while above or below its
/// depth range, what its label says: the range and the path's depths inside the disc.
/// All `None` in 2-D, where every disc holds at every depth.
fn depth_crossings(scenario: &Scenario, paths: &[PlotPath]) -> Vec<Option<String>> {
    let cell = scenario.domain.cell_size_m;
    let label = |o: &crate::model::scenario::Obstacle| {
        let [top, bottom] = o.depth_m.filter(|_| scenario.depth.is_some())?;
        let disc = o.in_cells(cell);
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in paths {
            let Some(z) = &p.trace.depths_m else {
                continue;
            };
            for (i, x) in p.trace.points.iter().enumerate() {
                let t = p.trace.times_s.as_ref().map_or(0.0, |t| t[i]);
                let (c, r) = disc.at(t);
                if (x[0] - c[0]).hypot(x[1] - c[1]) <= r {
                    lo = lo.min(z[i]);
                    hi = hi.max(z[i]);
                }
            }
        }
        let side = if lo > bottom {
            "under"
        } else if hi < top {
            "over"
        } else {
            "through"
        };
        lo.is_finite()
            .then(|| format!("{top:.0}-{bottom:.0} m; the path {side} it at {lo:.0}-{hi:.0} m"))
    };
    scenario.obstacles.iter().map(label).collect()
}

/// The field layer: the current's speed as a lightened colour map (land in sand), its
/// arrows, and their legend rows. Returns the largest speed and the arrows' spacing (cells),
/// which the colour bar and the arrows' scale show.
fn draw_field(
    chart: &mut Chart,
    scenario: &Scenario,
    has_land: bool,
    keys: &mut Vec<(String, Mark)>,
) -> Result<(f64, f64), Box<dyn std::error::Error>> {
    let d = scenario.domain;
    let km = d.cell_size_m / 1000.0;
    // Speed colour map, lightened so paths stay legible.
    let field = scenario.current.field();
    let step = d.width.max(d.height) / SPEED_GRID as f64;
    let (nx, ny) = (
        (d.width / step).ceil() as usize,
        (d.height / step).ceil() as usize,
    );
    let mut xs = Vec::with_capacity(nx * ny);
    let mut ys = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            xs.push((i as f64 + 0.5) * step);
            ys.push((j as f64 + 0.5) * step);
        }
    }
    let (mut u, mut v) = (vec![0.0; xs.len()], vec![0.0; xs.len()]);
    field.velocities(0.0, &xs, &ys, &mut u, &mut v);
    let speeds: Vec<f64> = u.iter().zip(&v).map(|(a, b)| a.hypot(*b)).collect();
    let vmax = speeds.iter().cloned().fold(1e-9, f64::max);
    // Still water has no field to draw (land, where there is any, still is).
    let calm = vmax < 1e-6;
    chart.draw_series(xs.iter().zip(&ys).zip(&speeds).map(|((&x, &y), &s)| {
        let h = step / 2.0;
        let rect = [((x - h) * km, (y - h) * km), ((x + h) * km, (y + h) * km)];
        // Land (MODEL.md §15): the current is undefined there.
        if !s.is_finite() {
            return Rectangle::new(rect, LAND.filled());
        }
        if calm {
            return Rectangle::new(rect, WHITE.filled());
        }
        let c = ViridisRGB::get_color_normalized(s, 0.0, vmax);
        let mix = |a: u8| ((a as f64 + 255.0 * 1.5) / 2.5) as u8;
        Rectangle::new(rect, RGBColor(mix(c.0), mix(c.1), mix(c.2)).filled())
    }))?;
    keys.push((
        if calm {
            "still water".to_string()
        } else {
            format!(
                "current speed, 0 (purple) to {vmax:.2} m/s (yellow); arrows along it, their \
                 length to the scale beside the map"
            )
        },
        Mark::Square(if calm {
            WHITE
        } else {
            ViridisRGB::get_color(0.6)
        }),
    ));

    if has_land {
        keys.push((
            "land (no current there, MODEL.md §15)".into(),
            Mark::Square(LAND),
        ));
    }

    // Arrows.
    let astep = d.width.max(d.height) / ARROW_GRID as f64;
    let arrow_style = RGBColor(60, 60, 60).stroke_width(1);
    for j in 0..(d.height / astep).ceil() as usize {
        for i in 0..(d.width / astep).ceil() as usize {
            let p = [(i as f64 + 0.5) * astep, (j as f64 + 0.5) * astep];
            let c = field.velocity(0.0, p);
            let s = c[0].hypot(c[1]);
            if s.is_nan() || s < 1e-9 {
                continue;
            }
            let len = 0.8 * astep * s / vmax;
            let (ux, uy) = (c[0] / s, c[1] / s);
            let tail = (p[0] - 0.5 * len * ux, p[1] - 0.5 * len * uy);
            let head = (p[0] + 0.5 * len * ux, p[1] + 0.5 * len * uy);
            let hl = 0.3 * len;
            let wing = |sgn: f64| {
                (
                    head.0 - hl * (ux * 0.866 - sgn * uy * 0.5),
                    head.1 - hl * (uy * 0.866 + sgn * ux * 0.5),
                )
            };
            let pts = [wing(1.0), head, wing(-1.0)];
            chart.draw_series([
                PathElement::new(
                    vec![(tail.0 * km, tail.1 * km), (head.0 * km, head.1 * km)],
                    arrow_style,
                ),
                PathElement::new(
                    pts.iter().map(|q| (q.0 * km, q.1 * km)).collect::<Vec<_>>(),
                    arrow_style,
                ),
            ])?;
        }
    }
    Ok((vmax, astep))
}

/// The obstacle layer: one disc when fixed, several coloured by time when they move or grow
/// (over `horizon`), the 3-D ones a path passes over or under dashed with their depths
/// (`crossings`, [`depth_crossings`]), and their legend rows.
fn draw_obstacles(
    chart: &mut Chart,
    scenario: &Scenario,
    horizon: f64,
    crossings: &[Option<String>],
    keys: &mut Vec<(String, Mark)>,
) -> Drawn {
    let d = scenario.domain;
    let km = d.cell_size_m / 1000.0;
    let passed = crossings.iter().any(Option::is_some);
    // Obstacles: one disc when fixed, several coloured by time when they move or grow; in
    // 3-D, those a path crosses over or under are dashed and say at what depths.
    for (o, crossing) in scenario.obstacles.iter().zip(crossings) {
        let dynamic = o.growth_mps > 0.0 || o.velocity_mps != [0.0, 0.0];
        let snaps = if dynamic && horizon > 0.0 {
            OBSTACLE_SNAPSHOTS
        } else {
            1
        };
        for k in 0..snaps {
            let f = if snaps == 1 {
                0.0
            } else {
                k as f64 / (snaps - 1) as f64
            };
            let (c, r) = o.disc_at(f * horizon, d.cell_size_m);
            // Not red: ASD's paths are red (the paper's colours).
            let colour = if dynamic { time_colour(f) } else { OBSTACLE };
            let outline = circle(c, r, km);
            match crossing {
                // A disc the path crosses above or below it: dashed, with its depths.
                Some(text) if k + 1 == snaps => {
                    chart.draw_series(DashedLineSeries::new(
                        outline.clone(),
                        5,
                        4,
                        colour.stroke_width(2),
                    ))?;
                    chart.draw_series([Text::new(
                        text.clone(),
                        ((c[0] + 1.05 * r) * km, (c[1] - 1.05 * r) * km),
                        ("sans-serif", 11)
                            .into_font()
                            .color(&BLACK)
                            .pos(Pos::new(HPos::Left, VPos::Top)),
                    )])?;
                }
                _ => {
                    chart.draw_series([PathElement::new(outline, colour.stroke_width(1))])?;
                }
            }
            // Each snapshot of a moving or growing obstacle says when it is drawn.
            // Beside the disc, across its motion, so that neighbouring snapshots' labels
            // do not sit on each other or on the discs.
            if snaps > 1 {
                let [vx, vy] = o.velocity_mps;
                let (at, pos) = if vy.abs() >= vx.abs() {
                    (
                        ((c[0] + 1.1 * r) * km, c[1] * km),
                        Pos::new(HPos::Left, VPos::Center),
                    )
                } else {
                    (
                        (c[0] * km, (c[1] + 1.1 * r) * km),
                        Pos::new(HPos::Center, VPos::Bottom),
                    )
                };
                chart.draw_series([Text::new(
                    format!("{:.1} h", f * horizon / 3600.0),
                    at,
                    ("sans-serif", 11).into_font().color(&colour).pos(pos),
                )])?;
            }
            chart.draw_series([Polygon::new(circle(c, r, km), colour.mix(0.25).filled())])?;
        }
    }
    // The legend says only what was drawn: the moving or growing obstacles' snapshots only
    // where there are some.
    let any_dynamic = (scenario.obstacles.iter())
        .any(|o| (o.growth_mps > 0.0 || o.velocity_mps != [0.0, 0.0]) && horizon > 0.0);
    if !scenario.obstacles.is_empty() {
        let text = if any_dynamic {
            "obstacle (2 sigma disc; one that moves or grows at several times, coloured as the \
             arrival: blue at the start to red at the end)"
        } else {
            "obstacle (2 sigma disc)"
        };
        keys.push((text.into(), Mark::Disc(OBSTACLE.mix(0.4))));
        if passed {
            keys.push((
                "dashed: an obstacle a path passes over or under (its depth range and the \
                 path's depths there beside it; depth.png shows the section)"
                    .into(),
                Mark::Dashed(OBSTACLE.stroke_width(2)),
            ));
        }
    }
    Ok(())
}

/// The path layer: each path (a lone timed one coloured as `lone` says, the others in
/// their schemes' colours), then the references dashed over them, with their legend rows
/// (the references' first).
fn draw_paths(
    chart: &mut Chart,
    paths: &[PlotPath],
    references: &[&PlotPath],
    grey_label: Option<&str>,
    lone: Option<Lone>,
    km: f64,
    keys: &mut Vec<(String, Mark)>,
) -> Drawn {
    // The references' legend rows first; they are drawn after the paths, dashed, so that
    // one on the same route stays visible.
    // One reference is grey; several (a mission's plans) are coloured by their order, teal
    // the first to magenta the last (not the blue and red of the tracks they are drawn
    // over), so that plans on the same route stay apart.
    let reference = BASELINE.stroke_width(2);
    let ordered = references.len() > 1;
    let reference_style = |k: usize| {
        if ordered {
            order_colour(k as f64 / (references.len() - 1) as f64).stroke_width(1)
        } else {
            reference
        }
    };
    if let Some(r) = references.first() {
        let label = grey_label.unwrap_or(&r.label);
        let mark = if ordered {
            Mark::Dashed(order_colour(0.5).stroke_width(2))
        } else {
            Mark::Dashed(reference)
        };
        keys.push((label.to_string(), mark));
    }
    for (n, p) in paths.iter().enumerate() {
        let pts = &p.trace.points;
        if let Some(lone) = lone {
            let stride = stride(pts.len());
            // Unreachable as None: `lone` is a path with a travel time, and a trace keeps its
            // times exactly when the travel time is defined.
            let times = p.trace.times_s.as_ref().expect("a timed path");
            let speeds = p.trace.speeds_mps.as_deref().unwrap_or_default();
            keys.push((p.label.clone(), Mark::Line(lone.key().stroke_width(3))));
            let mut i = 0;
            while i + 1 < pts.len() {
                let j = (i + stride).min(pts.len() - 1);
                let colour = lone.colour(times[i], speeds.get(i).copied().unwrap_or(0.0));
                let seg = PathElement::new(
                    vec![
                        (pts[i][0] * km, pts[i][1] * km),
                        (pts[j][0] * km, pts[j][1] * km),
                    ],
                    colour.stroke_width(3),
                );
                chart.draw_series([seg])?;
                i = j;
            }
        } else {
            // Earlier paths wider, so a later one drawn on top of the same route leaves
            // them visible at its sides.
            let width = 2 + (paths.len() - 1 - n).min(2) as u32;
            let style = scheme_colour(&p.label, n).stroke_width(width);
            chart.draw_series(LineSeries::new(path_km(pts, km), style))?;
            keys.push((p.label.clone(), Mark::Line(style)));
        }
    }

    for (k, r) in references.iter().enumerate() {
        let style = reference_style(k);
        chart.draw_series(DashedLineSeries::new(
            path_km(&r.trace.points, km).collect::<Vec<_>>(),
            7,
            5,
            style,
        ))?;
        // Where each of several began: the vehicle's position when it was made.
        if let (true, Some(&[x, y])) = (ordered, r.trace.points.first()) {
            chart.draw_series([Circle::new((x * km, y * km), 3, style.color.filled())])?;
        }
    }
    Ok(())
}

/// Where each failing path fails (a cross), S and D, with their legend rows.
fn draw_markers(
    chart: &mut Chart,
    scenario: &Scenario,
    failing: &[&PlotPath],
    km: f64,
    keys: &mut Vec<(String, Mark)>,
) -> Drawn {
    for p in failing {
        let Some(&[x, y]) = p.trace.points.last() else {
            continue;
        };
        let why = p.trace.evaluation.failure.map_or("", |f| f.as_str());
        chart.draw_series([Cross::new((x * km, y * km), 7, BLACK.stroke_width(3))])?;
        let name = p.label.split(" (").next().unwrap_or(&p.label);
        keys.push((format!("where {name} fails ({why})"), Mark::Cross));
    }

    let (s, g) = (scenario.start, scenario.goal);
    let green = RGBColor(0, 150, 0);
    chart.draw_series([Circle::new((s[0] * km, s[1] * km), 6, BLACK.filled())])?;
    chart.draw_series([TriangleMarker::new(
        (g[0] * km, g[1] * km),
        8,
        green.filled(),
    )])?;
    keys.push(("start S".into(), Mark::Disc(BLACK.to_rgba())));
    keys.push(("goal D".into(), Mark::Triangle(green)));
    Ok(())
}

/// The colour bars beside the map: the current's speed up to `vmax` (as the map is tinted)
/// with the arrows' scale (`arrow_px` for `vmax`), where there is a current; the arrival
/// time or the vehicle's speed, where one path is coloured by it (`lone`).
fn draw_bars(
    bars: &DrawingArea<SVGBackend, plotters::coord::Shift>,
    vmax: Option<f64>,
    arrow_px: i32,
    lone: Option<Lone>,
) -> Drawn {
    if let Some(vmax) = vmax {
        let tint = |f: f64| {
            let c = ViridisRGB::get_color_normalized(f, 0.0, 1.0);
            let mix = |a: u8| ((a as f64 + 255.0 * 1.5) / 2.5) as u8;
            RGBColor(mix(c.0), mix(c.1), mix(c.2))
        };
        colour_bar(bars, 10, "speed, m/s", "0", &format!("{vmax:.2}"), tint)?;
        let (_, h) = bars.dim_in_pixel();
        let y = h as i32 - 30;
        let style = RGBColor(60, 60, 60).stroke_width(1);
        let (x0, x1) = (8, 8 + arrow_px);
        let head = (arrow_px / 3).clamp(3, 8);
        bars.draw(&PathElement::new(vec![(x0, y), (x1, y)], style))?;
        bars.draw(&PathElement::new(
            vec![
                (x1 - head, y - head / 2),
                (x1, y),
                (x1 - head, y + head / 2),
            ],
            style,
        ))?;
        let font = ("sans-serif", 11).into_font().color(&BLACK);
        bars.draw_text(&format!("{vmax:.2} m/s"), &font, (x0, y + 6))?;
    }
    match lone {
        Some(Lone::Time(horizon)) => {
            let hi = format!("{:.2}", horizon / 3600.0);
            colour_bar(bars, 65, "arrival, h", "0", &hi, time_colour)?;
        }
        Some(Lone::Speed([lo, hi])) => {
            let (lo, hi) = (format!("{lo:.2}"), format!("{hi:.2}"));
            colour_bar(bars, 65, "vehicle, m/s", &lo, &hi, speed_colour)?;
        }
        None => {}
    }
    Ok(())
}

/// A plan figure's title: the scenario, with the colouring of a lone timed path, and the
/// time a time-varying field is drawn at (the mission's start).
fn plan_caption(scenario: &Scenario, lone: Option<Lone>) -> String {
    let caption = match lone {
        Some(Lone::Time(horizon)) => format!(
            "{}: path coloured by arrival time, 0 (blue) to {:.2} h (red)",
            scenario.name,
            horizon / 3600.0
        ),
        Some(Lone::Speed([lo, hi])) => format!(
            "{}: path coloured by speed through the water, {lo:.2} (green) to {hi:.2} m/s \
             (purple)",
            scenario.name
        ),
        None => scenario.name.clone(),
    };
    // An ensemble's figure is over its members' mean current (MODEL.md §20), the path's
    // times their mean arrival.
    let caption = match &scenario.current.members {
        Some(m) => format!(
            "{caption}, the mean of {} members (arrivals.svg has each)",
            m.len()
        ),
        None => caption,
    };
    let current = match &scenario.current.members {
        Some(_) => "the members' mean current",
        None => "current",
    };
    match (&scenario.current.grid, scenario.start_epoch) {
        (Some(g), Some(t)) if !g.is_steady() => format!(
            "{caption} ({current} at the start, {})",
            crate::model::field::cftime::format(t)
        ),
        _ => caption,
    }
}

/// A plan figure's extent and sizes.
struct Canvas {
    /// The plotted extent `[x0, x1, y0, y1]`, cells: the domain, grown to hold every drawn
    /// obstacle snapshot (a moving obstacle may leave the domain during the mission; it is
    /// drawn whole).
    ext: [f64; 4],
    /// The map's pixels (with a strip for colour bars).
    map_size: (u32, u32),
    /// The colour bars' strip: none where there is none to draw (still water, nothing but
    /// obstacles and land, and more than one path).
    bar_strip: u32,
    /// The whole figure, the legend's `rows` below the map.
    size: (u32, u32),
}

impl Canvas {
    fn of(scenario: &Scenario, paths: usize, horizon: f64, rows: usize) -> Canvas {
        let d = scenario.domain;
        let ext = extent(scenario, horizon);
        let shown = crate::model::scenario::Domain {
            width: ext[1] - ext[0],
            height: ext[3] - ext[2],
            cell_size_m: d.cell_size_m,
        };
        let map_size = plan_size(&shown);
        let c = &scenario.current;
        let still = c.grid.is_none() && c.vortices.is_empty() && c.background_mps == [0.0, 0.0];
        let bar_strip = if still && !(paths == 1 && horizon > 0.0) {
            0
        } else {
            BAR_STRIP
        };
        let size = (
            map_size.0 - BAR_STRIP + bar_strip,
            map_size.1 + legend_strip(rows),
        );
        Canvas {
            ext,
            map_size,
            bar_strip,
            size,
        }
    }
}

fn draw_plan(
    scenario: &Scenario,
    paths: &[PlotPath],
    references: &[&PlotPath],
    grey_label: Option<&str>,
    fronts: Option<&Fronts>,
    svg: &mut String,
) -> Result<(), Box<dyn std::error::Error>> {
    let d = scenario.domain;
    let km = d.cell_size_m / 1000.0;
    let horizon = paths
        .iter()
        .filter_map(|p| p.trace.evaluation.travel_time_s)
        .fold(0.0, f64::max);
    // One legend row each: the field, land, the obstacles, the references, each path, each
    // failing path's mark, S, D.
    let has_land = (scenario.current.grid.as_ref()).is_some_and(|g| g.land_nodes.contains(&true));
    let crossings = depth_crossings(scenario, paths);
    let passed = crossings.iter().any(Option::is_some);
    let failing: Vec<&PlotPath> = paths
        .iter()
        .filter(|p| p.trace.evaluation.failure.is_some() && !p.trace.points.is_empty())
        .collect();
    let rows = [
        has_land,
        !scenario.obstacles.is_empty(),
        passed,
        !references.is_empty(),
        fronts.is_some(),
    ]
    .into_iter()
    .map(usize::from)
    .sum::<usize>()
        + 3
        + paths.len()
        + failing.len();
    let canvas = Canvas::of(scenario, paths.len(), horizon, rows);
    let lone = Lone::of(scenario, paths, horizon);
    let (ext, map_size, bar_strip, size) =
        (canvas.ext, canvas.map_size, canvas.bar_strip, canvas.size);
    let root = SVGBackend::with_string(svg, size).into_drawing_area();
    root.fill(&WHITE)?;
    let (upper, strip) = root.split_vertically(map_size.1);
    let mut keys: Vec<(String, Mark)> = Vec::with_capacity(rows);
    let (map, bars) = upper.split_horizontally(size.0 - bar_strip);
    let (caption, font) = fitted(plan_caption(scenario, lone), map.dim_in_pixel().0);
    let mut chart = ChartBuilder::on(&map)
        .caption(caption, font)
        .margin(MAP_MARGIN)
        .x_label_area_size(MAP_X_LABELS)
        .y_label_area_size(MAP_Y_LABELS)
        .build_cartesian_2d(ext[0] * km..ext[1] * km, ext[2] * km..ext[3] * km)?;
    let axes = Axes::of(scenario);
    chart
        .configure_mesh()
        .x_desc(axes.names[0])
        .y_desc(axes.names[1])
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_label_formatter(&|y| format!("{y:.0}"))
        .disable_mesh()
        .draw()?;

    let (vmax, astep) = draw_field(&mut chart, scenario, has_land, &mut keys)?;
    let calm = vmax < 1e-6;

    // The domain's edge, where the figure extends past it.
    if ext != [0.0, d.width, 0.0, d.height] {
        let (w, h) = (d.width * km, d.height * km);
        chart.draw_series([PathElement::new(
            vec![(0.0, 0.0), (w, 0.0), (w, h), (0.0, h), (0.0, 0.0)],
            BLACK.stroke_width(1),
        )])?;
    }

    draw_obstacles(&mut chart, scenario, horizon, &crossings, &mut keys)?;

    if let Some(f) = fronts {
        for (tau, segments) in &f.lines {
            let colour = time_colour(tau / f.horizon_s.max(1e-9)).stroke_width(1);
            chart.draw_series(segments.iter().map(|[a, b]| {
                PathElement::new(vec![(a[0] * km, a[1] * km), (b[0] * km, b[1] * km)], colour)
            }))?;
        }
        keys.push((
            format!(
                "reachable front every {} (level set, MODEL.md §18), coloured by its time",
                crate::output::hms(f.horizon_s / f.lines.len().max(1) as f64)
            ),
            Mark::Line(time_colour(0.5).stroke_width(1)),
        ));
    }

    draw_paths(
        &mut chart, paths, references, grey_label, lone, km, &mut keys,
    )?;

    if let Some(a) = axes.north_deg {
        north_arrow(&mut chart, ext, km, a)?;
    }
    // The arrows' scale, in the map's own pixels: the longest arrow is `vmax`.
    let arrow_px = {
        let a = chart.backend_coord(&(0.0, 0.0));
        let b = chart.backend_coord(&(0.8 * astep * km, 0.0));
        (b.0 - a.0).max(4)
    };

    draw_markers(&mut chart, scenario, &failing, km, &mut keys)?;
    // Below the map, so no part of the field is covered; aligned with the plot's left edge
    // (the chart's margin and the y axis's label area).
    debug_assert_eq!(keys.len(), rows, "the strip was sized for {rows} rows");
    draw_keys(&strip, (MAP_MARGIN + MAP_Y_LABELS) as i32, &keys)?;
    draw_bars(&bars, (!calm).then_some(vmax), arrow_px, lone)?;
    root.present()?;
    Ok(())
}

/// A 3-D path's depth section (MODEL.md §19): depth (m, down) against the distance along the
/// path over the ground (km); the floor `Z` and, where the path passes over or under an
/// obstacle's disc at the time it is there, that obstacle's depth range drawn over the
/// stretch. Empty for a 2-D trace.
pub fn depth_section_svg(scenario: &Scenario, trace: &PathTrace, label: &str) -> String {
    let mut svg = String::new();
    if let (Some(depth), Some(z)) = (&scenario.depth, &trace.depths_m) {
        let r = draw_depth_section(scenario, depth, trace, z, label, &mut svg);
        return whole("depth section", svg, r);
    }
    svg
}

fn draw_depth_section(
    scenario: &Scenario,
    depth: &crate::model::scenario::Depth,
    trace: &PathTrace,
    z: &[f64],
    label: &str,
    svg: &mut String,
) -> Drawn {
    let cell = scenario.domain.cell_size_m;
    let mut along = vec![0.0];
    for w in trace.points.windows(2) {
        let d = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]) * cell / 1000.0;
        along.push(along[along.len() - 1] + d);
    }
    let length = along.last().copied().unwrap_or(0.0).max(1e-9);
    let bottom = depth.depth_m;
    let root = SVGBackend::with_string(svg, (900, 420)).into_drawing_area();
    root.fill(&WHITE)?;
    let (caption, font) = fitted(
        format!("{}: depth along the path (MODEL.md §19)", scenario.name),
        900,
    );
    let mut chart = ChartBuilder::on(&root)
        .caption(caption, font)
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        // Depth grows downwards: the axis runs from the floor (bottom) to the surface.
        .build_cartesian_2d(0.0..length, (bottom * 1.05)..(-0.02 * bottom))?;
    chart
        .configure_mesh()
        .x_desc("distance along the path over the ground (km)")
        .y_desc("depth (m)")
        .draw()?;
    // The floor: below Z is out of the domain.
    chart
        .draw_series(std::iter::once(Rectangle::new(
            [(0.0, bottom), (length, bottom * 1.05)],
            SEA_FLOOR.filled(),
        )))?
        .label(format!("sea floor ({bottom} m)"))
        .legend(|(x, y)| Rectangle::new([(x, y - 4), (x + 14, y + 4)], SEA_FLOOR.filled()));
    // Each obstacle's depth range over the stretches where the path is within its disc.
    let mut labelled = false;
    for o in &scenario.obstacles {
        let disc = o.in_cells(cell);
        let [top, floor] = o.depth_m.unwrap_or([0.0, bottom]);
        let inside: Vec<bool> = (trace.points.iter().enumerate())
            .map(|(i, p)| {
                let t = trace.times_s.as_ref().map_or(0.0, |t| t[i]);
                let (c, r) = disc.at(t);
                (p[0] - c[0]).hypot(p[1] - c[1]) <= r
            })
            .collect();
        let mut i = 0;
        while i < inside.len() {
            if !inside[i] {
                i += 1;
                continue;
            }
            let first = i;
            while i < inside.len() && inside[i] {
                i += 1;
            }
            let rect = Rectangle::new(
                [(along[first], top), (along[i - 1], floor.min(bottom))],
                OBSTACLE.mix(0.45).filled(),
            );
            let drawn = chart.draw_series(std::iter::once(rect))?;
            if !labelled {
                drawn
                    .label("obstacle's depth range where the path is within its disc")
                    .legend(|(x, y)| {
                        Rectangle::new([(x, y - 4), (x + 14, y + 4)], OBSTACLE.mix(0.45).filled())
                    });
                labelled = true;
            }
        }
    }
    labelled_line(
        &mut chart,
        along.iter().copied().zip(z.iter().copied()),
        RGBColor(200, 30, 30).stroke_width(2),
        label,
    )?;
    legend(&mut chart, SeriesLabelPosition::UpperRight)?;
    root.present()?;
    Ok(())
}

/// One run's best-so-far curve for [`convergence_svg`].
#[derive(Debug, Clone)]
pub struct Curve {
    pub label: String,
    /// `[progress, B]`: progress in the figure's [`Progress`] unit.
    pub points: Vec<[f64; 2]>,
    /// Where the run converged (its convergence generation), marked with a dot.
    pub converged: Option<[f64; 2]>,
}

impl Curve {
    /// `r`'s curve in its own unit (iterations for a run of `plan`, evaluations for a
    /// budgeted search) with its convergence marked.
    pub fn of(label: impl Into<String>, r: &RunResult) -> (Progress, Curve) {
        let (unit, points) = r.progress_curve();
        let converged = (r.convergence_record())
            .filter(|c| c.best_cost_s.is_finite())
            .map(|c| [unit.of(c), c.best_cost_s]);
        let curve = Curve {
            label: label.into(),
            points,
            converged,
        };
        (unit, curve)
    }
}

/// Best-so-far cost against progress under `title`, one [`Curve`] per run; infinite values
/// are left out. `reference` (what the gap is measured against: the graph baseline's
/// refined time, or the level set's `T*`, with its name) is drawn as a dashed horizontal
/// line. A run with no finite value at all says so instead of drawing empty axes.
pub fn convergence_svg(
    title: &str,
    unit: Progress,
    curves: &[Curve],
    reference: Option<(&str, f64)>,
) -> String {
    convergence_svg_of(title, unit, curves, reference, "travel time (s)")
}

/// [`convergence_svg`] of costs other than the travel time, `y_desc` naming them (the
/// energy of `plan --objective energy`, MODEL.md §21).
pub fn convergence_svg_of(
    title: &str,
    unit: Progress,
    curves: &[Curve],
    reference: Option<(&str, f64)>,
    y_desc: &str,
) -> String {
    let mut svg = String::new();
    let r = draw_convergence(title, unit, curves, reference, y_desc, &mut svg);
    whole("convergence", svg, r)
}

fn draw_convergence(
    title: &str,
    unit: Progress,
    curves: &[Curve],
    reference: Option<(&str, f64)>,
    y_desc: &str,
    svg: &mut String,
) -> Result<(), Box<dyn std::error::Error>> {
    let baseline = reference.map(|r| r.1);
    let any_finite = curves
        .iter()
        .any(|c| c.points.iter().any(|p| p[1].is_finite()));
    if !any_finite {
        return draw_nothing_feasible(title, svg);
    }
    let (lo, hi) = convergence_range(curves, baseline);
    let pad = 0.05 * (hi - lo);
    let top = hi + pad;
    let right = (curves.iter())
        .flat_map(|c| c.points.iter().map(|p| p[0]))
        .fold(1.0, f64::max);
    let root = SVGBackend::with_string(svg, (800, 500)).into_drawing_area();
    root.fill(&WHITE)?;
    let (title, font) = fitted(title.to_string(), 800);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, font)
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..right, (lo - pad)..(hi + pad))?;
    // Enough decimals that neighbouring ticks differ when the curves span a few seconds.
    let decimals = (2.0 - (hi - lo).log10().floor()).clamp(0.0, 4.0) as usize;
    let y_label = move |y: &f64| format!("{y:.decimals$}");
    let x_desc = match unit {
        Progress::Iterations => "iteration",
        Progress::Evaluations => "evaluations (the search's generations, then its polish)",
    };
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_label_formatter(&y_label)
        .draw()?;
    for (n, c) in curves.iter().enumerate() {
        let colour = scheme_colour(&c.label, n);
        let finite = c.points.iter().filter(|p| p[1].is_finite());
        labelled_line(
            &mut chart,
            finite.map(|p| (p[0], p[1].min(top))),
            colour.stroke_width(2),
            &c.label,
        )?;
    }
    draw_convergence_marks(&mut chart, unit, curves, top)?;
    if let Some(b) = baseline.filter(|b| b.is_finite()) {
        let label = reference.map_or("reference", |r| r.0);
        draw_reference_line(&mut chart, b, right, label)?;
    }
    legend(&mut chart, SeriesLabelPosition::UpperRight)?;
    root.present()?;
    Ok(())
}

/// The convergence figure when no iteration had a feasible candidate: its title and a
/// line saying so.
fn draw_nothing_feasible(title: &str, svg: &mut String) -> Drawn {
    let root = SVGBackend::with_string(svg, (800, 500)).into_drawing_area();
    root.fill(&WHITE)?;
    let style = ("sans-serif", 18).into_font();
    root.draw_text(title, &style.color(&BLACK), (20, 20))?;
    root.draw_text(
        "no feasible candidate in any iteration: nothing to draw",
        &("sans-serif", 16).into_font().color(&RGBColor(150, 0, 0)),
        (120, 240),
    )?;
    root.present()?;
    Ok(())
}

/// The convergence figure's `(lo, hi)` of travel time, fitted to where the curves settle:
/// the top is the highest value a tenth of the way into any curve (the first generations'
/// far worse paths leave the plot at its top edge), so that the descent fills the figure
/// rather than its bottom fifth.
fn convergence_range(curves: &[Curve], baseline: Option<f64>) -> (f64, f64) {
    let lo = (curves.iter())
        .flat_map(|c| c.points.iter().map(|p| p[1]))
        .chain(baseline)
        .filter(|x| x.is_finite())
        .fold(f64::INFINITY, f64::min);
    let settled = |c: &Curve| {
        let f: Vec<f64> = c
            .points
            .iter()
            .map(|p| p[1])
            .filter(|x| x.is_finite())
            .collect();
        (!f.is_empty()).then(|| f[(f.len() / 10).min(f.len() - 1)])
    };
    let hi = curves
        .iter()
        .filter_map(settled)
        .chain(baseline.filter(|b| b.is_finite()))
        .fold(f64::NEG_INFINITY, f64::max);
    if lo.is_finite() {
        (lo, hi.max(lo + 1e-3 * lo.abs().max(1.0)))
    } else {
        (0.0, 1.0)
    }
}

/// Each curve's convergence point as a dot of its colour, one legend entry for all.
fn draw_convergence_marks<'a, 'b: 'a>(
    chart: &mut Chart<'a, 'b>,
    unit: Progress,
    curves: &[Curve],
    top: f64,
) -> Drawn {
    let marks: Vec<(RGBColor, [f64; 2])> = (curves.iter().enumerate())
        .filter_map(|(n, c)| c.converged.map(|p| (scheme_colour(&c.label, n), p)))
        .collect();
    if marks.is_empty() {
        return Ok(());
    }
    chart
        .draw_series(
            marks
                .iter()
                .map(|(colour, p)| Circle::new((p[0], p[1].min(top)), 5, colour.filled())),
        )?
        .label(match unit {
            Progress::Iterations => "convergence generation (Eq. 39, MODEL.md §10)",
            Progress::Evaluations => {
                "convergence: the best within the stopping rule's tolerance of its final value"
            }
        })
        .legend(|(x, y)| Circle::new((x + 7, y), 4, BLACK.filled()));
    Ok(())
}

/// The reference time `b` as a grey dashed line across the figure (`right` its width),
/// labelled with its name and `b` as h:m:s.
fn draw_reference_line<'a, 'b: 'a>(
    chart: &mut Chart<'a, 'b>,
    b: f64,
    right: f64,
    label: &str,
) -> Drawn {
    let grey = BASELINE;
    let dash = right / 200.0;
    let dashes = (0..100)
        .map(|k| {
            let a = 2.0 * k as f64 * dash;
            PathElement::new(
                vec![(a, b), ((a + dash).min(right), b)],
                grey.stroke_width(1),
            )
        })
        .collect::<Vec<_>>();
    chart
        .draw_series(dashes)?
        .label(format!("{label} ({})", crate::output::hms(b)))
        .legend(move |(x, y)| {
            EmptyElement::at((x, y))
                + PathElement::new(vec![(0, 0), (5, 0)], grey)
                + PathElement::new(vec![(9, 0), (14, 0)], grey)
        });
    Ok(())
}

/// Best-cost distribution per algorithm/scheme pair: a box (quartiles), whiskers (min and
/// max) and every run as a dot. `groups` are `(label, best costs)`.
pub fn fitness_svg(study: &Study, groups: &[(String, Vec<f64>)]) -> String {
    let mut svg = String::new();
    let r = draw_fitness(study, groups, &mut svg);
    whole("fitness", svg, r)
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    let pos = q * (sorted.len() - 1) as f64;
    let (i, f) = (pos.floor() as usize, pos.fract());
    if i + 1 < sorted.len() {
        sorted[i] * (1.0 - f) + sorted[i + 1] * f
    } else {
        sorted[i]
    }
}

fn draw_fitness(
    study: &Study,
    groups: &[(String, Vec<f64>)],
    svg: &mut String,
) -> Result<(), Box<dyn std::error::Error>> {
    let all = || {
        groups
            .iter()
            .flat_map(|g| g.1.iter().copied())
            .chain(study.baseline_s)
            .chain(study.optimum_s)
    };
    let lo = all().fold(f64::INFINITY, f64::min);
    let hi = all().fold(f64::NEG_INFINITY, f64::max);
    let (lo, hi) = if lo.is_finite() {
        (lo, hi.max(lo + 1.0))
    } else {
        (0.0, 1.0)
    };
    let pad = 0.05 * (hi - lo);
    let root = SVGBackend::with_string(svg, (900, 520)).into_drawing_area();
    root.fill(&WHITE)?;
    let n = groups.len().max(1);
    let (caption, font) = fitted(format!("{}: best travel time per run", study.scenario), 900);
    let mut chart = ChartBuilder::on(&root)
        .caption(caption, font)
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(-0.5..n as f64 - 0.5, (lo - pad)..(hi + pad))?;
    let labels: Vec<String> = groups.iter().map(|g| g.0.clone()).collect();
    chart
        .configure_mesh()
        .x_labels(n)
        .x_label_formatter(&|x| {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < labels.len() {
                labels[i as usize].clone()
            } else {
                String::new()
            }
        })
        .x_desc("optimizer and scheme (box: quartiles; whiskers: best and worst; dots: runs)")
        .y_desc("travel time (s)")
        .y_label_formatter(&|y| format!("{y:.0}"))
        .disable_x_mesh()
        .draw()?;
    for (k, (label, xs)) in groups.iter().enumerate() {
        if xs.is_empty() {
            continue;
        }
        let mut s = xs.clone();
        s.sort_by(f64::total_cmp);
        let c = study_colour(label, k);
        let x = k as f64;
        let (q1, q2, q3) = (quantile(&s, 0.25), quantile(&s, 0.5), quantile(&s, 0.75));
        chart.draw_series([Rectangle::new(
            [(x - 0.25, q1), (x + 0.25, q3)],
            c.mix(0.25).filled(),
        )])?;
        chart.draw_series([
            PathElement::new(vec![(x - 0.25, q2), (x + 0.25, q2)], c.stroke_width(2)),
            PathElement::new(vec![(x, s[0]), (x, q1)], c.stroke_width(1)),
            PathElement::new(vec![(x, q3), (x, s[s.len() - 1])], c.stroke_width(1)),
        ])?;
        chart.draw_series(s.iter().enumerate().map(|(i, &v)| {
            Circle::new((x + 0.3 + 0.1 * ((i % 5) as f64 / 5.0), v), 2, c.filled())
        }))?;
    }
    if study.baseline_s.is_some() || study.optimum_s.is_some() {
        reference_lines(&mut chart, -0.5, n as f64 - 0.5, study)?;
        legend(&mut chart, SeriesLabelPosition::UpperRight)?;
    }
    root.present()?;
    Ok(())
}

/// Median and interquartile band of the best-so-far curves per pair; a run that stopped
/// early keeps its last value.
pub fn study_convergence_svg(study: &Study, groups: &[(String, Vec<Vec<f64>>)]) -> String {
    let mut svg = String::new();
    let r = draw_study_convergence(study, groups, &mut svg);
    whole("study convergence", svg, r)
}

/// What a study's figures say besides their runs: the scenario, the graph baseline's
/// refined time (drawn dashed, as on every figure) and the level set's `T*` (dotted).
pub struct Study<'a> {
    pub scenario: &'a str,
    pub baseline_s: Option<f64>,
    pub optimum_s: Option<f64>,
}

/// A study's colour for `label` (`GA-FS`, `QPSO-ASD`, ...): the scheme's (the paper's FS
/// blue, CC black, ASD red, as on every figure), lighter for the optimizers after GA.
fn study_colour(label: &str, n: usize) -> RGBColor {
    let c = scheme_colour(label, n);
    if label.starts_with("GA-") {
        c
    } else {
        let light = |a: u8| ((a as u16 + 2 * 170) / 3) as u8;
        RGBColor(light(c.0), light(c.1), light(c.2))
    }
}

/// The study's references across the chart: the graph baseline dashed, `T*` dotted.
fn reference_lines<'a, 'b: 'a>(
    chart: &mut Chart<'a, 'b>,
    x0: f64,
    x1: f64,
    study: &Study,
) -> Drawn {
    // Each line's dash, and its legend's three strokes (x from, to).
    let dashed = [[0, 5], [9, 14], [14, 14]];
    let dotted = [[0, 2], [6, 8], [12, 14]];
    let lines = [
        (
            study.baseline_s,
            "graph baseline, refined",
            BASELINE,
            7,
            dashed,
        ),
        (
            study.optimum_s,
            "least time T*, level set",
            OPTIMUM,
            2,
            dotted,
        ),
    ];
    for (at, what, colour, dash, strokes) in lines {
        let Some(b) = at else { continue };
        chart
            .draw_series(DashedLineSeries::new(
                vec![(x0, b), (x1, b)],
                dash,
                5,
                colour.stroke_width(1),
            ))?
            .label(format!("{what} ({})", crate::output::hms(b)))
            .legend(move |(x, y)| {
                let stroke = |[a, b]: [i32; 2]| PathElement::new(vec![(a, 0), (b, 0)], colour);
                EmptyElement::at((x, y))
                    + stroke(strokes[0])
                    + stroke(strokes[1])
                    + stroke(strokes[2])
            });
    }
    Ok(())
}

fn draw_study_convergence(
    study: &Study,
    groups: &[(String, Vec<Vec<f64>>)],
    svg: &mut String,
) -> Result<(), Box<dyn std::error::Error>> {
    let len = groups
        .iter()
        .flat_map(|g| g.1.iter().map(Vec::len))
        .max()
        .unwrap_or(1)
        .max(2);
    // Per group and iteration: (q25, median, q75) over runs.
    let bands: Vec<Vec<Option<(f64, f64, f64)>>> = groups
        .iter()
        .map(|(_, curves)| {
            (0..len)
                .map(|t| {
                    let mut v: Vec<f64> = curves
                        .iter()
                        .filter_map(|c| c.get(t).or(c.last()).copied())
                        .filter(|x| x.is_finite())
                        .collect();
                    if v.is_empty() {
                        return None;
                    }
                    v.sort_by(f64::total_cmp);
                    Some((quantile(&v, 0.25), quantile(&v, 0.5), quantile(&v, 0.75)))
                })
                .collect()
        })
        .collect();
    let vals = || bands.iter().flatten().flatten();
    let lo = vals()
        .map(|b| b.0)
        .chain(study.baseline_s)
        .chain(study.optimum_s)
        .fold(f64::INFINITY, f64::min);
    // The first iterations dwarf the rest; clip the axis at the 25 %-quantile of the start.
    let hi = vals().map(|b| b.2).fold(f64::NEG_INFINITY, f64::max);
    let (lo, hi) = if lo.is_finite() {
        (lo, hi.max(lo + 1.0))
    } else {
        (0.0, 1.0)
    };
    let pad = 0.05 * (hi - lo);
    let root = SVGBackend::with_string(svg, (900, 520)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "{}: best-so-far travel time, median and interquartile band over runs",
                study.scenario
            ),
            ("sans-serif", 18),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..(len - 1) as f64, (lo - pad)..(hi + pad))?;
    chart
        .configure_mesh()
        .x_desc("iteration")
        .y_desc("travel time (s)")
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_label_formatter(&|y| format!("{y:.0}"))
        .draw()?;
    for (k, ((label, _), band)) in groups.iter().zip(&bands).enumerate() {
        let c = study_colour(label, k);
        let pts: Vec<(usize, (f64, f64, f64))> = band
            .iter()
            .enumerate()
            .filter_map(|(t, b)| b.map(|b| (t, b)))
            .collect();
        if pts.is_empty() {
            continue;
        }
        let mut poly: Vec<(f64, f64)> = pts.iter().map(|(t, b)| (*t as f64, b.0)).collect();
        poly.extend(pts.iter().rev().map(|(t, b)| (*t as f64, b.2)));
        chart.draw_series([Polygon::new(poly, c.mix(0.15).filled())])?;
        let median = pts.iter().map(|(t, b)| (*t as f64, b.1));
        labelled_line(&mut chart, median, c.stroke_width(2), label)?;
    }
    reference_lines(&mut chart, 0.0, (len - 1) as f64, study)?;
    legend(&mut chart, SeriesLabelPosition::UpperRight)?;
    root.present()?;
    Ok(())
}

/// The machine's fonts, loaded once, with a sans-serif family that exists here (DejaVu,
/// Liberation, ... as the machine has them) standing in for the figures' `sans-serif`.
fn fonts() -> std::sync::Arc<resvg::usvg::fontdb::Database> {
    static FONTS: std::sync::OnceLock<std::sync::Arc<resvg::usvg::fontdb::Database>> =
        std::sync::OnceLock::new();
    FONTS
        .get_or_init(|| {
            let mut db = resvg::usvg::fontdb::Database::new();
            db.load_system_fonts();
            let mut families: Vec<String> = db
                .faces()
                .flat_map(|f| f.families.iter().map(|(name, _)| name.clone()))
                .filter(|n| n.contains("Sans") && !n.contains("Mono"))
                .collect();
            families.sort();
            if let Some(f) = families.first() {
                db.set_sans_serif_family(f.clone());
            }
            std::sync::Arc::new(db)
        })
        .clone()
}

/// A PNG of an SVG figure, for the many viewers that show no SVG: rendered by resvg with the
/// machine's fonts (on a machine with none the text is left out, the rest drawn). `None`
/// when the SVG cannot be rendered.
pub fn png(svg: &str) -> Option<Vec<u8>> {
    let opt = resvg::usvg::Options {
        fontdb: fonts(),
        ..Default::default()
    };
    let tree = resvg::usvg::Tree::from_str(svg, &opt).ok()?;
    let size = tree.size().to_int_size();
    let mut pixmap = resvg::tiny_skia::Pixmap::new(size.width(), size.height())?;
    pixmap.fill(resvg::tiny_skia::Color::WHITE);
    resvg::render(
        &tree,
        resvg::tiny_skia::Transform::default(),
        &mut pixmap.as_mut(),
    );
    pixmap.encode_png().ok()
}

/// Adds `NAME.png` after every `NAME.svg` of a run's files.
pub fn with_pngs(artifacts: Vec<crate::output::Artifact>) -> Vec<crate::output::Artifact> {
    let mut out = Vec::with_capacity(2 * artifacts.len());
    for a in artifacts {
        let png = a.name.strip_suffix(".svg").and_then(|stem| {
            let svg = std::str::from_utf8(&a.bytes).ok()?;
            Some(crate::output::Artifact::new(
                format!("{stem}.png"),
                png(svg)?,
            ))
        });
        out.push(a);
        out.extend(png);
    }
    out
}

/// The time–energy front (`plan --objective pareto`, MODEL.md §21): each plan's travel time
/// (hours) against its energy (Wh), joined by time, its two ends named.
pub fn front_svg(title: &str, points: &[(f64, f64)]) -> String {
    let mut svg = String::new();
    let r = draw_front(title, points, &mut svg);
    whole("front", svg, r)
}

fn draw_front(title: &str, points: &[(f64, f64)], svg: &mut String) -> Drawn {
    if points.is_empty() {
        return draw_nothing_feasible(title, svg);
    }
    let hours: Vec<(f64, f64)> = points.iter().map(|&(t, e)| (t / 3600.0, e)).collect();
    let span = |f: fn(&(f64, f64)) -> f64| {
        let (lo, hi) = (hours.iter().map(f))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(x), b.max(x))
            });
        let pad = 0.08 * (hi - lo).max(1e-9 * hi.abs().max(1.0));
        (lo - pad)..(hi + pad)
    };
    let root = SVGBackend::with_string(svg, (800, 500)).into_drawing_area();
    root.fill(&WHITE)?;
    let (title, font) = fitted(title.to_string(), 800);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, font)
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(span(|p| p.0), span(|p| p.1))?;
    chart
        .configure_mesh()
        .x_desc("travel time (h)")
        .y_desc("energy (Wh)")
        .draw()?;
    chart.draw_series(LineSeries::new(hours.iter().copied(), BLUE.stroke_width(2)))?;
    chart.draw_series(hours.iter().map(|&p| Circle::new(p, 4, BLUE.filled())))?;
    let style = ("sans-serif", 14).into_font().color(&BLACK);
    let left = style.pos(Pos::new(HPos::Left, VPos::Bottom));
    let right = style.pos(Pos::new(HPos::Right, VPos::Bottom));
    let ends = [
        (hours[0], "  fastest", left),
        (hours[hours.len() - 1], "least energy  ", right),
    ];
    for ((x, y), label, style) in ends {
        chart.draw_series(std::iter::once(Text::new(label, (x, y), style)))?;
    }
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The numbers of an SVG's text elements (its tick labels among them).
    fn numbers(svg: &str) -> Vec<f64> {
        svg.split(">\n")
            .filter_map(|t| t.split('\n').next())
            .filter_map(|t| t.trim().parse::<f64>().ok())
            .collect()
    }

    fn by_iteration(label: &str, best: &[f64]) -> Curve {
        Curve {
            label: label.into(),
            points: (best.iter().enumerate())
                .map(|(i, &b)| [i as f64, b])
                .collect(),
            converged: None,
        }
    }

    #[test]
    fn a_lone_path_is_coloured_by_speed_where_speed_is_a_gene_and_varies() {
        use crate::evaluation::cpu::CpuEvaluator;
        use crate::model::endurance::{Endurance, Power};
        let mut s = crate::testkit::open_scenario(4);
        s.endurance = Endurance {
            power: Some(Power::new(20.0, 100.0, s.speed_mps)),
            speed_range_mps: Some([2.0, 6.0]),
            ..s.endurance
        };
        let figure = |speeds: [f64; 4]| {
            let straight = crate::testkit::straight_control_points(&s);
            let cps: Vec<f64> = (straight.chunks(2).zip(speeds))
                .flat_map(|(p, v)| [p[0], p[1], v])
                .collect();
            let trace = CpuEvaluator::new(&s).trace(&cps);
            assert!(trace.evaluation.feasible());
            let path = PlotPath {
                label: "QPSO-OPEN".into(),
                trace,
            };
            assert!(incomplete(plan_svg(&s, std::slice::from_ref(&path)).as_bytes()).is_none());
            plan_svg(&s, &[path])
        };
        let varied = figure([2.0, 3.0, 5.0, 6.0]);
        assert!(varied.contains("coloured by speed through the water, 2.00 (green) to 6.00 m/s"));
        assert!(varied.contains("vehicle, m/s") && !varied.contains("arrival, h"));
        // The path's strokes run from the slowest segment's green to the fastest's purple, as
        // the bar says (the speed spline's midpoint values stay inside the genes' range).
        let strokes: Vec<RGBColor> = (varied.split("<polyline").skip(1))
            .filter(|e| e.contains("stroke-width=\"3\""))
            .filter_map(|e| e.split("stroke=\"#").nth(1))
            .map(|h| {
                let byte = |k: usize| u8::from_str_radix(&h[k..k + 2], 16).unwrap();
                RGBColor(byte(0), byte(2), byte(4))
            })
            .collect();
        let near = |a: RGBColor, b: RGBColor| {
            (a.0 as i32 - b.0 as i32).abs() + (a.1 as i32 - b.1 as i32).abs() < 30
        };
        // The first stroke is the path's start; the legend's swatch follows the path's.
        assert!(near(strokes[0], speed_colour(0.0)), "{:?}", strokes[0]);
        assert!(strokes.iter().any(|&c| near(c, speed_colour(1.0))));
        // One speed throughout: coloured by arrival time, as a fixed-speed path is.
        let constant = figure([4.0; 4]);
        assert!(constant.contains("coloured by arrival time") && constant.contains("arrival, h"));
        assert!(!constant.contains("vehicle, m/s"));
    }

    #[test]
    fn a_convergence_axis_fits_where_the_curves_settle() {
        // A first generation far worse than the rest: the axis tops out near where the
        // curve is a tenth of the way in, not at 90,000.
        let mut curve = vec![90_000.0];
        curve.extend((0..40).map(|k| 20_500.0 - 10.0 * k as f64));
        let svg = convergence_svg(
            "s",
            Progress::Iterations,
            &[by_iteration("GA-ASD", &curve)],
            Some(("graph baseline, refined", 20_000.0)),
        );
        let top = numbers(&svg).into_iter().fold(0.0, f64::max);
        assert!((20_400.0..21_000.0).contains(&top), "top tick {top}");
        // The baseline's legend swatch is dashed as its line is: two short segments.
        assert!(svg.contains("graph baseline, refined"));
    }

    #[test]
    fn maps_key_land_failures_the_baseline_and_the_arrow_scale() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let gyre = Scenario::load(&root.join("scenarios/double-gyre.toml")).unwrap();
        let ctx = crate::evaluation::context::Context::new(&gyre);
        let cps: Vec<f64> = (1..=gyre.path.control_points)
            .flat_map(|j| {
                let f = j as f64 / (gyre.path.control_points + 1) as f64;
                [
                    gyre.start[0] + f * (gyre.goal[0] - gyre.start[0]),
                    gyre.start[1] + f * (gyre.goal[1] - gyre.start[1]),
                ]
            })
            .collect();
        let trace = crate::evaluation::cpu::trace(&ctx, &cps);
        let failing = PlotPath {
            label: "straight".into(),
            trace: trace.clone(),
        };
        let reference = PlotPath {
            label: "graph baseline, refined".into(),
            trace,
        };
        let svg = plan_svg_with_reference(&gyre, &[failing], Some(&reference));
        // The straight line crosses the island: it fails there, marked and keyed.
        assert!(
            svg.contains("where straight fails (land)"),
            "no failure key"
        );
        assert!(svg.contains("land (no current there"), "no land key");
        assert!(svg.contains(">\nspeed, m/s\n<"), "no unit on the speed bar");
        // The arrow scale under the speed bar says the longest arrow's speed.
        let vmax = svg
            .split("current speed, 0 (purple) to ")
            .nth(1)
            .and_then(|t| t.split(' ').next())
            .unwrap()
            .to_string();
        assert!(svg.contains(&format!(">\n{vmax} m/s\n<")), "no arrow scale");
        assert!(svg.contains("graph baseline, refined"));
    }

    #[test]
    fn study_figures_name_the_scenario_and_draw_the_baseline() {
        let study = Study {
            scenario: "paper-fixed",
            baseline_s: Some(20_143.0),
            optimum_s: Some(20_100.0),
        };
        let groups = vec![
            ("GA-FS".to_string(), vec![30_000.0, 31_000.0]),
            ("QPSO-ASD".to_string(), vec![20_200.0, 20_300.0]),
        ];
        let svg = fitness_svg(&study, &groups);
        assert!(svg.contains("paper-fixed: best travel time per run"));
        assert!(svg.contains("optimizer and scheme"));
        assert!(svg.contains("graph baseline, refined (5:35:43)"));
        assert!(svg.contains("least time T*, level set (5:35:00)"));
        let curves = vec![("GA-FS".to_string(), vec![vec![30_000.0, 29_000.0]])];
        let svg = study_convergence_svg(&study, &curves);
        assert!(svg.contains("paper-fixed: best-so-far") && svg.contains("graph baseline"));
        // One colour per scheme, as on every figure: GA's is the scheme's own.
        assert_eq!(study_colour("GA-FS", 0), scheme_colour("GA-FS", 0));
        assert_ne!(study_colour("QPSO-FS", 0), study_colour("GA-ASD", 0));
    }

    #[test]
    fn schemes_take_the_papers_colours() {
        assert_eq!(scheme_colour("GA-FS", 3), RGBColor(20, 70, 200));
        assert_eq!(scheme_colour("QPSO-CC (5:01:02)", 3), RGBColor(0, 0, 0));
        assert_eq!(scheme_colour("QPSO-ASD", 3), RGBColor(200, 30, 30));
        assert_eq!(scheme_colour("GRAPH (refined)", 3), PATH_COLOURS[3]);
        assert_ne!(OBSTACLE, scheme_colour("QPSO-ASD", 0));
    }

    #[test]
    fn a_projected_grid_is_drawn_on_its_own_axes_with_north_marked() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let load = |p: &str| Scenario::load(&root.join(p)).unwrap();
        // NorKyst-like polar stereographic: +Y is about 65 degrees from north there.
        let norkyst = load("tests/data/grids/norkyst.toml");
        let a = Axes::of(&norkyst);
        assert_eq!(a.names, ["grid X (km)", "grid Y (km)"]);
        let centre = [norkyst.domain.width / 2.0, norkyst.domain.height / 2.0];
        let want = norkyst.georef.as_ref().unwrap().north_deg(centre).unwrap();
        assert_eq!(a.north_deg, Some(want));
        assert!((60.0..70.0).contains(&want.abs()), "{want}");
        let svg = plan_svg(&norkyst, &[]);
        assert!(svg.contains("grid X (km)") && svg.contains(">\nN\n<"));
        // Projected without a mapping: X/Y, north unknown; §15's frame: east/north.
        let plain = Axes::of(&load("tests/data/grids/projected-offset.toml"));
        assert_eq!((plain.names[0], plain.north_deg), ("grid X (km)", None));
        let gyre = load("scenarios/double-gyre.toml");
        assert_eq!(Axes::of(&gyre).names, ["east (km)", "north (km)"]);
        assert!(!plan_svg(&gyre, &[]).contains(">\nN\n<"));
    }

    #[test]
    fn the_plot_area_has_the_domains_aspect() {
        let d = |w, h| crate::model::scenario::Domain {
            width: w,
            height: h,
            cell_size_m: 1000.0,
        };
        let (w, h) = plan_size(&d(100.0, 100.0));
        assert_eq!(
            w - BAR_STRIP - 74,
            h - 100,
            "square domain, square plot area"
        );
        let (w, h) = plan_size(&d(200.0, 100.0));
        assert_eq!((w - BAR_STRIP - 74) / 2, h - 100);
        // A land-and-still-water figure draws and names the still water.
        let s = crate::testkit::open_scenario(4);
        let svg = plan_svg(&s, &[]);
        assert!(
            svg.contains("still water")
                && svg.contains(&format!("height=\"{}\"", 926 + legend_strip(3)))
        );
    }

    #[test]
    fn convergence_figures_have_a_title_a_baseline_and_say_when_empty() {
        let inf = f64::INFINITY;
        let svg = convergence_svg(
            "s: GA-FS",
            Progress::Iterations,
            &[by_iteration("GA-FS", &[inf, inf, inf])],
            None,
        );
        assert!(svg.contains("no feasible candidate") && svg.contains("s: GA-FS"));
        let svg = convergence_svg(
            "s: QPSO",
            Progress::Evaluations,
            &[by_iteration("QPSO-ASD", &[120.0, 110.0, 100.5])],
            Some(("the level set's T*", 100.0)),
        );
        assert!(svg.contains("level set") && svg.contains("T* (0:01:40)"));
        // The axis and the reference say what they are, not the graph baseline's name.
        assert!(svg.contains("evaluations") && svg.contains("s: QPSO"));
        assert!(!svg.contains("graph baseline"));
    }

    #[test]
    fn moving_obstacle_snapshots_say_when() {
        let mut s = crate::testkit::open_scenario(4);
        s.obstacles.push(crate::model::scenario::Obstacle {
            center: [50.0, 20.0],
            sigma: 2.0,
            growth_mps: 0.0,
            velocity_mps: [1.0, 0.0],
            depth_m: None,
        });
        let ctx = crate::evaluation::context::Context::new(&s);
        let trace =
            crate::evaluation::cpu::trace(&ctx, &crate::testkit::straight_control_points(&s));
        // l / V = 98.6 km / 5 m/s = 5.48 h: the last snapshot is drawn at the arrival.
        let arrival_h = trace.evaluation.travel_time_s.unwrap() / 3600.0;
        assert!((arrival_h - 5.478).abs() < 1e-3, "{arrival_h}");
        let svg = plan_svg(
            &s,
            &[PlotPath {
                label: "p".into(),
                trace,
            }],
        );
        assert!(svg.contains(">\n0.0 h\n<"), "no snapshot label at 0 h");
        // The colour bars: speed only where there is a current; arrival for a lone path.
        assert!(svg.contains(">\narrival, h\n<") && !svg.contains(">\nspeed, m/s\n<"));
        assert!(
            svg.contains(&format!(">\n{arrival_h:.1} h\n<")),
            "last snapshot at the arrival, {arrival_h:.1} h"
        );
        // 1 m/s east for 5.5 h: the disc ends near x = 70 cells, inside; at 3 m/s it would
        // leave, and the figure grows to hold it (at most a quarter of the domain).
        assert_eq!(extent(&s, 19_700.0), [0.0, 100.0, 0.0, 100.0]);
        s.obstacles[0].velocity_mps = [3.0, 0.0];
        let e = extent(&s, 19_700.0);
        assert!(e[1] > 100.0 && e[1] <= 125.0 && e[0] == 0.0, "{e:?}");
    }

    #[test]
    fn every_svg_figure_gets_a_png_beside_it() {
        let s = crate::testkit::open_scenario(4);
        let files = with_pngs(vec![
            crate::output::Artifact::new("a.json", "{}"),
            crate::output::Artifact::new("plan.svg", plan_svg(&s, &[])),
        ]);
        let names: Vec<&str> = files.iter().map(|a| a.name.as_str()).collect();
        assert_eq!(names, ["a.json", "plan.svg", "plan.png"]);
        let png = &files[2].bytes;
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        // The IHDR chunk holds the figure's size: the SVG's, pixel for pixel.
        let w = u32::from_be_bytes([png[16], png[17], png[18], png[19]]);
        let h = u32::from_be_bytes([png[20], png[21], png[22], png[23]]);
        // (Still water and no path: no strip for colour bars.)
        let (mw, mh) = plan_size(&s.domain);
        assert_eq!((w, h), (mw - BAR_STRIP, mh + legend_strip(3)));
    }

    #[test]
    fn the_legend_sits_below_the_field() {
        let s = crate::testkit::open_scenario(4);
        let ctx = crate::evaluation::context::Context::new(&s);
        let trace =
            crate::evaluation::cpu::trace(&ctx, &crate::testkit::straight_control_points(&s));
        let path = PlotPath {
            label: "GA-ASD".into(),
            trace,
        };
        let svg = plan_svg(&s, &[path.clone(), path]);
        // The plot area ends above the x axis's labels and the margin.
        let field_bottom = (plan_size(&s.domain).1 - MAP_MARGIN - MAP_X_LABELS) as f64;
        let y_of = |label: &str| {
            let at = svg.find(&format!(">\n{label}\n<")).expect(label);
            let tag = &svg[svg[..at].rfind("<text").unwrap()..at];
            let y = tag.split("y=\"").nth(1).unwrap().split('"').next().unwrap();
            y.parse::<f64>().unwrap()
        };
        for label in ["still water", "GA-ASD", "start S", "goal D"] {
            let y = y_of(label);
            assert!(
                y > field_bottom,
                "{label} at y = {y}, field ends at {field_bottom}"
            );
        }
        // And the strip holds every row: the last one ends inside the figure.
        let height = plan_size(&s.domain).1 + legend_strip(5);
        assert!(svg.contains(&format!("height=\"{height}\"")));
        assert!(y_of("goal D") < height as f64);
    }

    #[test]
    fn a_caption_fits_its_figure_smaller_or_cut() {
        let (t, (_, size)) = fitted("paper-fixed".into(), 900);
        assert_eq!((t.as_str(), size), ("paper-fixed", 18.0));
        // Too long at 18 px: smaller, whole.
        let long = "x".repeat(120);
        let (t, (_, size)) = fitted(long.clone(), 900);
        assert!((10.0..18.0).contains(&size) && t == long, "{size}");
        assert!(0.55 * size * t.chars().count() as f64 <= 0.94 * 900.0);
        // Too long even at 10 px: cut, and it fits.
        let (t, (_, size)) = fitted("y".repeat(400), 900);
        assert!(size == 10.0 && t.ends_with('…'));
        assert!(0.55 * size * t.chars().count() as f64 <= 0.94 * 900.0);
    }

    /// A straight line from S to D at `depth_m`, timed at 1 cell/s.
    fn line_at(s: &Scenario, depth_m: f64, label: &str) -> PlotPath {
        let n = 141;
        let points: Vec<[f64; 2]> = (0..n)
            .map(|k| {
                let f = k as f64 / (n - 1) as f64;
                std::array::from_fn(|a| s.start[a] + f * (s.goal[a] - s.start[a]))
            })
            .collect();
        let length = (s.goal[0] - s.start[0]).hypot(s.goal[1] - s.start[1]);
        PlotPath {
            label: label.into(),
            trace: PathTrace {
                points,
                depths_m: Some(vec![depth_m; n]),
                times_s: Some((0..n).map(|k| k as f64 * length / (n - 1) as f64).collect()),
                speeds_mps: None,
                evaluation: crate::Evaluation {
                    cost_s: length,
                    travel_time_s: Some(length),
                    failure: None,
                    energy_wh: None,
                },
            },
        }
    }

    #[test]
    fn a_3d_map_marks_the_discs_a_path_passes_over_or_under_and_the_floor_is_not_their_colour() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let s = Scenario::load(&root.join("scenarios/deep-route.toml")).unwrap();
        // deep-route's obstacles hold at 0-150 m (on the line at 45, 45) and 380-500 m (at
        // 62, 62): a line at 200 m passes under the first and over the second.
        let path = line_at(&s, 200.0, "at 200 m");
        let labels = depth_crossings(&s, std::slice::from_ref(&path));
        assert_eq!(
            labels,
            vec![
                Some("0-150 m; the path under it at 200-200 m".to_string()),
                Some("380-500 m; the path over it at 200-200 m".to_string())
            ]
        );
        let svg = plan_svg(&s, &[path]);
        assert!(svg.contains("the path under it at 200-200 m"), "not drawn");
        assert!(svg.contains("dashed: an obstacle a path passes over or under"));
        // In 2-D every disc holds at every depth: nothing to mark.
        let mut flat = s.clone();
        flat.depth = None;
        assert!(
            depth_crossings(&flat, &[line_at(&s, 200.0, "x")])
                .iter()
                .all(Option::is_none)
        );
        // The depth section's floor is slate, not the sand of land that was nearly the
        // obstacles' depth ranges' colour.
        let trace = line_at(&s, 200.0, "x").trace;
        let section = depth_section_svg(&s, &trace, "x");
        let hex = |c: RGBColor| format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2);
        assert!(
            section.to_uppercase().contains(&hex(SEA_FLOOR)),
            "no slate floor"
        );
        assert!(!section.to_uppercase().contains(&hex(LAND)));
    }

    #[test]
    fn several_references_each_get_their_own_colour_and_a_dot_where_they_begin() {
        let s = crate::testkit::open_scenario(4);
        let plans: Vec<PlotPath> = (0..3).map(|k| line_at(&s, 0.0, &format!("p{k}"))).collect();
        let refs: Vec<&PlotPath> = plans.iter().collect();
        let svg = plan_svg_with_references(&s, &[], &refs, Some("the plans"));
        let hex = |c: RGBColor| format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2);
        let up = svg.to_uppercase();
        for f in [0.0, 0.5, 1.0] {
            assert!(
                up.contains(&hex(order_colour(f))),
                "plan at {f} not in its colour"
            );
        }
        assert!(
            !up.contains(&hex(BASELINE)),
            "a mission's plans are not grey"
        );
        // One reference stays the grey baseline.
        let one = plan_svg_with_references(&s, &[], &refs[..1], None);
        assert!(one.to_uppercase().contains(&hex(BASELINE)));
    }

    #[test]
    fn a_figure_drawn_in_part_says_why() {
        let drawn: Drawn = Err("the x range is empty".into());
        let svg = whole("plan", "<svg></svg>".into(), drawn);
        assert_eq!(
            incomplete(svg.as_bytes()).as_deref(),
            Some("the plan figure: the x range is empty")
        );
        assert_eq!(
            incomplete(whole("plan", "<svg/>".into(), Ok(())).as_bytes()),
            None
        );
    }
}
