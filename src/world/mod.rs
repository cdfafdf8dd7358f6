//! The checked problem instance (paper Def. 2.1): workspace, obstacles,
//! labelled regions, robots with discrete-time linear dynamics, the collision
//! margin ε and the mission ψ, plus the convex cell decomposition of the free
//! space (the paper's W̄) and its adjacency, computed from the geometry.
//!
//! Everything after this module trusts a [`World`]: all user input is
//! validated here, and every error names the file, the place and the fix.
//!
//! - `load` (private): the TOML schema and the checks behind
//!   [`World::from_toml_str`]; the format is documented in
//!   `docs/world-format.md`;
//! - [`geometry`]: convex polygons and half-planes;
//! - [`boundary`]: which areas a point on an area's edge is in, the one
//!   rule the planner, the re-check and the simulator share;
//! - [`cells`]: the decomposition of the free space into labelled convex
//!   cells, Adj and the margin-shrunk cell constraints;
//! - [`dynamics`]: the exact discretisation of integrator chains;
//! - [`variants`]: the paper's benchmark worlds as generated TOML text.

mod bins;
pub mod boundary;
pub mod cells;
pub mod dynamics;
pub mod geometry;
mod load;
pub mod random;
pub mod variants;

pub use boundary::{LABEL_GAP, REGION_TOLERANCE};
pub use geometry::{HalfPlane, Polygon, PolygonError};
pub use load::DEFAULT_FOOTPRINT;

use crate::ltl::Formula;
use nalgebra::{DMatrix, DVector};
use std::path::{Path, PathBuf};

/// A named convex area of the workspace: an obstacle or a labelled region.
#[derive(Debug, Clone)]
pub struct Area {
    /// Name used in formulas (`r1 in goal`).
    pub name: String,
    /// Convex polygon, counter-clockwise.
    pub polygon: Polygon,
}

/// A robot with discrete-time dynamics x⁺ = A x + B u (paper II.1).
#[derive(Debug, Clone)]
pub struct Robot {
    /// Name used in formulas (`r1`).
    pub name: String,
    /// State matrix A (n × n), already discretised with step `dt`.
    pub a: DMatrix<f64>,
    /// Input matrix B (n × m).
    pub b: DMatrix<f64>,
    /// Indices of the x and y position coordinates in the state vector.
    pub position_index: [usize; 2],
    /// Initial state x̄₀ (length n).
    pub x0: DVector<f64>,
    /// ∞-norm bound ū on the input.
    pub u_max: f64,
    /// ∞-norm bound x̄ on the non-position states (positions are bounded by the cells).
    pub x_max: f64,
    /// Sampling time in seconds between plan steps.
    pub dt: f64,
    /// Order of the integrator chain when the dynamics were given as one, for reports.
    pub integrators: Option<usize>,
    /// Half-extent in metres of the robot's square body (for the simulator
    /// and the clearance checks); default [`DEFAULT_FOOTPRINT`].
    pub footprint: f64,
}

impl Robot {
    /// State dimension n.
    pub fn state_dim(&self) -> usize {
        self.a.nrows()
    }
    /// Input dimension m.
    pub fn input_dim(&self) -> usize {
        self.b.ncols()
    }
    /// Position (x, y) of a state vector.
    pub fn position(&self, x: &[f64]) -> [f64; 2] {
        [x[self.position_index[0]], x[self.position_index[1]]]
    }
}

/// A convex cell of the free-space decomposition.
#[derive(Debug, Clone)]
pub struct Cell {
    /// Index in [`World::cells`].
    pub id: usize,
    /// The cell itself (closed, convex, counter-clockwise).
    pub polygon: Polygon,
    /// Indices into [`World::regions`] of every region containing this cell.
    pub labels: Vec<usize>,
    /// Adj: ids of cells sharing an edge of positive length, and the cell itself; sorted.
    pub neighbours: Vec<usize>,
    /// The planning constraint for "robot in this cell": the cell's half-planes,
    /// each moved inwards by the planner margin δ where that edge borders an
    /// obstacle, the workspace edge or a cell with other labels, so that a
    /// planned position keeps δ of clearance, plus the cuts that keep
    /// max(δ, [`LABEL_GAP`]) from every region the cell is not in and δ from
    /// every obstacle where the edges do not (see [`boundary`]).
    pub inner: Vec<HalfPlane>,
}

impl Cell {
    /// Whether a robot anywhere in this cell's planning polygon is `in` the
    /// area by the boundary rule ([`World::in_area`]): a region exactly when
    /// the cell lies in it, an obstacle never. The encoder and the
    /// relaxation read a cell's atoms from here, and the planning polygon
    /// ([`Cell::inner`]) is built so that the re-check's labels agree.
    pub fn in_area(&self, area: crate::ltl::AreaRef) -> bool {
        match area {
            crate::ltl::AreaRef::Region(r) => self.labels.contains(&r),
            crate::ltl::AreaRef::Obstacle(_) => false,
        }
    }
}

/// A convex piece of free space made of whole cells: the convex hull of
/// the planning polygons of a few adjacent cells (a cell and all its
/// neighbours, a cell and one or two of them), grown by the cells it
/// overlaps until it covers only its members, kept when those cells cover
/// it, it keeps the margin from every obstacle and it keeps clear of the
/// regions none of its members is in (see [`boundary`]). Where the mission does
/// not care which cell a lone robot is in at a step, the planner relaxes
/// "in this cell" to "in a hull holding it and the cells before and after
/// it" (`crate::search::relax`): every member's planning polygon lies in the hull,
/// so a program infeasible with the hull is infeasible with any member,
/// and one proposal's program answers for the timings of its neighbours.
#[derive(Debug, Clone, PartialEq)]
pub struct CellHull {
    /// Ids of the cells the hull covers, sorted.
    pub members: Vec<usize>,
    /// The hull's half-planes: the planning constraint "in the hull".
    pub inner: Vec<HalfPlane>,
}

/// Knobs of the planner, with defaults that work on the shipped worlds.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannerConfig {
    /// Largest horizon L tried before answering `unsat`.
    pub max_horizon: usize,
    /// Wall-clock budget in seconds before answering `unknown`.
    pub timeout_s: f64,
    /// Planning margin δ in metres (see [`Cell::inner`]).
    pub margin: f64,
    /// Dynamics steps per Boolean step: each region-plan step holds a robot in
    /// its cell for `dwell` samples, so the SAT horizon counts cell visits
    /// rather than samples. 1 is the paper's encoding; more makes long
    /// missions far easier to solve but can lengthen plans. Needs a formula
    /// without X (stuttering preserves X-free LTL only).
    pub dwell: usize,
    /// Which lassos a plan may be: any loop (the paper's encoding), or
    /// only those whose loop is the last plan step.
    pub loop_end: LoopEnd,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        PlannerConfig {
            max_horizon: 60,
            timeout_s: 120.0,
            margin: 0.1,
            dwell: 1,
            loop_end: LoopEnd::Any,
        }
    }
}

/// Where a plan's lasso may loop back to.
///
/// A plan is an (L, k)-loop: its state at the end equals its state before
/// step k, and the steps k..=L repeat forever. The paper allows any k.
/// Missions a robot can finish and then stand still for (reach-avoid,
/// visiting regions) are met by a plan that ends at rest, and the search
/// for the shortest plan spends most of its effort refuting loops through
/// earlier steps (Table I k = 8 at dwell 1: 515 of the 721 certificates at
/// horizon 46 name a loop). [`LoopEnd::LastStep`] allows only k = L, which
/// can lengthen the plan and makes a mission that needs perpetual motion
/// (patrolling two disjoint regions) unsatisfiable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LoopEnd {
    /// Any loop start k = 1..=L (the paper's encoding; complete).
    #[default]
    Any,
    /// Only k = L: the last plan step repeats. At dwell 1 that is
    /// x_L = x_{L−1}, an equilibrium (for integrator chains, the robots at
    /// rest); at dwell d the last step's d samples repeat.
    LastStep,
}

impl LoopEnd {
    /// The name used in world files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            LoopEnd::Any => "any",
            LoopEnd::LastStep => "last",
        }
    }

    /// The setting called `name` ("any" or "last"), if any.
    pub fn from_name(name: &str) -> Option<LoopEnd> {
        match name {
            "any" => Some(LoopEnd::Any),
            "last" => Some(LoopEnd::LastStep),
            _ => None,
        }
    }
}

/// A validated problem instance.
#[derive(Debug, Clone)]
pub struct World {
    /// Short name (the file stem), used in reports and log names.
    pub name: String,
    /// The file it came from, if any.
    pub path: Option<PathBuf>,
    /// The world file's text, kept so that logs can embed it.
    pub source: String,
    /// Workspace bounds [xmin, xmax, ymin, ymax].
    pub workspace: [f64; 4],
    /// Obstacles (outside the cell graph).
    pub obstacles: Vec<Area>,
    /// Labelled regions.
    pub regions: Vec<Area>,
    /// Robots, in file order.
    pub robots: Vec<Robot>,
    /// Collision margin ε (∞-norm, paper II.3).
    pub epsilon: f64,
    /// The mission ψ, names resolved.
    pub formula: Formula,
    /// The mission as written.
    pub formula_text: String,
    /// The named propositions of `[mission.propositions]`, in dependency
    /// order (each uses only those before it).
    pub propositions: Vec<Proposition>,
    /// Planner settings.
    pub planner: PlannerConfig,
    /// Convex decomposition of the free space.
    pub cells: Vec<Cell>,
    /// The convex pieces of free space the planner may relax a lone
    /// robot's cells to ([`CellHull`]), distinct by members; empty in a
    /// world of several robots, which are not relaxed.
    pub hulls: Vec<CellHull>,
    /// Non-fatal findings (e.g. a count bound that can never hold).
    pub warnings: Vec<String>,
}

/// A named proposition from `[mission.propositions]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Proposition {
    /// Its name, usable in the formula and in later propositions.
    pub name: String,
    /// The text as written.
    pub text: String,
    /// The parsed formula (names of other propositions already expanded).
    pub formula: Formula,
}

/// Why a world file was rejected: the file, the place and what to change.
#[derive(Debug, Clone, thiserror::Error)]
#[error("{file}: {place}: {message}")]
pub struct WorldError {
    /// The file (or `<string>`).
    pub file: String,
    /// Key path (`robot[1].start`), or `line L, column C` for TOML and formula syntax.
    pub place: String,
    /// What is wrong and how to fix it.
    pub message: String,
}

impl World {
    /// Reads and checks a world file; the world's name is the file stem.
    pub fn from_file(path: impl AsRef<Path>) -> Result<World, WorldError> {
        let path = path.as_ref();
        let label = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| WorldError {
            file: label.clone(),
            place: "file".to_string(),
            message: format!("cannot read the world file ({e}); check the path"),
        })?;
        let name = path
            .file_stem()
            .map_or_else(|| label.clone(), |s| s.to_string_lossy().into_owned());
        let mut world = World::from_toml_str(&text, &label, &name)?;
        world.path = Some(path.to_path_buf());
        Ok(world)
    }

    /// Checks a world given as TOML text. `file_label` names it in errors
    /// (a path, or `<string>`), `name` becomes [`World::name`].
    pub fn from_toml_str(text: &str, file_label: &str, name: &str) -> Result<World, WorldError> {
        load::load(text, file_label, name)
    }

    /// The cell containing robot `robot`'s start position; on a boundary
    /// shared by several cells, the deepest of those whose labels are the
    /// start's own by the boundary rule (a start on a region's edge is in
    /// the region, so it starts in the region's cell).
    ///
    /// # Panics
    /// If `robot` is not an index into [`World::robots`], or if its start
    /// lies in no such cell, which loading rules out (only a hand-edited
    /// `World` can have that).
    pub fn start_cell(&self, robot: usize) -> usize {
        let r = &self.robots[robot];
        self.labelled_cell_at(r.position(r.x0.as_slice()))
            .unwrap_or_else(|| {
                unreachable!("a loaded world's starts lie in cells with their labels")
            })
    }

    /// The deepest cell containing `p` (closed, tolerance 1e-9) whose
    /// labels are those of `p` ([`World::labels_at`]); `None` outside the
    /// free space, and where `p` touches a region that no cell holding it
    /// lies in (a region's corner on the free space's edge).
    pub fn labelled_cell_at(&self, p: [f64; 2]) -> Option<usize> {
        let labels = self.labels_at(p);
        self.cells
            .iter()
            .filter(|c| c.labels == labels)
            .map(|c| (c.id, c.polygon.depth(p)))
            .filter(|&(_, d)| d >= -1e-9)
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(id, _)| id)
    }

    /// The cell containing `p` (closed, tolerance 1e-9), the deepest one
    /// when `p` is on a shared boundary; `None` outside the free space.
    pub fn cell_at(&self, p: [f64; 2]) -> Option<usize> {
        self.cells
            .iter()
            .map(|c| (c.id, c.polygon.depth(p)))
            .filter(|&(_, d)| d >= -1e-9)
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(id, _)| id)
    }

    /// Indices of the regions whose polygon contains `p` (closed, by
    /// [`boundary::in_region`]), from the region polygons themselves.
    pub fn labels_at(&self, p: [f64; 2]) -> Vec<usize> {
        self.regions_at(p).collect()
    }

    /// [`World::labels_at`] without collecting, for callers that test every
    /// physics step and only keep the labels when they change.
    pub fn regions_at(&self, p: [f64; 2]) -> impl Iterator<Item = usize> + '_ {
        (0..self.regions.len()).filter(move |&k| boundary::in_region(&self.regions[k].polygon, p))
    }

    /// Whether a robot at `p` is `in` the area, by the one rule every
    /// position-based judgement uses ([`boundary`]): a region is closed (its
    /// boundary, within [`REGION_TOLERANCE`], counts as inside; the same test
    /// as [`World::labels_at`]), an obstacle is open (only deeper than
    /// [`REGION_TOLERANCE`] inside counts).
    pub fn in_area(&self, area: crate::ltl::AreaRef, p: [f64; 2]) -> bool {
        match area {
            crate::ltl::AreaRef::Region(r) => boundary::in_region(&self.regions[r].polygon, p),
            crate::ltl::AreaRef::Obstacle(o) => {
                boundary::in_obstacle(&self.obstacles[o].polygon, p)
            }
        }
    }

    /// The first obstacle that contains `p` by the boundary rule
    /// ([`boundary::in_obstacle`]).
    pub fn in_obstacle(&self, p: [f64; 2]) -> Option<usize> {
        (0..self.obstacles.len()).find(|&k| boundary::in_obstacle(&self.obstacles[k].polygon, p))
    }

    /// Index of the robot called `name`.
    pub fn robot_index(&self, name: &str) -> Option<usize> {
        self.robots.iter().position(|r| r.name == name)
    }

    /// Index of the region called `name`.
    pub fn region_index(&self, name: &str) -> Option<usize> {
        self.regions.iter().position(|r| r.name == name)
    }

    /// The same world with `dwell` dynamics steps per plan step (see
    /// [`PlannerConfig::dwell`]); errors for 0 and for a formula with X.
    pub fn with_dwell(mut self, dwell: usize) -> Result<World, WorldError> {
        let file = self
            .path
            .as_ref()
            .map_or_else(|| self.name.clone(), |p| p.display().to_string());
        if dwell == 0 || dwell > 50 {
            return Err(WorldError {
                file,
                place: "--dwell".into(),
                message: format!("dwell = {dwell}; give a whole number of steps from 1 to 50"),
            });
        }
        if dwell > 1 && self.formula.mentions_next() {
            return Err(WorldError {
                file,
                place: "--dwell".into(),
                message: "a dwell above 1 changes the meaning of X (next); use dwell 1 or a mission without X"
                    .into(),
            });
        }
        self.planner.dwell = dwell;
        Ok(self)
    }

    /// The same world with its plans' lassos restricted as `loop_end` says
    /// (see [`LoopEnd`]).
    pub fn with_loop_end(mut self, loop_end: LoopEnd) -> World {
        self.planner.loop_end = loop_end;
        self
    }

    /// The same world with every robot's integrator chain replaced by `k`
    /// integrators per axis (same `dt`). The start state keeps the
    /// positions and the derivatives below order `k` that the old chain had;
    /// new higher derivatives start at 0. A note is appended to
    /// [`World::source`] so that logs show the change.
    ///
    /// Errors for `k` outside `1..=`[`dynamics::MAX_INTEGRATORS`] and for a
    /// robot with explicit `A`, `B`.
    pub fn with_integrators(mut self, k: usize) -> Result<World, WorldError> {
        let file = self
            .path
            .as_ref()
            .map_or_else(|| self.name.clone(), |p| p.display().to_string());
        if !(1..=dynamics::MAX_INTEGRATORS).contains(&k) {
            return Err(WorldError {
                file,
                place: "--integrators".to_string(),
                message: format!(
                    "{k} integrators requested; choose between 1 and {}",
                    dynamics::MAX_INTEGRATORS
                ),
            });
        }
        for (i, r) in self.robots.iter_mut().enumerate() {
            let Some(old) = r.integrators else {
                return Err(WorldError {
                    file,
                    place: format!("robot[{i}].dynamics"),
                    message: format!(
                        "robot `{}` has explicit A and B, which cannot be changed to an integrator chain; \
                         give it `integrators` in the world file",
                        r.name
                    ),
                });
            };
            let (a, b) = dynamics::integrator_chain(k, r.dt);
            let mut x0 = DVector::zeros(2 * k);
            let kept = 2 * old.min(k);
            x0.rows_mut(0, kept).copy_from(&r.x0.rows(0, kept));
            r.a = a;
            r.b = b;
            r.x0 = x0;
            r.integrators = Some(k);
        }
        self.source.push_str(&format!(
            "\n# Loaded with every integrator chain replaced by {k} integrators per axis (World::with_integrators).\n"
        ));
        Ok(self)
    }
}
