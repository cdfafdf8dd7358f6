//! Reading a world file: the TOML schema (`Raw*`, unknown keys refused) and
//! the validation that turns it into a [`World`] or a [`WorldError`] naming
//! the file, the place and the fix. The format is documented in
//! `docs/world-format.md`.

use super::cells::decompose;
use super::dynamics::{integrator_chain, MAX_INTEGRATORS};
use super::geometry::{norm_inf, Polygon};
use super::{Area, LoopEnd, PlannerConfig, Proposition, Robot, World, WorldError};
use crate::ltl::{self, AreaRef, Atom, Formula, Vocabulary};
use nalgebra::{DMatrix, DVector};
use serde::Deserialize;
use std::collections::{BTreeMap, BTreeSet, HashSet};

/// Default half-extent of a robot's square footprint, in metres.
pub const DEFAULT_FOOTPRINT: f64 = 0.05;

/// Tolerance (m) for "inside the workspace" and point-in-area tests.
const TOL: f64 = 1e-9;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWorld {
    workspace: RawWorkspace,
    #[serde(default)]
    obstacle: Vec<RawArea>,
    #[serde(default)]
    region: Vec<RawArea>,
    #[serde(default)]
    robot: Vec<RawRobot>,
    mission: RawMission,
    #[serde(default)]
    planner: RawPlanner,
    /// What `smcplan test` expects of this world (checked there, not here:
    /// planning ignores it, so that the same file also plans and runs).
    #[serde(default)]
    #[allow(dead_code)]
    expect: Option<toml::Table>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWorkspace {
    bounds: [f64; 4],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawArea {
    name: String,
    #[serde(rename = "box")]
    rect: Option<[f64; 4]>,
    polygon: Option<Vec<[f64; 2]>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRobot {
    name: String,
    start: Option<[f64; 2]>,
    start_state: Option<Vec<f64>>,
    dynamics: RawDynamics,
    u_max: f64,
    x_max: f64,
    footprint: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDynamics {
    integrators: Option<i64>,
    #[serde(rename = "A")]
    a: Option<Vec<Vec<f64>>>,
    #[serde(rename = "B")]
    b: Option<Vec<Vec<f64>>>,
    position: Option<[i64; 2]>,
    dt: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMission {
    epsilon: f64,
    formula: String,
    #[serde(default)]
    propositions: BTreeMap<String, String>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawPlanner {
    max_horizon: Option<i64>,
    timeout_s: Option<f64>,
    margin: Option<f64>,
    dwell: Option<i64>,
    #[serde(rename = "loop")]
    loop_end: Option<String>,
}

/// Builds errors for one file.
struct Ctx<'a> {
    file: &'a str,
}

impl Ctx<'_> {
    fn err(&self, place: impl Into<String>, message: impl Into<String>) -> WorldError {
        WorldError {
            file: self.file.to_string(),
            place: place.into(),
            message: message.into(),
        }
    }

    /// `value` must be a positive finite number.
    fn positive(&self, value: f64, place: &str, what: &str) -> Result<f64, WorldError> {
        if value.is_finite() && value > 0.0 {
            Ok(value)
        } else {
            Err(self.err(
                place,
                format!("{what} must be a positive finite number, not {value}; give a value > 0"),
            ))
        }
    }

    fn finite(&self, values: &[f64], place: &str) -> Result<(), WorldError> {
        match values.iter().find(|v| !v.is_finite()) {
            Some(v) => Err(self.err(
                place,
                format!("{v} is not a finite number; use finite numbers only"),
            )),
            None => Ok(()),
        }
    }
}

/// 1-based line and column (in characters) of a byte offset.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = text.get(..offset).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = before[line_start..].chars().count() + 1;
    (line, column)
}

/// Turns a TOML syntax, type or unknown-key error into a [`WorldError`].
fn toml_error(ctx: &Ctx, text: &str, e: &toml::de::Error) -> WorldError {
    let place = match e.span() {
        Some(span) => {
            let (l, c) = line_col(text, span.start);
            format!("line {l}, column {c}")
        }
        None => "line 1, column 1".to_string(),
    };
    let message = e.message().trim().to_string();
    let hint = if message.starts_with("unknown field") {
        "; remove the key or fix its spelling (the format is in docs/world-format.md)"
    } else if message.starts_with("missing field") {
        "; add it (the format is in docs/world-format.md)"
    } else if message.starts_with("invalid type") || message.starts_with("invalid length") {
        "; write the value in the form given in docs/world-format.md"
    } else {
        "; fix the TOML syntax here"
    };
    ctx.err(place, format!("{message}{hint}"))
}

/// Whether `name` can be written in a formula: identifier syntax
/// (`[A-Za-z_][A-Za-z0-9_.-]*`, no `->`) and not a keyword. Mirrors the
/// mission lexer.
fn is_identifier(name: &str) -> bool {
    const KEYWORDS: [&str; 10] = [
        "true", "false", "X", "F", "G", "U", "R", "in", "count", "all",
    ];
    let mut chars = name.chars();
    let starts_ok = chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_');
    starts_ok
        && chars.all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '.' | '-'))
        && !name.contains("->")
        && !KEYWORDS.contains(&name)
}

/// The identifiers appearing in a formula text (a superset of the names it uses).
fn identifiers(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let chars: Vec<char> = text.chars().collect();
    let mut k = 0;
    while k < chars.len() {
        let c = chars[k];
        if c.is_ascii_alphabetic() || c == '_' {
            let start = k;
            while k < chars.len()
                && (chars[k].is_ascii_alphanumeric()
                    || chars[k] == '_'
                    || chars[k] == '.'
                    || (chars[k] == '-' && chars.get(k + 1) != Some(&'>')))
            {
                k += 1;
            }
            out.insert(chars[start..k].iter().collect());
        } else {
            k += 1;
        }
    }
    out
}

fn fmt_point(p: [f64; 2]) -> String {
    format!("({}, {})", p[0], p[1])
}

/// Parses and validates a world file's text.
pub(crate) fn load(text: &str, file: &str, name: &str) -> Result<World, WorldError> {
    let ctx = Ctx { file };
    let raw: RawWorld = toml::from_str(text).map_err(|e| toml_error(&ctx, text, &e))?;

    // Workspace.
    let ws = raw.workspace.bounds;
    ctx.finite(&ws, "workspace.bounds")?;
    if ws[0] >= ws[1] || ws[2] >= ws[3] {
        return Err(ctx.err(
            "workspace.bounds",
            format!(
                "bounds [{}, {}, {}, {}] are empty: write [xmin, xmax, ymin, ymax] with xmin < xmax and ymin < ymax",
                ws[0], ws[1], ws[2], ws[3]
            ),
        ));
    }

    // Obstacles and regions.
    let obstacles = areas(&ctx, &raw.obstacle, "obstacle", ws)?;
    let regions = areas(&ctx, &raw.region, "region", ws)?;

    // Robots (dynamics and start state; positions are checked against the
    // geometry once the cells exist).
    if raw.robot.is_empty() {
        return Err(ctx.err(
            "robot",
            "the world has no robot; add at least one [[robot]] table",
        ));
    }
    let mut robots = Vec::with_capacity(raw.robot.len());
    for (i, r) in raw.robot.iter().enumerate() {
        robots.push(robot(&ctx, i, r)?);
    }

    // Names: formula syntax, then uniqueness across every kind.
    let mut seen: BTreeMap<&str, String> = BTreeMap::new();
    let named = raw
        .obstacle
        .iter()
        .enumerate()
        .map(|(i, a)| {
            (
                a.name.as_str(),
                format!("obstacle[{i}]"),
                format!("obstacle[{i}].name"),
            )
        })
        .chain(raw.region.iter().enumerate().map(|(i, a)| {
            (
                a.name.as_str(),
                format!("region[{i}]"),
                format!("region[{i}].name"),
            )
        }))
        .chain(raw.robot.iter().enumerate().map(|(i, r)| {
            (
                r.name.as_str(),
                format!("robot[{i}]"),
                format!("robot[{i}].name"),
            )
        }))
        .chain(raw.mission.propositions.keys().map(|k| {
            (
                k.as_str(),
                format!("proposition `{k}`"),
                format!("mission.propositions.{k}"),
            )
        }));
    for (n, entry, place) in named {
        if !is_identifier(n) {
            return Err(ctx.err(
                place,
                format!(
                    "`{n}` cannot be used as a name in formulas: start with a letter or `_`, \
                     continue with letters, digits, `_`, `.` or `-`, and avoid the keywords \
                     true false X F G U R in count all"
                ),
            ));
        }
        if let Some(first) = seen.get(n) {
            return Err(ctx.err(
                place,
                format!(
                    "name `{n}` is used by both {first} and {entry}; robots, regions, obstacles \
                     and propositions share one name space: rename one of them"
                ),
            ));
        }
        seen.insert(n, entry);
    }

    // Mission.
    let epsilon = ctx.positive(raw.mission.epsilon, "mission.epsilon", "epsilon")?;
    let mut vocabulary = Vocabulary {
        robots: raw.robot.iter().map(|r| r.name.clone()).collect(),
        regions: raw.region.iter().map(|a| a.name.clone()).collect(),
        obstacles: raw.obstacle.iter().map(|a| a.name.clone()).collect(),
        propositions: Vec::new(),
    };
    let propositions = propositions(&ctx, &raw.mission.propositions, &mut vocabulary)?;
    let formula_text = raw.mission.formula.clone();
    let formula = ltl::parse(&formula_text, &vocabulary).map_err(|e| {
        ctx.err(
            format!("mission.formula, column {}", e.column),
            e.message.clone(),
        )
    })?;

    // Planner settings.
    let planner = planner(&ctx, &raw.planner)?;
    if planner.dwell > 1 && formula.mentions_next() {
        return Err(ctx.err(
            "planner.dwell",
            format!(
                "dwell = {} holds each plan step for several samples, which changes the meaning of X (next); \
                 use dwell = 1 or write the mission without X",
                planner.dwell
            ),
        ));
    }

    // Cells.
    let obstacle_polygons: Vec<Polygon> = obstacles.iter().map(|a| a.polygon.clone()).collect();
    let region_polygons: Vec<Polygon> = regions.iter().map(|a| a.polygon.clone()).collect();
    let cells = decompose(ws, &obstacle_polygons, &region_polygons, planner.margin);
    if cells.is_empty() {
        return Err(ctx.err(
            "obstacle",
            "the obstacles cover the whole workspace, so no free space is left; remove or shrink obstacles",
        ));
    }

    // Only a lone robot's proposals are relaxed (`crate::search::relax`).
    let hulls = if robots.len() == 1 {
        super::cells::hulls(&cells, &obstacle_polygons, planner.margin)
    } else {
        vec![]
    };
    let mut world = World {
        name: name.to_string(),
        path: None,
        source: text.to_string(),
        workspace: ws,
        obstacles,
        regions,
        robots,
        epsilon,
        formula,
        formula_text,
        propositions,
        planner,
        cells,
        hulls,
        warnings: Vec::new(),
    };

    check_starts(&ctx, &world, &raw.robot)?;
    world.warnings = warnings(&world, &vocabulary);
    Ok(world)
}

/// Checks the obstacle or region list `kind` and returns it as areas.
fn areas(ctx: &Ctx, raw: &[RawArea], kind: &str, ws: [f64; 4]) -> Result<Vec<Area>, WorldError> {
    let mut out = Vec::with_capacity(raw.len());
    for (i, a) in raw.iter().enumerate() {
        let name = &a.name;
        let polygon = match (&a.rect, &a.polygon) {
            (Some(b), None) => {
                let place = format!("{kind}[{i}].box");
                ctx.finite(b, &place)?;
                if b[0] >= b[1] || b[2] >= b[3] {
                    return Err(ctx.err(
                        place,
                        format!(
                            "{kind} `{name}`: box [{}, {}, {}, {}] is empty; write [xmin, xmax, ymin, ymax] with xmin < xmax and ymin < ymax",
                            b[0], b[1], b[2], b[3]
                        ),
                    ));
                }
                Polygon::from_box(*b)
            }
            (None, Some(points)) => {
                let place = format!("{kind}[{i}].polygon");
                ctx.finite(&points.iter().flatten().copied().collect::<Vec<_>>(), &place)?;
                Polygon::convex(points)
                    .map_err(|e| ctx.err(place, format!("{kind} `{name}`: the polygon {e}")))?
            }
            (Some(_), Some(_)) => {
                return Err(ctx.err(
                    format!("{kind}[{i}]"),
                    format!("{kind} `{name}` has both `box` and `polygon`; keep exactly one of them"),
                ))
            }
            (None, None) => {
                return Err(ctx.err(
                    format!("{kind}[{i}]"),
                    format!(
                        "{kind} `{name}` has no shape; add `box = [xmin, xmax, ymin, ymax]` or `polygon = [[x, y], ...]`"
                    ),
                ))
            }
        };
        let key = if a.rect.is_some() { "box" } else { "polygon" };
        if let Some(v) = polygon.vertices.iter().find(|v| {
            v[0] < ws[0] - TOL || v[0] > ws[1] + TOL || v[1] < ws[2] - TOL || v[1] > ws[3] + TOL
        }) {
            return Err(ctx.err(
                format!("{kind}[{i}].{key}"),
                format!(
                    "{kind} `{name}` reaches outside the workspace [{}, {}, {}, {}] at {}; \
                     move it inside or enlarge workspace.bounds",
                    ws[0],
                    ws[1],
                    ws[2],
                    ws[3],
                    fmt_point(*v)
                ),
            ));
        }
        out.push(Area {
            name: name.clone(),
            polygon,
        });
    }
    Ok(out)
}

/// Checks one robot's numbers, dynamics and start state.
fn robot(ctx: &Ctx, i: usize, r: &RawRobot) -> Result<Robot, WorldError> {
    let at = |key: &str| format!("robot[{i}].{key}");
    let name = &r.name;
    let dt = ctx.positive(r.dynamics.dt, &at("dynamics.dt"), "dt")?;
    let u_max = ctx.positive(r.u_max, &at("u_max"), "u_max")?;
    let x_max = ctx.positive(r.x_max, &at("x_max"), "x_max")?;
    let footprint = ctx.positive(
        r.footprint.unwrap_or(DEFAULT_FOOTPRINT),
        &at("footprint"),
        "footprint",
    )?;
    let d = &r.dynamics;
    let (a, b, position_index, integrators) = match (d.integrators, &d.a, &d.b) {
        (Some(k), None, None) => {
            if d.position.is_some() {
                return Err(ctx.err(
                    at("dynamics.position"),
                    format!(
                        "robot `{name}`: `position` goes with explicit A and B; an integrator chain \
                         always has its positions at [0, 1]: remove `position`"
                    ),
                ));
            }
            if k < 1 {
                return Err(ctx.err(
                    at("dynamics.integrators"),
                    format!("robot `{name}`: integrators = {k}; a chain needs at least 1 integrator"),
                ));
            }
            let k = k as usize;
            if k > MAX_INTEGRATORS {
                return Err(ctx.err(
                    at("dynamics.integrators"),
                    format!(
                        "robot `{name}`: integrators = {k} is more than the {MAX_INTEGRATORS} supported; use fewer"
                    ),
                ));
            }
            let (a, b) = integrator_chain(k, dt);
            (a, b, [0, 1], Some(k))
        }
        (None, Some(a), Some(b)) => {
            let (a, b, pos) = explicit_dynamics(ctx, i, name, a, b, d.position)?;
            (a, b, pos, None)
        }
        (Some(_), _, _) => {
            return Err(ctx.err(
                at("dynamics"),
                format!(
                    "robot `{name}`: give either `integrators` or `A`, `B` and `position`, not both"
                ),
            ))
        }
        (None, None, None) => {
            return Err(ctx.err(
                at("dynamics"),
                format!(
                    "robot `{name}` has no dynamics; add `integrators = K` or `A = [[..]]`, `B = [[..]]` and `position = [ix, iy]`"
                ),
            ))
        }
        (None, _, None) => {
            return Err(ctx.err(
                at("dynamics"),
                format!("robot `{name}`: `A` is given without `B`; add the input matrix B"),
            ))
        }
        (None, None, _) => {
            return Err(ctx.err(
                at("dynamics"),
                format!("robot `{name}`: `B` is given without `A`; add the state matrix A"),
            ))
        }
    };
    let n = a.nrows();
    let x0 = match (&r.start, &r.start_state) {
        (Some(p), None) => {
            ctx.finite(p, &at("start"))?;
            let mut x0 = DVector::zeros(n);
            x0[position_index[0]] = p[0];
            x0[position_index[1]] = p[1];
            x0
        }
        (None, Some(s)) => {
            ctx.finite(s, &at("start_state"))?;
            if s.len() != n {
                let order = if integrators.is_some() {
                    " ordered [x, y, x', y', ...]"
                } else {
                    ""
                };
                return Err(ctx.err(
                    at("start_state"),
                    format!(
                        "robot `{name}`: start_state has {} entries but the state has dimension {n}; give {n} numbers{order}",
                        s.len()
                    ),
                ));
            }
            DVector::from_column_slice(s)
        }
        (Some(_), Some(_)) => {
            return Err(ctx.err(
                format!("robot[{i}]"),
                format!("robot `{name}` has both `start` and `start_state`; keep one of them"),
            ))
        }
        (None, None) => {
            return Err(ctx.err(
                format!("robot[{i}]"),
                format!(
                    "robot `{name}` has no start; add `start = [x, y]` or `start_state = [...]` (the full state)"
                ),
            ))
        }
    };
    if let Some(k) = (0..n).find(|&k| !position_index.contains(&k) && x0[k].abs() > x_max) {
        return Err(ctx.err(
            at("start_state"),
            format!(
                "robot `{name}`: start_state[{k}] = {} exceeds the state bound x_max = {x_max}; \
                 lower it or raise x_max",
                x0[k]
            ),
        ));
    }
    Ok(Robot {
        name: name.clone(),
        a,
        b,
        position_index,
        x0,
        u_max,
        x_max,
        dt,
        integrators,
        footprint,
    })
}

/// Checked explicit dynamics: A, B and the position indices.
type Explicit = (DMatrix<f64>, DMatrix<f64>, [usize; 2]);

/// Checks explicit `A`, `B` and `position`.
fn explicit_dynamics(
    ctx: &Ctx,
    i: usize,
    name: &str,
    a: &[Vec<f64>],
    b: &[Vec<f64>],
    position: Option<[i64; 2]>,
) -> Result<Explicit, WorldError> {
    let at = |key: &str| format!("robot[{i}].dynamics.{key}");
    let n = a.len();
    if n < 2 {
        return Err(ctx.err(
            at("A"),
            format!("robot `{name}`: A has {n} rows; the state needs at least the 2 positions"),
        ));
    }
    for (row, entries) in a.iter().enumerate() {
        if entries.len() != n {
            return Err(ctx.err(
                at("A"),
                format!(
                    "robot `{name}`: A must be square, but it has {n} rows and row {row} has {} entries; give {n} entries per row",
                    entries.len()
                ),
            ));
        }
        ctx.finite(entries, &at("A"))?;
    }
    if b.len() != n {
        return Err(ctx.err(
            at("B"),
            format!(
                "robot `{name}`: B has {} rows but A is {n} × {n}; give B one row per state ({n} rows)",
                b.len()
            ),
        ));
    }
    let m = b[0].len();
    if m < 1 {
        return Err(ctx.err(
            at("B"),
            format!("robot `{name}`: B has no columns; give at least one input"),
        ));
    }
    for (row, entries) in b.iter().enumerate() {
        if entries.len() != m {
            return Err(ctx.err(
                at("B"),
                format!(
                    "robot `{name}`: B's rows differ in length (row 0 has {m} entries, row {row} has {}); give every row the same number of inputs",
                    entries.len()
                ),
            ));
        }
        ctx.finite(entries, &at("B"))?;
    }
    let Some(pos) = position else {
        return Err(ctx.err(
            at("position"),
            format!(
                "robot `{name}`: explicit dynamics need `position = [ix, iy]`, the indices of x and y in the state"
            ),
        ));
    };
    if pos.iter().any(|&p| p < 0 || p as usize >= n) || pos[0] == pos[1] {
        return Err(ctx.err(
            at("position"),
            format!(
                "robot `{name}`: position = [{}, {}] must be two different state indices in 0..{n}",
                pos[0], pos[1]
            ),
        ));
    }
    let a = DMatrix::from_fn(n, n, |r, c| a[r][c]);
    let b = DMatrix::from_fn(n, m, |r, c| b[r][c]);
    Ok((a, b, [pos[0] as usize, pos[1] as usize]))
}

/// Parses the named propositions in dependency order (TOML tables do not
/// keep their order), adding each to the vocabulary.
fn propositions(
    ctx: &Ctx,
    raw: &BTreeMap<String, String>,
    vocabulary: &mut Vocabulary,
) -> Result<Vec<Proposition>, WorldError> {
    let deps: BTreeMap<&str, BTreeSet<String>> = raw
        .iter()
        .map(|(k, text)| {
            let ids = identifiers(text)
                .into_iter()
                .filter(|id| raw.contains_key(id))
                .collect();
            (k.as_str(), ids)
        })
        .collect();
    if let Some((k, _)) = deps.iter().find(|(k, d)| d.contains(**k)) {
        return Err(ctx.err(
            format!("mission.propositions.{k}"),
            format!("proposition `{k}` refers to itself; define it from regions, robots and other propositions"),
        ));
    }
    let mut out: Vec<Proposition> = Vec::with_capacity(raw.len());
    let mut done: BTreeSet<&str> = BTreeSet::new();
    while done.len() < raw.len() {
        let ready: Vec<&str> = deps
            .iter()
            .filter(|(k, d)| !done.contains(**k) && d.iter().all(|x| done.contains(x.as_str())))
            .map(|(k, _)| *k)
            .collect();
        if ready.is_empty() {
            let cycle: Vec<String> = deps
                .keys()
                .filter(|k| !done.contains(**k))
                .map(|k| format!("`{k}`"))
                .collect();
            let first = deps
                .keys()
                .find(|k| !done.contains(**k))
                .copied()
                .unwrap_or("");
            return Err(ctx.err(
                format!("mission.propositions.{first}"),
                format!(
                    "the propositions {} refer to each other in a cycle; define one of them without the others",
                    cycle.join(", ")
                ),
            ));
        }
        for k in ready {
            let text = &raw[k];
            let formula = ltl::parse(text, vocabulary).map_err(|e| {
                ctx.err(
                    format!("mission.propositions.{k}, column {}", e.column),
                    e.message.clone(),
                )
            })?;
            vocabulary
                .propositions
                .push((k.to_string(), formula.clone()));
            out.push(Proposition {
                name: k.to_string(),
                text: text.clone(),
                formula,
            });
            done.insert(k);
        }
    }
    Ok(out)
}

/// Checks `[planner]`, filling in defaults.
fn planner(ctx: &Ctx, raw: &RawPlanner) -> Result<PlannerConfig, WorldError> {
    let mut config = PlannerConfig::default();
    if let Some(h) = raw.max_horizon {
        if h < 1 {
            return Err(ctx.err(
                "planner.max_horizon",
                format!("max_horizon = {h}; the horizon must be at least 1"),
            ));
        }
        config.max_horizon = h as usize;
    }
    if let Some(t) = raw.timeout_s {
        config.timeout_s = ctx.positive(t, "planner.timeout_s", "timeout_s")?;
    }
    if let Some(m) = raw.margin {
        if !(m.is_finite() && m >= 0.0) {
            return Err(ctx.err(
                "planner.margin",
                format!("margin = {m}; the planning margin must be a finite number ≥ 0 (metres)"),
            ));
        }
        config.margin = m;
    }
    if let Some(d) = raw.dwell {
        if !(1..=50).contains(&d) {
            return Err(ctx.err(
                "planner.dwell",
                format!("dwell = {d}; give a whole number of dynamics steps per plan step, from 1 to 50"),
            ));
        }
        config.dwell = d as usize;
    }
    if let Some(name) = &raw.loop_end {
        config.loop_end = LoopEnd::from_name(name).ok_or_else(|| {
            ctx.err(
                "planner.loop",
                format!(
                    "loop = \"{name}\"; write \"any\" (the lasso may loop back to any step) or \"last\" (only its last step repeats: the robots end at rest)"
                ),
            )
        })?;
    }
    Ok(config)
}

/// Start positions: inside the workspace, in free space, ε apart.
fn check_starts(ctx: &Ctx, world: &World, raw: &[RawRobot]) -> Result<(), WorldError> {
    let ws = world.workspace;
    let mut starts: Vec<[f64; 2]> = Vec::with_capacity(world.robots.len());
    for (i, r) in world.robots.iter().enumerate() {
        let key = if raw[i].start.is_some() {
            "start"
        } else {
            "start_state"
        };
        let place = format!("robot[{i}].{key}");
        let p = r.position(r.x0.as_slice());
        let name = &r.name;
        if p[0] < ws[0] - TOL || p[0] > ws[1] + TOL || p[1] < ws[2] - TOL || p[1] > ws[3] + TOL {
            return Err(ctx.err(
                place,
                format!(
                    "robot `{name}` starts at {} outside the workspace [{}, {}, {}, {}]; move the start inside",
                    fmt_point(p),
                    ws[0],
                    ws[1],
                    ws[2],
                    ws[3]
                ),
            ));
        }
        if let Some(o) = world.in_obstacle(p) {
            return Err(ctx.err(
                place,
                format!(
                    "robot `{name}` starts at {} inside obstacle `{}`; move the start into free space",
                    fmt_point(p),
                    world.obstacles[o].name
                ),
            ));
        }
        if !world.cells.iter().any(|c| c.polygon.contains(p, TOL)) {
            return Err(ctx.err(
                place,
                format!(
                    "robot `{name}` starts at {}, which is not free space (it lies where obstacles meet); move the start into free space",
                    fmt_point(p)
                ),
            ));
        }
        for (j, q) in starts.iter().enumerate() {
            let d = norm_inf([p[0] - q[0], p[1] - q[1]]);
            if d < world.epsilon {
                return Err(ctx.err(
                    place,
                    format!(
                        "robot `{name}` starts {d:.3} (∞-norm) from robot `{}`, closer than epsilon = {}; \
                         move the starts at least epsilon apart or lower mission.epsilon",
                        world.robots[j].name, world.epsilon
                    ),
                ));
            }
        }
        starts.push(p);
    }
    Ok(())
}

/// Non-fatal findings, as sentences.
fn warnings(world: &World, vocabulary: &Vocabulary) -> Vec<String> {
    let mut out = Vec::new();
    // Count atoms that are constant for their number of robots.
    let mut atoms = Vec::new();
    collect_counts(&world.formula, &mut atoms);
    for p in &world.propositions {
        collect_counts(&p.formula, &mut atoms);
    }
    let mut seen = HashSet::new();
    for atom in atoms {
        let Atom::Count {
            robots,
            area,
            cmp,
            bound,
        } = atom
        else {
            continue;
        };
        if !seen.insert(atom.clone()) {
            continue;
        }
        // An obstacle is never occupied: the count is always 0.
        let max = match area {
            AreaRef::Region(_) => robots.len(),
            AreaRef::Obstacle(_) => 0,
        };
        let holds: Vec<bool> = (0..=max).map(|c| cmp.holds(c, *bound)).collect();
        let text = Formula::Atom(atom.clone()).to_text(vocabulary);
        let counted = match area {
            AreaRef::Region(_) => format!(
                "it counts {} robot{}",
                robots.len(),
                if robots.len() == 1 { "" } else { "s" }
            ),
            AreaRef::Obstacle(_) => "no robot is ever inside an obstacle".to_string(),
        };
        if holds.iter().all(|&h| !h) {
            out.push(format!(
                "`{text}` can never hold: {counted}, so the count is at most {max}; check the bound"
            ));
        } else if holds.iter().all(|&h| h) {
            out.push(format!(
                "`{text}` always holds: {counted}, so the count is at most {max}; check the bound"
            ));
        }
    }
    // Obstacles overlapping regions.
    for o in &world.obstacles {
        for r in &world.regions {
            let overlap = o.polygon.overlap_area(&r.polygon);
            if overlap > 1e-9 {
                out.push(format!(
                    "obstacle `{}` overlaps region `{}` ({overlap:.3} m² of it); robots cannot enter that part of `{}`",
                    o.name, r.name, r.name
                ));
            }
        }
    }
    for (k, r) in world.regions.iter().enumerate() {
        if !world.cells.iter().any(|c| c.labels.contains(&k)) {
            out.push(format!(
                "region `{}` lies entirely inside obstacles: `... in {}` can never hold",
                r.name, r.name
            ));
        }
    }
    // Cells too thin for the margin, and starts closer to an edge than it.
    for c in &world.cells {
        let inner = c.inner.iter().try_fold(c.polygon.clone(), |p, h| p.clip(h));
        if inner.is_none() {
            let b = c.polygon.bbox();
            out.push(format!(
                "cell {} (within [{:.3}, {:.3}, {:.3}, {:.3}]) is too narrow for planner.margin = {}: \
                 no planned position fits in it",
                c.id, b[0], b[1], b[2], b[3], world.planner.margin
            ));
        }
    }
    for (i, r) in world.robots.iter().enumerate() {
        let p = r.position(r.x0.as_slice());
        let cell = &world.cells[world.start_cell(i)];
        let depth = cell
            .inner
            .iter()
            .map(|h| -h.signed_distance(p))
            .fold(f64::INFINITY, f64::min);
        if depth < -TOL {
            out.push(format!(
                "robot `{}` starts {:.3} m closer to an edge of its cell than planner.margin = {}; \
                 the start lies outside the shrunk cell",
                r.name,
                -depth,
                world.planner.margin
            ));
        }
        if r.footprint > world.planner.margin + TOL && !world.obstacles.is_empty() {
            out.push(format!(
                "robot `{}` has footprint {} but planner.margin is {}: its body may touch obstacles \
                 when a plan passes them at the margin; raise planner.margin",
                r.name, r.footprint, world.planner.margin
            ));
        }
    }
    if world.robots.len() > 1 {
        let widest = world
            .robots
            .iter()
            .map(|r| r.footprint)
            .fold(0.0f64, f64::max);
        if 2.0 * widest > world.epsilon + TOL {
            out.push(format!(
                "robot footprints (half-extent up to {widest}) can overlap at the collision margin: \
                 2 × footprint > epsilon = {}; raise mission.epsilon or shrink the footprints",
                world.epsilon
            ));
        }
    }
    out
}

fn collect_counts<'f>(f: &'f Formula, out: &mut Vec<&'f Atom>) {
    match f {
        Formula::True | Formula::False => {}
        Formula::Atom(a) => out.push(a),
        Formula::Not(g) | Formula::Next(g) => collect_counts(g, out),
        Formula::And(a, b) | Formula::Or(a, b) | Formula::Until(a, b) | Formula::Release(a, b) => {
            collect_counts(a, out);
            collect_counts(b, out);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_column() {
        let text = "ab\ncdé\nf";
        assert_eq!(line_col(text, 0), (1, 1));
        assert_eq!(line_col(text, 3), (2, 1));
        assert_eq!(line_col(text, 7), (2, 4));
        assert_eq!(line_col(text, 8), (3, 1));
    }

    #[test]
    fn identifier_scan() {
        let ids = identifiers("count(r1, r-2 in p.1) >= 2 -> near|a->b");
        let expected: BTreeSet<String> = ["count", "r1", "r-2", "in", "p.1", "near", "a", "b"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        assert_eq!(ids, expected);
    }

    #[test]
    fn names() {
        assert!(is_identifier("r1"));
        assert!(is_identifier("goal_2.b-c"));
        assert!(!is_identifier("in"));
        assert!(!is_identifier("2a"));
        assert!(!is_identifier("a b"));
        assert!(!is_identifier("a->b"));
        assert!(!is_identifier(""));
    }
}
