//! Figures of a run, as in the paper's Figs. 1–3: the workspace, the obstacles
//! (grey), the labelled regions (one translucent colour each, with their
//! names), and per robot the planned trajectory (its samples, as dots) and the
//! executed trajectory (a line), with the start marked.
//!
//! [`render_log`] draws a recorded run from its MCAP log ([`Log`]);
//! [`render_run`] draws a run still in memory (what `smcplan run --svg` uses);
//! [`draw`] returns the figure's bytes without writing anything. The output
//! format is SVG or PNG ([`Format::from_path`] picks it from the file name's
//! extension); [`RenderOptions::per_robot`] draws one small multiple per robot,
//! as the paper's Fig. 3 does.
//!
//! Drawing is done with `plotters`: its SVG backend for `.svg`, its bitmap
//! backend into memory and the `png` crate for `.png`. Files are written to a
//! temporary file beside the target and renamed into place, so a reader sees
//! no figure or a whole one, and a failed render writes nothing.
//!
//! Colours are fixed per index ([`robot_colour`], [`region_colour`]) so that a
//! robot or a region looks the same in every figure of a world.

use crate::log::{Log, LogError, Run};
use crate::plan::Plan;
use crate::sim::Execution;
use crate::verdict::Verdict;
use crate::world::World;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The figure's text font: DejaVu Sans, embedded in the binary (licence in
/// `assets/fonts/LICENSE-DejaVu.txt`).
///
/// Why embedded: plotters measures text with a font backend, and the bitmap
/// backend needs one to draw glyphs at all. Its `ttf` backend looks fonts up
/// through font-kit (fontconfig and freetype), which a fresh machine or a CI
/// container need not have; the `ab_glyph` backend with a font compiled in
/// needs nothing from the system and builds from pure Rust. The SVG output
/// names the family `sans-serif` in its `<text>` elements, so viewers use
/// their own sans-serif font there.
const FONT: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");
/// The family name the font is registered under (plotters' `FontFamily::SansSerif`).
pub(crate) const FAMILY: &str = "sans-serif";

/// Smallest and largest accepted figure width or height in pixels.
pub const SIZE_RANGE: std::ops::RangeInclusive<u32> = 100..=10_000;
/// Default width of a single-panel figure, in pixels.
pub const DEFAULT_WIDTH: u32 = 800;
/// Default width of each panel of a `per_robot` figure, in pixels.
pub const DEFAULT_PANEL_WIDTH: u32 = 380;
/// The narrowest default width, so that the header's title and legend fit.
const MIN_DEFAULT_WIDTH: u32 = 640;
/// At most this many points of each robot's executed trace are drawn (evenly
/// spaced frames, the last always included): a 100 Hz trace has thousands of
/// frames, more than a figure's pixels can show.
pub const MAX_TRACE_POINTS: usize = 2000;

/// Radius in pixels of a planned sample's dot.
const PLANNED_DOT: u32 = 3;
/// Height of the header (title, mission, legend) in pixels.
const HEADER: u32 = 78;
/// Height of a panel's caption (the robot's name) in `per_robot` figures.
const PANEL_CAPTION: u32 = 22;
/// Margin around each chart, in pixels.
const MARGIN: u32 = 8;
/// Space for the x axis' tick labels and description.
const X_LABELS: u32 = 38;
/// Space for the y axis' tick labels and description.
const Y_LABELS: u32 = 46;

/// The file formats a figure can be written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// Scalable vector graphics (text stays text; region names can be searched).
    Svg,
    /// A PNG bitmap (RGB, 8 bits per channel).
    Png,
}

impl Format {
    /// The format named by `path`'s extension (`.svg` or `.png`, any case).
    pub fn from_path(path: &Path) -> Result<Format, RenderError> {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase());
        match ext.as_deref() {
            Some("svg") => Ok(Format::Svg),
            Some("png") => Ok(Format::Png),
            _ => Err(RenderError::UnknownFormat {
                path: path.to_path_buf(),
            }),
        }
    }
}

/// What to draw and how large.
#[derive(Debug, Clone, Default)]
pub struct RenderOptions {
    /// One panel per robot, each with only that robot's trajectories (the
    /// paper's Fig. 3), instead of every robot in one panel.
    pub per_robot: bool,
    /// Figure width in pixels; default [`DEFAULT_WIDTH`], or
    /// [`DEFAULT_PANEL_WIDTH`] per panel column for `per_robot`.
    pub width: Option<u32>,
    /// Figure height in pixels; default: what gives the workspace equal
    /// scales on both axes at the chosen width. With both given, the axes are
    /// widened so that a metre is as long on x as on y.
    pub height: Option<u32>,
    /// Also outline the convex cells that the planner used.
    pub cells: bool,
    /// The title; default: the world's name, and the verdict when known.
    pub title: Option<String>,
}

/// A figure that was drawn.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Figure {
    /// Where it was written (empty for [`draw`]).
    pub output: PathBuf,
    /// Its format.
    pub format: Format,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// The number of robots drawn.
    pub robots: usize,
    /// The number of panels (1, or one per robot).
    pub panels: usize,
    /// The world's name.
    pub world: String,
}

/// Why a figure could not be drawn or written.
#[derive(Debug, Clone, thiserror::Error)]
pub enum RenderError {
    /// The output's extension names no supported format.
    #[error("{}: cannot tell the figure format from the file name; end it in `.svg` or `.png`", path.display())]
    UnknownFormat {
        /// The output path given.
        path: PathBuf,
    },
    /// A width or height outside [`SIZE_RANGE`].
    #[error("{what} {value} px: give a size from {} to {} pixels", SIZE_RANGE.start(), SIZE_RANGE.end())]
    BadSize {
        /// `width` or `height`.
        what: &'static str,
        /// The value given.
        value: u32,
    },
    /// The log could not be read, or is not a complete run log.
    #[error(transparent)]
    Log(#[from] LogError),
    /// The run does not fit its world (robot count or names differ).
    #[error("the run does not fit its world: {0}")]
    Mismatch(String),
    /// The plotting library failed (a bug, or a font that does not load).
    #[error("cannot draw the figure: {0}")]
    Draw(String),
    /// The figure could not be written.
    #[error("{}: cannot write the figure ({message}); check that the folder exists and is writable", path.display())]
    Write {
        /// The output path.
        path: PathBuf,
        /// The system's message.
        message: String,
    },
}

pub use crate::palette::{region_colour, robot_colour};

fn rgb(c: [u8; 3]) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

/// Fill of the obstacles.
const OBSTACLE: RGBColor = RGBColor(0x80, 0x80, 0x80);
/// Outline of the obstacles.
const OBSTACLE_EDGE: RGBColor = RGBColor(0x50, 0x50, 0x50);
/// Outline of the cells (`RenderOptions::cells`).
const CELL_EDGE: RGBColor = RGBColor(0xc8, 0xc8, 0xc8);
/// Secondary text (the mission, the legend's notes).
const NOTE: RGBColor = RGBColor(0x40, 0x40, 0x40);

/// What one figure shows: a world, a plan and its execution.
struct Scene<'a> {
    world: &'a World,
    plan: &'a Plan,
    /// Per robot (world order), the executed positions to draw.
    executed: Vec<Vec<(f64, f64)>>,
    verdict: Option<&'a Verdict>,
}

impl<'a> Scene<'a> {
    fn new(
        world: &'a World,
        plan: &'a Plan,
        execution: &Execution,
        verdict: Option<&'a Verdict>,
    ) -> Result<Scene<'a>, RenderError> {
        let n = world.robots.len();
        if plan.robots.len() != n || execution.robots.len() != n {
            return Err(RenderError::Mismatch(format!(
                "the world has {n} robots, the plan {}, the execution {}",
                plan.robots.len(),
                execution.robots.len()
            )));
        }
        for (i, robot) in world.robots.iter().enumerate() {
            if plan.robots[i].name != robot.name || execution.robots[i].name != robot.name {
                return Err(RenderError::Mismatch(format!(
                    "robot {i} is `{}` in the world, `{}` in the plan and `{}` in the execution",
                    robot.name, plan.robots[i].name, execution.robots[i].name
                )));
            }
        }
        let executed = execution
            .robots
            .iter()
            .map(|trace| {
                let frames = &trace.frames;
                let stride = frames.len().div_ceil(MAX_TRACE_POINTS).max(1);
                let mut points: Vec<(f64, f64)> = frames
                    .iter()
                    .step_by(stride)
                    .filter(|f| f.state.len() >= 2)
                    .map(|f| (f.state[0], f.state[1]))
                    .collect();
                if let Some(last) = frames.last().filter(|f| f.state.len() >= 2) {
                    if (frames.len() - 1) % stride != 0 {
                        points.push((last.state[0], last.state[1]));
                    }
                }
                points
            })
            .collect();
        Ok(Scene {
            world,
            plan,
            executed,
            verdict,
        })
    }

    fn title(&self, options: &RenderOptions) -> String {
        if let Some(t) = &options.title {
            return t.clone();
        }
        match self.verdict {
            Some(v) if v.satisfied() => format!(
                "{}: the executed run satisfies the mission (ρ = {:+.3} m)",
                self.world.name, v.robustness.value
            ),
            Some(v) => format!(
                "{}: the executed run violates the mission ({} findings; ρ = {:+.3} m)",
                self.world.name,
                v.violations.len(),
                v.robustness.value
            ),
            None => self.world.name.clone(),
        }
    }
}

/// The pixel layout of a figure: size, panel grid and each chart's axis ranges.
#[derive(Debug, Clone, Copy)]
struct Layout {
    width: u32,
    height: u32,
    rows: u32,
    cols: u32,
    caption: u32,
    x: (f64, f64),
    y: (f64, f64),
}

impl Layout {
    fn new(world: &World, options: &RenderOptions) -> Result<Layout, RenderError> {
        let panels = if options.per_robot {
            world.robots.len().max(1) as u32
        } else {
            1
        };
        let cols = if panels <= 4 {
            panels
        } else {
            (panels as f64).sqrt().ceil() as u32
        };
        let rows = panels.div_ceil(cols);
        let caption = if options.per_robot { PANEL_CAPTION } else { 0 };
        let [x0, x1, y0, y1] = world.workspace;
        // A little room around the workspace so that its outline and robots on
        // the boundary are drawn whole.
        let pad = 0.02 * (x1 - x0).max(y1 - y0);
        let (wx, wy) = (x1 - x0 + 2.0 * pad, y1 - y0 + 2.0 * pad);
        let chrome_w = 2 * MARGIN + Y_LABELS;
        let chrome_h = 2 * MARGIN + X_LABELS + caption;
        for (what, v) in [("width", options.width), ("height", options.height)] {
            if let Some(value) = v {
                if !SIZE_RANGE.contains(&value) {
                    return Err(RenderError::BadSize { what, value });
                }
            }
        }
        let width = options.width.unwrap_or(if options.per_robot {
            // Not narrower than the header needs.
            (DEFAULT_PANEL_WIDTH * cols).max(MIN_DEFAULT_WIDTH)
        } else {
            DEFAULT_WIDTH
        });
        let plot_w = (width / cols).saturating_sub(chrome_w).max(1) as f64;
        let height = match options.height {
            Some(h) => h,
            None => {
                let plot_h = (plot_w * wy / wx).round() as u32;
                (HEADER + rows * (plot_h + chrome_h)).clamp(*SIZE_RANGE.start(), *SIZE_RANGE.end())
            }
        };
        let plot_h = ((height.saturating_sub(HEADER)) / rows)
            .saturating_sub(chrome_h)
            .max(1) as f64;
        // Equal scales: widen whichever range has metres to spare.
        let scale = (plot_w / wx).min(plot_h / wy);
        let (sx, sy) = (plot_w / scale, plot_h / scale);
        let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
        Ok(Layout {
            width,
            height,
            rows,
            cols,
            caption,
            x: (cx - sx / 2.0, cx + sx / 2.0),
            y: (cy - sy / 2.0, cy + sy / 2.0),
        })
    }
}

/// Registers [`FONT`] with plotters once per process.
pub(crate) fn register_font() -> Result<(), RenderError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok()
            && plotters::style::register_font(FAMILY, FontStyle::Bold, FONT).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(RenderError::Draw(
            "the embedded font does not load".to_string(),
        ))
    }
}

/// Draws the figure of a run into memory: the SVG text or the PNG bytes,
/// and what was drawn ([`Figure::output`] is empty).
pub fn draw(
    world: &World,
    plan: &Plan,
    execution: &Execution,
    verdict: Option<&Verdict>,
    options: &RenderOptions,
    format: Format,
) -> Result<(Vec<u8>, Figure), RenderError> {
    let scene = Scene::new(world, plan, execution, verdict)?;
    let layout = Layout::new(world, options)?;
    register_font()?;
    let draw_error = |e: String| RenderError::Draw(e);
    let bytes = match format {
        Format::Svg => {
            let mut svg = String::new();
            {
                let root = SVGBackend::with_string(&mut svg, (layout.width, layout.height))
                    .into_drawing_area();
                paint(&root, &scene, &layout, options).map_err(|e| draw_error(e.to_string()))?;
                root.present().map_err(|e| draw_error(e.to_string()))?;
            }
            svg.into_bytes()
        }
        Format::Png => {
            let (w, h) = (layout.width, layout.height);
            let mut pixels = vec![0u8; w as usize * h as usize * 3];
            {
                let root = BitMapBackend::with_buffer(&mut pixels, (w, h)).into_drawing_area();
                paint(&root, &scene, &layout, options).map_err(|e| draw_error(e.to_string()))?;
                root.present().map_err(|e| draw_error(e.to_string()))?;
            }
            encode_png(&pixels, w, h).map_err(|e| draw_error(format!("PNG encoding: {e}")))?
        }
    };
    let figure = Figure {
        output: PathBuf::new(),
        format,
        width: layout.width,
        height: layout.height,
        robots: world.robots.len(),
        panels: if options.per_robot {
            world.robots.len()
        } else {
            1
        },
        world: world.name.clone(),
    };
    Ok((bytes, figure))
}

/// Draws a run still in memory and writes it to `out` (format from the
/// extension), atomically. This is what `smcplan run --svg` does after writing
/// the log, without reading the log back.
pub fn render_run(run: &Run, options: &RenderOptions, out: &Path) -> Result<Figure, RenderError> {
    let format = Format::from_path(out)?;
    let (bytes, mut figure) = draw(
        run.world,
        run.plan,
        run.execution,
        Some(run.verdict),
        options,
        format,
    )?;
    write_atomically(out, &bytes)?;
    figure.output = out.to_path_buf();
    Ok(figure)
}

/// Draws a recorded run from its log — the embedded world and plan, the
/// recorded states and verdict — and writes it to `out` (format from the
/// extension), atomically. Nothing is written when the log is incomplete or
/// the extension is unknown (checked before anything else).
pub fn render_log(log: &Log, options: &RenderOptions, out: &Path) -> Result<Figure, RenderError> {
    let format = Format::from_path(out)?;
    let world = log.world()?;
    let execution = log.execution(&world)?;
    let (bytes, mut figure) = draw(
        &world,
        &log.plan,
        &execution,
        log.recorded_verdict.as_ref(),
        options,
        format,
    )?;
    write_atomically(out, &bytes)?;
    figure.output = out.to_path_buf();
    Ok(figure)
}

/// Writes the figure atomically ([`crate::output`]).
fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), RenderError> {
    crate::output::write_atomically(path, bytes).map_err(|e| RenderError::Write {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

pub(crate) fn encode_png(
    pixels: &[u8],
    width: u32,
    height: u32,
) -> Result<Vec<u8>, png::EncodingError> {
    let mut out = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut out, width, height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header()?;
        writer.write_image_data(pixels)?;
        writer.finish()?;
    }
    Ok(out)
}

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// Draws the whole figure: header, then one panel per robot or one for all.
fn paint<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    scene: &Scene,
    layout: &Layout,
    options: &RenderOptions,
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let (header, body) = root.split_vertically(HEADER);
    paint_header(&header, scene, layout, options)?;
    let panels = body.split_evenly((layout.rows as usize, layout.cols as usize));
    if options.per_robot {
        for (i, panel) in panels.iter().enumerate().take(scene.world.robots.len()) {
            paint_panel(panel, scene, layout, options, &[i])?;
        }
    } else {
        let all: Vec<usize> = (0..scene.world.robots.len()).collect();
        paint_panel(&panels[0], scene, layout, options, &all)?;
    }
    Ok(())
}

/// Title, mission and legend.
fn paint_header<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    scene: &Scene,
    layout: &Layout,
    options: &RenderOptions,
) -> DrawResult<DB> {
    let x = MARGIN as i32 + 4;
    let title = (FAMILY, 20)
        .into_font()
        .style(FontStyle::Bold)
        .color(&BLACK);
    area.draw(&Text::new(scene.title(options), (x, 6), title))?;
    // About 7 px per character at this size; cut long missions to fit.
    let max_chars = ((layout.width as usize).saturating_sub(2 * x as usize) / 7).max(10);
    let mut mission = format!("ψ = {}", scene.world.formula_text.trim());
    if mission.chars().count() > max_chars {
        mission = mission.chars().take(max_chars - 1).collect::<String>() + "…";
    }
    area.draw(&Text::new(
        mission,
        (x, 32),
        (FAMILY, 14).into_font().color(&NOTE),
    ))?;
    // Legend: a swatch per robot, then what the marks mean.
    let y = 60;
    let text = (FAMILY, 13)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    let mut cx = x;
    for (i, robot) in scene.world.robots.iter().enumerate() {
        let colour = rgb(robot_colour(i));
        area.draw(&Rectangle::new(
            [(cx, y - 5), (cx + 14, y + 5)],
            colour.filled(),
        ))?;
        area.draw(&Text::new(robot.name.clone(), (cx + 18, y), text.clone()))?;
        let (w, _) = area
            .estimate_text_size(&robot.name, &text)
            .unwrap_or((8 * robot.name.len() as u32, 13));
        cx += 18 + w as i32 + 14;
    }
    let note = text.color(&NOTE);
    cx += 6;
    area.draw(&PathElement::new(
        vec![(cx, y), (cx + 20, y)],
        NOTE.stroke_width(2),
    ))?;
    area.draw(&Text::new("executed", (cx + 24, y), note.clone()))?;
    cx += 24 + 62;
    area.draw(&Circle::new((cx + 4, y), PLANNED_DOT, NOTE.stroke_width(1)))?;
    area.draw(&Text::new("planned sample", (cx + 12, y), note.clone()))?;
    cx += 12 + 104;
    area.draw(&Circle::new((cx + 4, y), PLANNED_DOT, NOTE.filled()))?;
    area.draw(&Text::new("sample in the loop", (cx + 12, y), note.clone()))?;
    cx += 12 + 126;
    area.draw(&Circle::new((cx + 5, y), 5, BLACK.filled()))?;
    area.draw(&Text::new("start", (cx + 14, y), note))?;
    Ok(())
}

/// The world on a chart: regions (translucent, under the obstacles), the
/// cells when asked for, obstacles and the workspace boundary.
fn draw_world<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    world: &World,
    options: &RenderOptions,
) -> DrawResult<DB> {
    let points = |p: &crate::world::Polygon| -> Vec<(f64, f64)> {
        p.vertices.iter().map(|v| (v[0], v[1])).collect()
    };
    let closed = |p: &crate::world::Polygon| -> Vec<(f64, f64)> {
        let mut v = points(p);
        if let Some(&first) = v.first() {
            v.push(first);
        }
        v
    };
    // Regions first (obstacles may cover parts of them), translucent.
    for (k, region) in world.regions.iter().enumerate() {
        let colour = rgb(region_colour(k));
        chart.draw_series(std::iter::once(Polygon::new(
            points(&region.polygon),
            colour.mix(0.35).filled(),
        )))?;
        chart.draw_series(std::iter::once(PathElement::new(
            closed(&region.polygon),
            colour.stroke_width(1),
        )))?;
    }
    if options.cells {
        for cell in &world.cells {
            chart.draw_series(std::iter::once(PathElement::new(
                closed(&cell.polygon),
                CELL_EDGE.stroke_width(1),
            )))?;
        }
    }
    for obstacle in &world.obstacles {
        chart.draw_series(std::iter::once(Polygon::new(
            points(&obstacle.polygon),
            OBSTACLE.filled(),
        )))?;
        chart.draw_series(std::iter::once(PathElement::new(
            closed(&obstacle.polygon),
            OBSTACLE_EDGE.stroke_width(1),
        )))?;
    }
    let [x0, x1, y0, y1] = world.workspace;
    chart.draw_series(std::iter::once(PathElement::new(
        vec![(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)],
        BLACK.stroke_width(2),
    )))?;
    Ok(())
}

/// One chart: the world, and the trajectories of `robots`.
fn paint_panel<DB: DrawingBackend>(
    panel: &DrawingArea<DB, Shift>,
    scene: &Scene,
    layout: &Layout,
    options: &RenderOptions,
    robots: &[usize],
) -> DrawResult<DB> {
    let world = scene.world;
    let area = if layout.caption > 0 {
        let (caption, rest) = panel.split_vertically(layout.caption);
        let names: Vec<&str> = robots
            .iter()
            .map(|&i| world.robots[i].name.as_str())
            .collect();
        let (w, _) = caption.dim_in_pixel();
        let colour = robots.first().map_or(BLACK, |&i| rgb(robot_colour(i)));
        caption.draw(&Text::new(
            format!("robot {}", names.join(", ")),
            (w as i32 / 2, layout.caption as i32 / 2 + 2),
            (FAMILY, 15)
                .into_font()
                .style(FontStyle::Bold)
                .color(&colour)
                .pos(Pos::new(HPos::Center, VPos::Center)),
        ))?;
        rest
    } else {
        panel.clone()
    };
    let mut chart = ChartBuilder::on(&area)
        .margin(MARGIN)
        .x_label_area_size(X_LABELS)
        .y_label_area_size(Y_LABELS)
        .build_cartesian_2d(layout.x.0..layout.x.1, layout.y.0..layout.y.1)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .label_style((FAMILY, 12))
        .axis_desc_style((FAMILY, 13))
        .x_label_formatter(&|v| format!("{v}"))
        .y_label_formatter(&|v| format!("{v}"))
        .draw()?;

    draw_world(&mut chart, world, options)?;
    // Executed: one line per robot; all lines before any planned dots, so
    // that no robot's line hides another's plan.
    for &i in robots {
        chart.draw_series(std::iter::once(PathElement::new(
            scene.executed[i].clone(),
            rgb(robot_colour(i)).stroke_width(2),
        )))?;
    }
    for &i in robots {
        let colour = rgb(robot_colour(i));
        // Planned samples: open dots (white inside, so they show on the
        // executed line), filled inside the loop (steps k..L).
        let rp = &scene.plan.robots[i];
        let loop_start = scene.plan.loop_start.unwrap_or(usize::MAX);
        chart.draw_series(rp.positions.iter().enumerate().map(|(t, p)| {
            let (fill, edge) = if t >= loop_start {
                (colour.filled(), colour.filled())
            } else {
                (WHITE.filled(), colour.stroke_width(1))
            };
            EmptyElement::at((p[0], p[1]))
                + Circle::new((0, 0), PLANNED_DOT, fill)
                + Circle::new((0, 0), PLANNED_DOT, edge)
        }))?;
    }
    for &i in robots {
        let Some(start) = scene.plan.robots[i].positions.first() else {
            continue;
        };
        chart.draw_series(std::iter::once(Circle::new(
            (start[0], start[1]),
            5,
            BLACK.filled(),
        )))?;
        if robots.len() > 1 {
            chart.draw_series(std::iter::once(
                EmptyElement::at((start[0], start[1]))
                    + Text::new(
                        world.robots[i].name.clone(),
                        (7, -7),
                        (FAMILY, 13)
                            .into_font()
                            .style(FontStyle::Bold)
                            .color(&rgb(robot_colour(i)))
                            .pos(Pos::new(HPos::Left, VPos::Bottom)),
                    ),
            ))?;
        }
    }
    // Region names last, on a light box, so that no trajectory hides them.
    let label = (FAMILY, 14)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Center, VPos::Center));
    for region in &world.regions {
        let c = region.polygon.centroid();
        let (w, h) = panel
            .estimate_text_size(&region.name, &label)
            .unwrap_or((8 * region.name.len() as u32, 14));
        let (w, h) = (w as i32 / 2 + 3, h as i32 / 2 + 2);
        chart.draw_series(std::iter::once(
            EmptyElement::at((c[0], c[1]))
                + Rectangle::new([(-w, -h), (w, h)], WHITE.mix(0.7).filled())
                + Text::new(region.name.clone(), (0, 0), label.clone()),
        ))?;
    }
    Ok(())
}
