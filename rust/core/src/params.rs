//! The planner's parameters: one typed struct, the paper's names in the doc
//! comments, the paper's values (Sec. V-C, "NBV Planner Implementation") as
//! defaults, and one function that validates them.
//!
//! The same field names are used in TOML files (`--params FILE.toml`), in the
//! ROS parameter server (`~/NBVPlanner/<name>`) and in the C ABI. Unknown keys
//! are errors, so a misspelt parameter never silently falls back to its default.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

// The first sentence of every field's doc comment, read off this file by
// the build script (`PARAM_DOCS`): the documentation is written once.
include!(concat!(env!("OUT_DIR"), "/param_docs.rs"));

/// A parameter that failed validation: which field, and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid parameter `{field}`: {reason}")]
pub struct ParamError {
    /// The offending field, as spelt in TOML and on the parameter server.
    pub field: String,
    /// What is wrong with its value.
    pub reason: String,
}

/// The type of a parameter's value, as TOML and the parameter server have it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FieldKind {
    /// A floating-point number.
    Number,
    /// An integer.
    Integer,
    /// `true` or `false`.
    Boolean,
    /// A string.
    String,
}

/// One parameter of [`Params::fields`].
#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    /// Dotted for the nested tables (`camera.range_m`); `/` on the
    /// parameter server (`camera/range_m`).
    pub name: String,
    /// The type of the value.
    pub kind: FieldKind,
    /// The default as a TOML value (`0.18`, `"paper"`, `true`).
    pub default: String,
    /// The values it may take (`[0, 1]`, `(0, r_rrt_m]`); None for a
    /// boolean, a string (its values are named in `doc`) or the seed.
    pub range: Option<String>,
    /// The range's ends as numbers, a bound set by another field replaced
    /// by that field's own widest bound (n_rel: `[1, 65536]`): what a
    /// slider may span. The range itself is still checked.
    pub bounds: Option<(f64, f64)>,
    /// The first sentence of the field's documentation.
    pub doc: String,
}

fn collect_fields(table: &toml::Table, prefix: &str, out: &mut Vec<Field>) {
    for (key, value) in table {
        let name = format!("{prefix}{key}");
        let kind = match value {
            toml::Value::Table(t) => {
                collect_fields(t, &format!("{name}."), out);
                continue;
            }
            toml::Value::Float(_) => FieldKind::Number,
            toml::Value::Integer(_) => FieldKind::Integer,
            toml::Value::Boolean(_) => FieldKind::Boolean,
            _ => FieldKind::String,
        };
        out.push(Field {
            range: RANGES
                .iter()
                .find(|(f, _)| *f == name)
                .map(|(_, r)| r.text()),
            bounds: RANGES
                .iter()
                .find(|(f, _)| *f == name)
                .map(|(_, r)| (r.widest(false), r.widest(true))),
            doc: PARAM_DOCS
                .iter()
                .find(|(f, _)| *f == name)
                .map_or_else(String::new, |(_, d)| (*d).to_owned()),
            name,
            kind,
            default: value.to_string(),
        });
    }
}

impl ParamError {
    fn new(field: &str, reason: impl Into<String>) -> Self {
        Self {
            field: field.to_owned(),
            reason: reason.into(),
        }
    }
}

/// The depth camera used to predict what a candidate NBV pose would see
/// (the "camera plane" test of Sec. IV-A). Defaults: the simulated ZED of
/// Sec. V-A (672 × 376 pixels, 107° horizontal FOV, 7 m mapping range).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraParams {
    /// Horizontal field of view (degrees). Paper: 107.
    pub hfov_deg: f64,
    /// Image width (pixels). Paper: 672.
    pub width_px: u32,
    /// Image height (pixels). Paper: 376. With the width and the horizontal
    /// FOV it fixes the vertical FOV of a square-pixel pinhole camera.
    pub height_px: u32,
    /// Height of the optical centre above the ground (m). Not in the paper;
    /// a ZED 2 on a Jackal's top plate sits at about 0.4 m.
    pub height_m: f64,
    /// Range within which a cell can count as seen (m): the mapping range,
    /// 7 m for the NBV planner in the paper.
    pub range_m: f64,
}

impl Default for CameraParams {
    fn default() -> Self {
        Self {
            hfov_deg: 107.0,
            width_px: 672,
            height_px: 376,
            height_m: 0.4,
            range_m: 7.0,
        }
    }
}

impl CameraParams {
    /// Horizontal half-FOV (rad).
    pub fn half_hfov_rad(&self) -> f64 {
        0.5 * self.hfov_deg.to_radians()
    }

    /// Vertical half-FOV (rad) of the square-pixel pinhole with this width,
    /// height and horizontal FOV.
    pub fn half_vfov_rad(&self) -> f64 {
        (self.half_hfov_rad().tan() * f64::from(self.height_px) / f64::from(self.width_px)).atan()
    }
}

/// The kinematic motion primitives the RRTs of Sec. IV-A are grown with:
/// forward arcs of curvature {−1/r, 0, +1/r} of one length, plus turns in
/// place (docs/DESIGN.md §5). A Jackal is a skid-steer robot
/// that can turn in place, so the turns are kinematically feasible.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PrimitiveParams {
    /// Arc length of every forward primitive (m).
    pub length_m: f64,
    /// Turning radius r of the curved primitives (m).
    pub turn_radius_m: f64,
    /// Heading change of a turn in place (degrees); 0 disables turns in place.
    pub turn_in_place_deg: f64,
}

impl Default for PrimitiveParams {
    fn default() -> Self {
        Self {
            length_m: 0.5,
            turn_radius_m: 1.0,
            turn_in_place_deg: 45.0,
        }
    }
}

/// Which NBV planner runs: the paper's (the reference), or `opt`, which
/// drives distance-optimised segments and looks only when the view's
/// expected saving exceeds its detour (docs/DESIGN.md §26).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Variant {
    /// Sec. IV exactly: the best-J candidate that relinks, along its RRT branch.
    #[default]
    Paper,
    /// The decision-theoretic variant ("nbv-opt").
    Opt,
}

impl Variant {
    /// The name used in TOML, on the parameter server and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Variant::Paper => "paper",
            Variant::Opt => "opt",
        }
    }
}

/// Every parameter of the NBV planner and of the threshold baseline.
///
/// `Params::default()` is the paper's configuration; [`Params::validate`] is
/// the one place that checks a configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// p_l in the paper: a cell with p(c) ≤ p_l is free (F). Paper: 0.18.
    pub p_l: f64,
    /// p_h in the paper: a cell with p(c) ≥ p_h is an obstacle (O). Paper: 0.75.
    pub p_h: f64,
    /// C_N in the paper: how many uncertain (N) cells one footprint may hold
    /// and still count as collision-free. Paper: 2.
    pub c_n: u32,
    /// D_HYP in the paper: Manhattan radius (cells) masked as obstacles around
    /// every U/N cell along hypothesis 1 to force hypothesis 2 elsewhere. Paper: 4.
    pub d_hyp: u32,
    /// K: how many path hypotheses Stage 1 plans at most. Each after the
    /// first is planned with the D_HYP mask round the U/N cells of all
    /// before it; the objective ranks them all, a candidate must relink to
    /// all. Paper: 2 (its footnote allows more).
    pub num_hypotheses: u32,
    /// Radius (m) around start and goal inside which the D_HYP mask is not
    /// applied ("unless they are close to the start and goal pose"). Not fixed
    /// by the paper; default: footprint radius plus two 0.25 m cells.
    pub mask_protect_radius_m: f64,
    /// |P| in the paper: number of candidate NBV poses (RRT nodes). Paper: 200.
    pub num_candidates: u32,
    /// R_RRT in the paper: radius around the robot within which the candidate
    /// RRT is grown (m). Paper: 4.
    pub r_rrt_m: f64,
    /// Attempts to add one RRT node, per requested node, before growth stops.
    pub rrt_tries_per_node: u32,
    /// N_REL in the paper: at most this many best candidates are tried for
    /// relinking. Paper: 7.
    pub n_rel: u32,
    /// Node budget of each relinking RRT grown from a candidate.
    pub relink_max_nodes: u32,
    /// Relink tolerance (m): a relinking RRT reaches a hypothesis when one of
    /// its nodes is this close to one of the hypothesis' poses.
    pub relink_tolerance_m: f64,
    /// α in the paper: weight of the entropy term in J (Eq. 1). Paper: 0.5.
    pub alpha: f64,
    /// β in the paper: exponent of the rank weight k(c)^β (Eqs. 4, 5). Paper: 2.
    pub beta: f64,
    /// γ in the paper: visibility floor defining C′ for the distance term (Eq. 5). Paper: 0.05.
    pub gamma: f64,
    /// Radius of the footprint c(p) (m): every cell the disc of this radius
    /// around the pose touches.
    /// Jackal's circumscribed radius (0.51 × 0.43 m body) is about 0.34 m.
    pub footprint_radius_m: f64,
    /// The camera model used for the camera-plane test and for visibility.
    pub camera: CameraParams,
    /// The motion primitives of both RRTs.
    pub primitives: PrimitiveParams,
    /// Only RRT nodes reached by a forward arc are candidate NBV poses (not
    /// those reached by a turn in place). A robot that passes through the
    /// NBV pose under a local planner faces along its path there, so only
    /// then is the view it takes the one the objective scored. Also, the
    /// plan continues from the NBV pose along the shortest route the robot
    /// can drive into forward, not along one that doubles back there. Not
    /// in the paper; off by default, on in the plugin's configuration.
    pub nbv_reached_driving: bool,
    /// Radius of the goal region X_goal around the goal position (m).
    pub goal_tolerance_m: f64,
    /// Stage 2: a map update taken with the robot within this distance (m)
    /// of the NBV pose, and within `nbv_yaw_tolerance_deg` of its heading,
    /// is the view Stage 2 decides on (docs/DESIGN.md §16).
    pub nbv_position_tolerance_m: f64,
    /// Stage 2: heading tolerance at the NBV pose (degrees).
    pub nbv_yaw_tolerance_deg: f64,
    /// Stage 2 gives up on reaching the NBV pose after this many planning
    /// calls and decides with the map it has (a stuck robot must not wait
    /// forever; not in the paper).
    pub nbv_max_calls: u32,
    /// The baseline's single threshold: p(c) ≥ this is an obstacle, anything
    /// else (unknown included) is free. Paper: 0.3.
    pub baseline_threshold: f64,
    /// Seed of every random choice the planner makes.
    pub seed: u64,
    /// `paper` (Sec. IV as published) or `opt` (nbv-opt: distance-optimised
    /// segments, and a view only when it pays). Not in the paper.
    pub variant: Variant,
    /// nbv-opt: range (m) within which one look settles a cell. The sensor's
    /// reliable range, not the mapping range: beyond it the paper's noise
    /// model clamps hits to an uncertain 0.7, so a far look leaves the cell
    /// N. Default 3.5 m, the range of the paper's B3.5 baseline.
    pub opt_resolve_range_m: f64,
    /// Looks from within `opt_resolve_range_m`, the cell in view, after
    /// which a cell still N is taken as unresolvable (it straddles a
    /// surface) and no plan pose stands on it (docs/DESIGN.md §38). Well
    /// above the looks a cell falsely hit from afar spends N on its way to
    /// F (two misses with the paper's mapping). Not in the paper.
    pub unresolved_looks: u32,
    /// Wall-clock budget of a whole planning call (ms); 0 for none. The
    /// candidate RRT stops at half of it, the objective at three quarters,
    /// relinking at the end, and the reason says what was cut short; a call
    /// that runs out before its footprint dilations or first hypothesis are
    /// done fails with [`crate::PlanError::TimeBudget`] (see
    /// [`crate::budget`]). move_base holds its costmap lock during
    /// `makePlan`, so the plugin sets one; results are reproducible only
    /// while the budget does not bite.
    pub time_budget_ms: f64,
    /// Room (m) the plan handed out keeps between the footprint and
    /// obstacle cells wherever the map has that room (docs/DESIGN.md §31);
    /// in a narrower passage it runs down the middle. The planner's
    /// decisions and the lengths it compares are those of shortest paths
    /// either way. 0, the paper's shortest paths, by default; the plugin's
    /// configuration sets it. Not in the paper.
    pub plan_clearance_m: f64,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            p_l: 0.18,
            p_h: 0.75,
            c_n: 2,
            d_hyp: 4,
            num_hypotheses: 2,
            mask_protect_radius_m: 0.34 + 0.5,
            num_candidates: 200,
            r_rrt_m: 4.0,
            rrt_tries_per_node: 20,
            n_rel: 7,
            relink_max_nodes: 300,
            relink_tolerance_m: 0.5,
            alpha: 0.5,
            beta: 2.0,
            gamma: 0.05,
            footprint_radius_m: 0.34,
            camera: CameraParams::default(),
            primitives: PrimitiveParams::default(),
            nbv_reached_driving: false,
            goal_tolerance_m: 0.3,
            nbv_position_tolerance_m: 0.35,
            nbv_yaw_tolerance_deg: 30.0,
            nbv_max_calls: 30,
            baseline_threshold: 0.3,
            seed: 1,
            variant: Variant::Paper,
            opt_resolve_range_m: 3.5,
            unresolved_looks: 12,
            time_budget_ms: 0.0,
            plan_clearance_m: 0.0,
        }
    }
}

/// Largest length parameter (m): a kilometre is beyond any planning window
/// (at most 32 768 cells a side), and lengths stay far from overflow.
const MAX_LENGTH_M: f64 = 1000.0;
/// Largest footprint radius (m); the footprint's cell count is checked
/// against the map when a call starts.
const MAX_FOOTPRINT_M: f64 = 10.0;
/// The Manhattan diameter of the largest grid (2 · 32 768 cells): a larger
/// D_HYP masks nothing more.
const MAX_D_HYP: u32 = 65_536;
/// Every hypothesis costs an A\* search, a relinking target and a route;
/// past a handful each further one is a longer detour round all the others,
/// which no view would be chosen to resolve.
const MAX_HYPOTHESES: u32 = 6;
/// Largest tree (nodes): 500 times the paper's 200 candidates.
const MAX_TREE_NODES: u32 = 100_000;
/// Largest number of extension attempts per requested node.
const MAX_TRIES_PER_NODE: u32 = 1000;
/// Rank weights are 1/k^β with k ∈ {1, 2}; beyond 64, 2^−β is already
/// below 10^−19 of the first hypothesis' weight.
const MAX_BETA: f64 = 64.0;
/// Largest image side (pixels); only the aspect ratio is used.
const MAX_PIXELS: u32 = 1 << 16;
/// Largest clearance (m): the elastic band reads the obstacle cells within
/// footprint plus twice this of every pose, and beyond two metres what a
/// plan keeps from walls is the route's business, not its clearance's.
const MAX_CLEARANCE_M: f64 = 2.0;
/// Largest time budget (ms): one hour. A call that may take longer is
/// not bounded in any useful sense (0 means no budget).
const MAX_BUDGET_MS: f64 = 3_600_000.0;

/// One end of a range: a number, or the value of another parameter.
#[derive(Debug, Clone, Copy)]
enum End {
    At(f64),
    Field(&'static str),
}

/// The values a numeric parameter may take: between `lo` and `hi`, each
/// end included or not. Checked by [`Params::validate`] and exported with
/// the parameter list ([`Field::range`]), so the ranges are written once.
#[derive(Debug, Clone, Copy)]
struct Range {
    lo: End,
    lo_included: bool,
    hi: End,
    hi_included: bool,
}

const fn closed(lo: f64, hi: f64) -> Range {
    Range {
        lo: End::At(lo),
        lo_included: true,
        hi: End::At(hi),
        hi_included: true,
    }
}

const fn above(lo: f64, hi: End) -> Range {
    Range {
        lo: End::At(lo),
        lo_included: false,
        hi,
        hi_included: true,
    }
}

const fn count(lo: f64, hi: End) -> Range {
    Range {
        lo: End::At(lo),
        lo_included: true,
        hi,
        hi_included: true,
    }
}

/// A dotted field's value in the TOML form of the parameters.
fn value_of(table: &toml::Table, field: &str) -> Option<f64> {
    let v = match field.split_once('.') {
        Some((t, k)) => table.get(t)?.as_table()?.get(k)?,
        None => table.get(field)?,
    };
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}

impl Range {
    fn end(end: End, table: &toml::Table) -> f64 {
        match end {
            End::At(v) => v,
            End::Field(f) => value_of(table, f).unwrap_or(f64::NAN),
        }
    }

    /// The range as people write it: `[0, 1]`, `(0, r_rrt_m]`.
    fn text(&self) -> String {
        let end = |e: End| match e {
            End::At(v) => format!("{v}"),
            End::Field(f) => f.to_owned(),
        };
        format!(
            "{}{}, {}{}",
            if self.lo_included { "[" } else { "(" },
            end(self.lo),
            end(self.hi),
            if self.hi_included { "]" } else { ")" }
        )
    }

    fn check(&self, field: &str, table: &toml::Table) -> Result<(), ParamError> {
        let v = value_of(table, field).unwrap_or(f64::NAN);
        if !v.is_finite() {
            return Err(ParamError::new(
                field,
                format!("must be a finite number, got {v}"),
            ));
        }
        let (lo, hi) = (Self::end(self.lo, table), Self::end(self.hi, table));
        let above_lo = if self.lo_included { v >= lo } else { v > lo };
        let below_hi = if self.hi_included { v <= hi } else { v < hi };
        if above_lo && below_hi {
            return Ok(());
        }
        let (open, close) = (
            if self.lo_included { "[" } else { "(" },
            if self.hi_included { "]" } else { ")" },
        );
        // A bound set by another field is named with its value:
        // "[1, num_candidates = 200]".
        let end = |e: End, value: f64| match e {
            End::At(_) => format!("{value}"),
            End::Field(f) => format!("{f} = {value}"),
        };
        Err(ParamError::new(
            field,
            format!(
                "must lie in {open}{}, {}{close}, got {v}",
                end(self.lo, lo),
                end(self.hi, hi)
            ),
        ))
    }

    /// The lower (or upper) end with field-set ends replaced by that
    /// field's own widest end on the same side.
    fn widest(&self, upper: bool) -> f64 {
        match if upper { self.hi } else { self.lo } {
            End::At(v) => v,
            End::Field(f) => RANGES
                .iter()
                .find(|(name, _)| *name == f)
                .map_or(f64::NAN, |(_, r)| r.widest(upper)),
        }
    }

    /// The other field a bound of this range is set by, if any.
    fn related(&self) -> Option<&'static str> {
        [self.lo, self.hi].into_iter().find_map(|e| match e {
            End::Field(f) => Some(f),
            End::At(_) => None,
        })
    }
}

/// Every numeric parameter's range, in the order they are checked. The
/// ranges follow from what the planner can do with a value (see
/// [`Params::validate`]).
const RANGES: &[(&str, Range)] = &[
    ("p_l", closed(0.0, 1.0)),
    ("p_h", closed(0.0, 1.0)),
    (
        "c_n",
        count(0.0, End::At(crate::footprint::MAX_FOOTPRINT_CELLS as f64)),
    ),
    ("d_hyp", count(0.0, End::At(MAX_D_HYP as f64))),
    ("num_hypotheses", count(2.0, End::At(MAX_HYPOTHESES as f64))),
    ("mask_protect_radius_m", closed(0.0, MAX_LENGTH_M)),
    ("num_candidates", count(1.0, End::At(MAX_TREE_NODES as f64))),
    ("r_rrt_m", above(0.0, End::At(MAX_LENGTH_M))),
    (
        "rrt_tries_per_node",
        count(1.0, End::At(MAX_TRIES_PER_NODE as f64)),
    ),
    ("n_rel", count(1.0, End::Field("num_candidates"))),
    (
        "relink_max_nodes",
        count(1.0, End::At(MAX_TREE_NODES as f64)),
    ),
    ("relink_tolerance_m", above(0.0, End::Field("r_rrt_m"))),
    ("alpha", closed(0.0, 1.0)),
    ("beta", closed(0.0, MAX_BETA)),
    ("gamma", closed(0.0, 1.0)),
    ("footprint_radius_m", closed(0.0, MAX_FOOTPRINT_M)),
    (
        "camera.hfov_deg",
        Range {
            lo: End::At(0.0),
            lo_included: false,
            hi: End::At(180.0),
            hi_included: false,
        },
    ),
    ("camera.width_px", count(1.0, End::At(MAX_PIXELS as f64))),
    ("camera.height_px", count(1.0, End::At(MAX_PIXELS as f64))),
    ("camera.height_m", closed(0.0, MAX_LENGTH_M)),
    ("camera.range_m", above(0.0, End::At(MAX_LENGTH_M))),
    ("primitives.length_m", above(0.0, End::Field("r_rrt_m"))),
    (
        "primitives.turn_radius_m",
        above(0.0, End::At(MAX_LENGTH_M)),
    ),
    ("primitives.turn_in_place_deg", closed(0.0, 180.0)),
    ("goal_tolerance_m", closed(0.0, MAX_LENGTH_M)),
    (
        "nbv_position_tolerance_m",
        above(0.0, End::At(MAX_LENGTH_M)),
    ),
    ("nbv_yaw_tolerance_deg", closed(0.0, 180.0)),
    ("nbv_max_calls", count(1.0, End::At(u32::MAX as f64))),
    ("baseline_threshold", closed(0.0, 1.0)),
    ("opt_resolve_range_m", above(0.0, End::At(MAX_LENGTH_M))),
    ("unresolved_looks", count(1.0, End::At(u32::MAX as f64))),
    ("time_budget_ms", closed(0.0, MAX_BUDGET_MS)),
    ("plan_clearance_m", closed(0.0, MAX_CLEARANCE_M)),
];

/// The dotted key (`camera.width_px`) of the `key = value` line holding
/// byte `at` of a TOML document: what a TOML error points into.
fn toml_key_at(text: &str, at: usize) -> Option<String> {
    let start = text.get(..at)?.rfind('\n').map_or(0, |i| i + 1);
    let line = text[start..].lines().next()?;
    let key = line.split('=').next()?.trim().trim_matches('"');
    let table = text[..start]
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('[') && l.ends_with(']'))
        .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim());
    if key.is_empty() || key.starts_with('[') {
        return table.map(str::to_owned);
    }
    Some(match table {
        Some(t) => format!("{t}.{key}"),
        None => key.to_owned(),
    })
}

impl Params {
    /// Checks every field; the error names the first offending one, its
    /// value and its valid range.
    ///
    /// The ranges follow from what the planner can do with a value, so that
    /// no valid configuration can hang, abort or exhaust a planning call
    /// (docs/DESIGN.md §22):
    /// * sizes that set how much work a call does (`num_candidates`,
    ///   `rrt_tries_per_node`, `relink_max_nodes`) have a ceiling far above
    ///   any useful value, and `time_budget_ms` bounds the time they take;
    /// * lengths the work scales with (`r_rrt_m`, the primitives) are
    ///   clipped to the map where they are used, and the footprint is
    ///   checked against the map's resolution when a call starts
    ///   ([`crate::footprint::MAX_FOOTPRINT_CELLS`]);
    /// * `d_hyp` is bounded by the largest grid's Manhattan diameter, and
    ///   `c_n` by the cells one footprint can hold: beyond both, a larger
    ///   value changes nothing.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.first_violation().map_or(Ok(()), |(e, _)| Err(e))
    }

    /// The first field out of its range, in the order of [`RANGES`] (a
    /// field that bounds another comes first), and the other field its
    /// bound depends on, if any.
    fn first_violation(&self) -> Option<(ParamError, Option<&'static str>)> {
        // The ranges are read off the TOML form; the seed, which has none,
        // is left out of it (TOML integers stop at 2^63, seeds do not).
        let unseeded = Params {
            seed: 0,
            ..self.clone()
        };
        let table = match toml::Table::try_from(&unseeded) {
            Ok(t) => t,
            Err(e) => return Some((ParamError::new("<toml>", e.to_string()), None)),
        };
        for (field, range) in RANGES {
            if let Err(e) = range.check(field, &table) {
                return Some((e, range.related()));
            }
            // Where p_h has just been checked: the classes need p_l < p_h.
            if *field == "p_h" && self.p_l >= self.p_h {
                let e = ParamError::new(
                    "p_l",
                    format!("must be below p_h ({}), got {}", self.p_h, self.p_l),
                );
                return Some((e, Some("p_h")));
            }
        }
        None
    }

    /// Parses a TOML document (any subset of the fields; the rest keep the
    /// paper's defaults) and validates the result.
    pub fn from_toml(text: &str) -> Result<Self, ParamError> {
        let p: Params = toml::from_str(text).map_err(|e| ParamError {
            field: e
                .span()
                .and_then(|span| toml_key_at(text, span.start))
                .unwrap_or_else(|| "<toml>".to_owned()),
            reason: e.message().trim().replace('\n', " "),
        })?;
        p.validate()?;
        Ok(p)
    }

    /// The same parameters as a TOML document.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }

    /// Every parameter, sorted by name, with its kind and the paper's
    /// default as TOML text: the one list the C ABI exports, from which the
    /// plugin reads its ROS parameters and against which the shipped YAML
    /// is checked. Derived from the struct itself (its TOML form), so a new
    /// field appears here without being listed anywhere else.
    pub fn fields() -> Vec<Field> {
        let table = toml::Table::try_from(Params::default()).unwrap_or_default();
        let mut out = Vec::new();
        collect_fields(&table, "", &mut out);
        out
    }

    /// The value of field `name` (dotted, as [`Params::fields`] spells it);
    /// the seed as an integer, or as decimal digits beyond `i64`.
    pub fn value(&self, name: &str) -> Option<ParamValue> {
        if name == "seed" {
            return Some(i64::try_from(self.seed).map_or_else(
                |_| ParamValue::String(self.seed.to_string()),
                ParamValue::Integer,
            ));
        }
        let table = toml::Table::try_from(Params {
            seed: 0,
            ..self.clone()
        })
        .ok()?;
        let v = match name.split_once('.') {
            Some((t, k)) => table.get(t)?.as_table()?.get(k)?.clone(),
            None => table.get(name)?.clone(),
        };
        match v {
            toml::Value::Float(x) => Some(ParamValue::Number(x)),
            toml::Value::Integer(i) => Some(ParamValue::Integer(i)),
            toml::Value::Boolean(b) => Some(ParamValue::Boolean(b)),
            toml::Value::String(t) => Some(ParamValue::String(t)),
            _ => None,
        }
    }

    /// Heading tolerance at the NBV pose (rad).
    pub fn nbv_yaw_tolerance_rad(&self) -> f64 {
        self.nbv_yaw_tolerance_deg * PI / 180.0
    }
}

/// The time budget (ms) the ROS plugins give a call when `time_budget_ms`
/// is not set: move_base and Move Base Flex hold the costmap lock while a
/// planner runs, so a call there must end quickly. The core's own default
/// is no budget, so that the paper's experiments are reproducible.
pub const PLUGIN_TIME_BUDGET_MS: f64 = 100.0;

/// A parameter's value as a caller holds it (the ROS parameter server's
/// types).
#[derive(Debug, Clone, PartialEq)]
pub enum ParamValue {
    /// A floating-point number.
    Number(f64),
    /// An integer.
    Integer(i64),
    /// `true` or `false`.
    Boolean(bool),
    /// A string (for `variant`, and for a seed beyond `i64`).
    String(String),
}

impl ParamValue {
    /// The value as TOML for a field of `kind`, or why it does not fit.
    fn to_toml(&self, kind: FieldKind) -> Result<toml::Value, String> {
        match (kind, self) {
            (FieldKind::Number, ParamValue::Number(v)) if v.is_finite() => {
                Ok(toml::Value::Float(*v))
            }
            (FieldKind::Number, ParamValue::Number(v)) => {
                Err(format!("must be a finite number, got {v}"))
            }
            // A number written without a decimal point is still a number.
            (FieldKind::Number, ParamValue::Integer(i)) => Ok(toml::Value::Float(*i as f64)),
            (FieldKind::Integer, ParamValue::Integer(i)) => Ok(toml::Value::Integer(*i)),
            (FieldKind::Boolean, ParamValue::Boolean(b)) => Ok(toml::Value::Boolean(*b)),
            (FieldKind::String, ParamValue::String(t)) => Ok(toml::Value::String(t.clone())),
            (kind, v) => Err(format!("must be {}, got {v:?}", kind.article())),
        }
    }
}

impl FieldKind {
    /// "a number", "an integer", ...: for messages.
    pub fn article(self) -> &'static str {
        match self {
            FieldKind::Number => "a number",
            FieldKind::Integer => "an integer",
            FieldKind::Boolean => "true or false",
            FieldKind::String => "a string",
        }
    }
}

/// Parameters set by name on top of the paper's defaults, as a caller
/// collects them (the plugin from the parameter server, a
/// reconfiguration), then checked together by [`ParamSet::resolve`].
/// Names are the fields' (`camera.range_m`; `camera/range_m` as on the
/// parameter server); a name set twice keeps the last value.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ParamSet {
    entries: Vec<(String, ParamValue)>,
}

impl ParamSet {
    /// An empty set: the paper's parameters.
    pub fn new() -> Self {
        Self::default()
    }

    /// Sets `name`. An unknown name or a value of the wrong type is
    /// refused at once (and nothing changes); ranges are checked by
    /// [`ParamSet::resolve`], where they can depend on other fields.
    pub fn set(&mut self, name: &str, value: ParamValue) -> Result<(), ParamError> {
        let name = name.replace('/', ".");
        if name == "seed" {
            seed_of(&value).map_err(|reason| ParamError::new("seed", reason))?;
        } else {
            let field = Params::fields()
                .into_iter()
                .find(|f| f.name == name)
                .ok_or_else(|| ParamError::new(&name, "is not a parameter"))?;
            value
                .to_toml(field.kind)
                .map_err(|reason| ParamError::new(&name, reason))?;
        }
        self.entries.retain(|(n, _)| *n != name);
        self.entries.push((name, value));
        Ok(())
    }

    /// The names set, in the order they were set.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.entries.iter().map(|(n, _)| n.as_str())
    }

    /// The parameters: the defaults with every entry applied that is
    /// valid together with the others, and each entry left out with the
    /// reason. An entry is left out when its own value is out of range, or
    /// when it sets the bound another field's value breaks and that field
    /// was not set (p_h below the default p_l); one entry at a time, in
    /// the order of the ranges, so that a value refused as a bound does not
    /// take down the values it would have bounded (num_candidates 0 with
    /// n_rel 5: only num_candidates is refused).
    pub fn resolve(&self) -> (Params, Vec<ParamError>) {
        let mut active: Vec<&(String, ParamValue)> = self.entries.iter().collect();
        let mut problems = Vec::new();
        loop {
            let params = match Self::build(&active) {
                Ok(p) => p,
                Err((index, e)) => {
                    active.remove(index);
                    problems.push(e);
                    continue;
                }
            };
            let Some((e, related)) = params.first_violation() else {
                return (params, problems);
            };
            let set = |name: &str| active.iter().position(|(n, _)| n == name);
            let Some(index) = set(&e.field).or_else(|| related.and_then(set)) else {
                // Out of range with nothing set to blame: cannot happen for
                // the defaults, which are valid; refuse everything rather
                // than hand back invalid parameters.
                problems.extend(
                    active
                        .iter()
                        .map(|(n, _)| ParamError::new(n, e.to_string())),
                );
                return (Params::default(), problems);
            };
            let (name, _) = active.remove(index);
            problems.push(if *name == e.field {
                e
            } else {
                ParamError::new(
                    name,
                    format!("conflicts with `{}`, which {}", e.field, e.reason),
                )
            });
        }
    }

    /// The defaults with `entries` applied, or the index of the first entry
    /// that cannot be (a string no variant is called) and why.
    fn build(entries: &[&(String, ParamValue)]) -> Result<Params, (usize, ParamError)> {
        Self::apply(entries).map_err(|reason| {
            // Each entry alone: the one serde refuses is named.
            let index = entries
                .iter()
                .position(|entry| Self::apply(&[entry]).is_err())
                .unwrap_or(0);
            let name = entries.get(index).map_or("<toml>", |(n, _)| n.as_str());
            (index, ParamError::new(name, reason))
        })
    }

    fn apply(entries: &[&(String, ParamValue)]) -> Result<Params, String> {
        let fields = Params::fields();
        let mut table = toml::Table::try_from(Params {
            seed: 0,
            ..Params::default()
        })
        .map_err(|e| e.to_string())?;
        let mut seed = Params::default().seed;
        for (name, value) in entries {
            if name == "seed" {
                seed = seed_of(value)?;
                continue;
            }
            let kind = fields
                .iter()
                .find(|f| f.name == *name)
                .map(|f| f.kind)
                .ok_or_else(|| format!("`{name}` is not a parameter"))?;
            let v = value.to_toml(kind)?;
            match name.split_once('.') {
                Some((t, k)) => {
                    if let Some(toml::Value::Table(sub)) = table.get_mut(t) {
                        sub.insert(k.to_owned(), v);
                    }
                }
                None => {
                    table.insert(name.clone(), v);
                }
            }
        }
        let p: Params = table
            .try_into()
            .map_err(|e: toml::de::Error| e.message().trim().replace('\n', " "))?;
        Ok(Params { seed, ..p })
    }
}

/// A seed from an integer >= 0 or a string of digits (the whole u64 range).
fn seed_of(value: &ParamValue) -> Result<u64, String> {
    match value {
        ParamValue::Integer(i) => u64::try_from(*i).map_err(|_| format!("must be >= 0, got {i}")),
        ParamValue::String(t) => t
            .trim()
            .parse::<u64>()
            .map_err(|_| format!("must be an integer in [0, 2^64), got {t:?}")),
        v => Err(format!("must be an integer, got {v:?}")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn set(pairs: &[(&str, ParamValue)]) -> (Params, Vec<ParamError>) {
        let mut s = ParamSet::new();
        for (name, value) in pairs {
            s.set(name, value.clone()).unwrap();
        }
        s.resolve()
    }

    #[test]
    fn a_set_is_checked_as_a_whole() {
        use ParamValue::*;
        // Each value valid only with the other.
        let (p, problems) = set(&[
            ("num_candidates", Integer(500)),
            ("n_rel", Integer(300)),
            ("r_rrt_m", Number(8.0)),
            ("relink_tolerance_m", Number(6.0)),
            ("alpha", Number(0.7)),
        ]);
        assert!(problems.is_empty(), "{problems:?}");
        assert_eq!((p.num_candidates, p.n_rel, p.alpha), (500, 300, 0.7));
        assert_eq!((p.r_rrt_m, p.relink_tolerance_m), (8.0, 6.0));
        // n_rel alone breaks the default num_candidates: refused, the bound
        // named; everything else applied.
        let (p, problems) = set(&[
            ("n_rel", Integer(300)),
            ("alpha", Number(0.7)),
            ("camera/range_m", Integer(5)),
        ]);
        assert_eq!(problems.len(), 1, "{problems:?}");
        assert_eq!(problems[0].field, "n_rel");
        assert!(
            problems[0].reason.contains("num_candidates = 200"),
            "{}",
            problems[0]
        );
        assert_eq!(p.n_rel, Params::default().n_rel);
        assert_eq!((p.alpha, p.camera.range_m), (0.7, 5.0));
        // A bound refused does not take down the values it bounds.
        let (p, problems) = set(&[("num_candidates", Integer(0)), ("n_rel", Integer(5))]);
        assert_eq!(problems.len(), 1, "{problems:?}");
        assert_eq!(problems[0].field, "num_candidates");
        assert_eq!(p.n_rel, 5);
        // The one set is blamed for a relation with a default.
        let (p, problems) = set(&[("p_h", Number(0.1))]);
        assert_eq!(problems.len(), 1, "{problems:?}");
        assert_eq!(problems[0].field, "p_h");
        assert!(problems[0].reason.contains("p_l"), "{}", problems[0]);
        assert_eq!(p, Params::default());
        // A string that names no variant; a seed beyond i64.
        let (p, problems) = set(&[
            ("variant", String("fastest".into())),
            ("seed", String(u64::MAX.to_string())),
        ]);
        assert_eq!(problems.len(), 1, "{problems:?}");
        assert_eq!(problems[0].field, "variant");
        assert_eq!((p.variant, p.seed), (Variant::Paper, u64::MAX));
        // Unknown names and wrong types are refused when set.
        let mut s = ParamSet::new();
        assert_eq!(s.set("alpah", Number(0.5)).unwrap_err().field, "alpah");
        assert!(s
            .set("c_n", Number(2.5))
            .unwrap_err()
            .reason
            .contains("an integer"));
        assert!(s.set("alpha", Number(f64::NAN)).is_err());
        assert!(s.set("seed", Integer(-1)).is_err());
        assert_eq!(s.names().count(), 0);
        // Values read back by name, the seed whole.
        assert_eq!(p.value("camera.range_m"), Some(Number(7.0)));
        assert_eq!(p.value("seed"), Some(String(u64::MAX.to_string())));
        assert_eq!(p.value("variant"), Some(String("paper".into())));
        assert_eq!(p.value("nope"), None);
    }

    #[test]
    fn any_seed_is_valid() {
        let p = Params {
            seed: u64::MAX,
            ..Params::default()
        };
        assert_eq!(p.validate(), Ok(()));
    }

    #[test]
    fn the_field_list_is_the_struct() {
        let fields = Params::fields();
        let get = |n: &str| fields.iter().find(|f| f.name == n).cloned().unwrap();
        assert_eq!(get("p_l").kind, FieldKind::Number);
        assert_eq!(get("p_l").default, "0.18");
        assert_eq!(get("c_n").kind, FieldKind::Integer);
        assert_eq!(get("nbv_reached_driving").kind, FieldKind::Boolean);
        assert_eq!(get("variant").default, "\"paper\"");
        assert_eq!(get("camera.range_m").default, "7.0");
        assert_eq!(get("primitives.turn_in_place_deg").kind, FieldKind::Number);
        // Every field, set to its default by name, reads back as the defaults.
        let mut top = String::new();
        let mut tables: std::collections::BTreeMap<&str, String> = Default::default();
        for f in &fields {
            match f.name.split_once('.') {
                Some((t, k)) => *tables.entry(t).or_default() += &format!("{k} = {}\n", f.default),
                None => top += &format!("{} = {}\n", f.name, f.default),
            }
        }
        for (t, body) in tables {
            top += &format!("[{t}]\n{body}");
        }
        assert_eq!(Params::from_toml(&top).unwrap(), Params::default());
        // Each has its one-line doc; each number its range, as validate
        // checks it.
        assert!(fields.iter().all(|f| !f.doc.is_empty()), "{fields:?}");
        assert_eq!(get("p_l").range.as_deref(), Some("[0, 1]"));
        assert_eq!(get("n_rel").range.as_deref(), Some("[1, num_candidates]"));
        assert_eq!(get("n_rel").bounds, Some((1.0, MAX_TREE_NODES as f64)));
        assert_eq!(get("alpha").bounds, Some((0.0, 1.0)));
        assert_eq!(get("variant").bounds, None);
        assert_eq!(
            get("relink_tolerance_m").range.as_deref(),
            Some("(0, r_rrt_m]")
        );
        assert!(get("variant").range.is_none());
        for f in &fields {
            let numeric = matches!(f.kind, FieldKind::Number | FieldKind::Integer);
            assert_eq!(f.range.is_some(), numeric && f.name != "seed", "{}", f.name);
        }
        assert!(
            get("p_l").doc.starts_with("p_l in the paper"),
            "{}",
            get("p_l").doc
        );
        // And the list has every leaf of the TOML form, once.
        let leaves = Params::default()
            .to_toml()
            .lines()
            .filter(|l| l.contains(" = "))
            .count();
        assert_eq!(fields.len(), leaves);
    }

    #[test]
    fn defaults_are_the_papers_and_valid() {
        let p = Params::default();
        p.validate().unwrap();
        assert_eq!((p.p_l, p.p_h, p.c_n, p.d_hyp), (0.18, 0.75, 2, 4));
        assert_eq!((p.num_candidates, p.r_rrt_m, p.n_rel), (200, 4.0, 7));
        assert_eq!((p.alpha, p.beta, p.gamma), (0.5, 2.0, 0.05));
        assert_eq!(p.baseline_threshold, 0.3);
        assert_eq!((p.camera.width_px, p.camera.height_px), (672, 376));
    }

    #[test]
    fn vertical_fov_follows_from_the_image_shape() {
        let c = CameraParams::default();
        // tan(53.5°) · 376 / 672 = 0.756 → 37.1°
        assert!((c.half_vfov_rad().to_degrees() - 37.1).abs() < 0.1);
    }

    #[test]
    fn validation_names_the_field() {
        let p = Params {
            p_l: 0.8,
            ..Params::default()
        };
        assert_eq!(p.validate().unwrap_err().field, "p_l");
        let p = Params {
            alpha: f64::NAN,
            ..Params::default()
        };
        assert_eq!(p.validate().unwrap_err().field, "alpha");
        let mut p = Params::default();
        p.camera.hfov_deg = 200.0;
        assert_eq!(p.validate().unwrap_err().field, "camera.hfov_deg");
        let p = Params {
            n_rel: 0,
            ..Params::default()
        };
        assert_eq!(p.validate().unwrap_err().field, "n_rel");
    }

    #[test]
    fn toml_round_trip_partial_and_unknown_keys() {
        let p = Params::from_toml("alpha = 0.7\n[camera]\nrange_m = 5.0\n").unwrap();
        assert_eq!(p.alpha, 0.7);
        assert_eq!(p.camera.range_m, 5.0);
        assert_eq!(p.beta, 2.0);
        let back = Params::from_toml(&p.to_toml()).unwrap();
        assert_eq!(back, p);
        let e = Params::from_toml("alpah = 0.7\n").unwrap_err();
        assert!(e.to_string().contains("alpah"), "{e}");
        let e = Params::from_toml("gamma = 2.0\n").unwrap_err();
        assert_eq!(e.field, "gamma");
    }

    #[test]
    fn toml_type_errors_name_the_field_not_the_value() {
        let e = Params::from_toml("alpha = 0.5\nc_n = -1\n").unwrap_err();
        assert_eq!(e.field, "c_n", "{e}");
        let e = Params::from_toml("[camera]\nwidth_px = \"wide\"\n").unwrap_err();
        assert_eq!(e.field, "camera.width_px", "{e}");
        let e = Params::from_toml("[primitives]\nlength_m = 0.5\nbogus = 1\n").unwrap_err();
        assert!(e.field.contains("bogus"), "{e}");
    }

    #[test]
    fn values_that_would_hang_or_exhaust_a_call_are_rejected_with_their_range() {
        let cases: Vec<(&str, Params)> = vec![
            (
                "time_budget_ms",
                Params {
                    time_budget_ms: 1e22,
                    ..Params::default()
                },
            ),
            (
                "r_rrt_m",
                Params {
                    r_rrt_m: 1e5,
                    ..Params::default()
                },
            ),
            (
                "r_rrt_m",
                Params {
                    r_rrt_m: 1e9,
                    ..Params::default()
                },
            ),
            (
                "d_hyp",
                Params {
                    d_hyp: 4_000_000_000,
                    ..Params::default()
                },
            ),
            (
                "relink_max_nodes",
                Params {
                    relink_max_nodes: 4_000_000_000,
                    ..Params::default()
                },
            ),
            (
                "num_candidates",
                Params {
                    num_candidates: 100_001,
                    ..Params::default()
                },
            ),
            (
                "footprint_radius_m",
                Params {
                    footprint_radius_m: 10.5,
                    ..Params::default()
                },
            ),
            (
                "n_rel",
                Params {
                    n_rel: 300,
                    ..Params::default()
                },
            ),
        ];
        for (field, p) in cases {
            let e = p.validate().unwrap_err();
            assert_eq!(e.field, field, "{e}");
            assert!(e.reason.contains("must lie in"), "{e}");
        }
        // The edges of the ranges are valid.
        Params {
            num_candidates: 100_000,
            relink_max_nodes: 100_000,
            d_hyp: 65_536,
            r_rrt_m: 1000.0,
            time_budget_ms: 3_600_000.0,
            footprint_radius_m: 10.0,
            ..Params::default()
        }
        .validate()
        .unwrap();
    }
}
