//! The planner's parameters: one typed struct, the paper's names in the doc
//! comments, the paper's values (Sec. V-C, "NBV Planner Implementation") as
//! defaults, and one function that validates them.
//!
//! The same field names are used in TOML files (`--params FILE.toml`), in the
//! ROS parameter server (`~/NBVPlanner/<name>`) and in the C ABI. Unknown keys
//! are errors, so a misspelt parameter never silently falls back to its default.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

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
    /// Radius of the footprint c(p) (m): cells whose centres lie within it.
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
    /// Wall-clock budget of a whole planning call (ms); 0 for none. The
    /// candidate RRT stops at half of it, the objective at three quarters,
    /// relinking at the end, and the reason says what was cut short; a call
    /// that runs out before its footprint dilations or first hypothesis are
    /// done fails with [`crate::PlanError::TimeBudget`] (see
    /// [`crate::budget`]). move_base holds its costmap lock during
    /// `makePlan`, so the plugin sets one; results are reproducible only
    /// while the budget does not bite.
    pub time_budget_ms: f64,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            p_l: 0.18,
            p_h: 0.75,
            c_n: 2,
            d_hyp: 4,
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
            time_budget_ms: 0.0,
        }
    }
}

fn finite(field: &str, v: f64) -> Result<f64, ParamError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ParamError::new(
            field,
            format!("must be a finite number, got {v}"),
        ))
    }
}

fn in_closed(field: &str, v: f64, lo: f64, hi: f64) -> Result<(), ParamError> {
    if (lo..=hi).contains(&finite(field, v)?) {
        Ok(())
    } else {
        Err(ParamError::new(
            field,
            format!("must lie in [{lo}, {hi}], got {v}"),
        ))
    }
}

fn in_open_closed(field: &str, v: f64, lo: f64, hi: f64) -> Result<(), ParamError> {
    if finite(field, v)? > lo && v <= hi {
        Ok(())
    } else {
        Err(ParamError::new(
            field,
            format!("must lie in ({lo}, {hi}], got {v}"),
        ))
    }
}

fn in_open(field: &str, v: f64, lo: f64, hi: f64) -> Result<(), ParamError> {
    if finite(field, v)? > lo && v < hi {
        Ok(())
    } else {
        Err(ParamError::new(
            field,
            format!("must lie in ({lo}, {hi}), got {v}"),
        ))
    }
}

fn count_in(field: &str, v: u32, lo: u32, hi: u32) -> Result<(), ParamError> {
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(ParamError::new(
            field,
            format!("must lie in [{lo}, {hi}], got {v}"),
        ))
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
/// Largest tree (nodes): 500 times the paper's 200 candidates.
const MAX_TREE_NODES: u32 = 100_000;
/// Largest number of extension attempts per requested node.
const MAX_TRIES_PER_NODE: u32 = 1000;
/// Rank weights are 1/k^β with k ∈ {1, 2}; beyond 64, 2^−β is already
/// below 10^−19 of the first hypothesis' weight.
const MAX_BETA: f64 = 64.0;
/// Largest image side (pixels); only the aspect ratio is used.
const MAX_PIXELS: u32 = 1 << 16;
/// Largest time budget (ms): one hour. A call that may take longer is
/// not bounded in any useful sense (0 means no budget).
const MAX_BUDGET_MS: f64 = 3_600_000.0;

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
        in_closed("p_l", self.p_l, 0.0, 1.0)?;
        in_closed("p_h", self.p_h, 0.0, 1.0)?;
        if self.p_l >= self.p_h {
            return Err(ParamError::new(
                "p_l",
                format!("must be below p_h ({}), got {}", self.p_h, self.p_l),
            ));
        }
        count_in(
            "c_n",
            self.c_n,
            0,
            crate::footprint::MAX_FOOTPRINT_CELLS as u32,
        )?;
        count_in("d_hyp", self.d_hyp, 0, MAX_D_HYP)?;
        in_closed(
            "mask_protect_radius_m",
            self.mask_protect_radius_m,
            0.0,
            MAX_LENGTH_M,
        )?;
        count_in("num_candidates", self.num_candidates, 1, MAX_TREE_NODES)?;
        in_open_closed("r_rrt_m", self.r_rrt_m, 0.0, MAX_LENGTH_M)?;
        count_in(
            "rrt_tries_per_node",
            self.rrt_tries_per_node,
            1,
            MAX_TRIES_PER_NODE,
        )?;
        count_in("n_rel", self.n_rel, 1, self.num_candidates)?;
        count_in("relink_max_nodes", self.relink_max_nodes, 1, MAX_TREE_NODES)?;
        in_open_closed(
            "relink_tolerance_m",
            self.relink_tolerance_m,
            0.0,
            self.r_rrt_m,
        )?;
        in_closed("alpha", self.alpha, 0.0, 1.0)?;
        in_closed("beta", self.beta, 0.0, MAX_BETA)?;
        in_closed("gamma", self.gamma, 0.0, 1.0)?;
        in_closed(
            "footprint_radius_m",
            self.footprint_radius_m,
            0.0,
            MAX_FOOTPRINT_M,
        )?;
        let c = &self.camera;
        in_open("camera.hfov_deg", c.hfov_deg, 0.0, 180.0)?;
        count_in("camera.width_px", c.width_px, 1, MAX_PIXELS)?;
        count_in("camera.height_px", c.height_px, 1, MAX_PIXELS)?;
        in_closed("camera.height_m", c.height_m, 0.0, MAX_LENGTH_M)?;
        in_open_closed("camera.range_m", c.range_m, 0.0, MAX_LENGTH_M)?;
        let m = &self.primitives;
        in_open_closed("primitives.length_m", m.length_m, 0.0, self.r_rrt_m)?;
        in_open_closed(
            "primitives.turn_radius_m",
            m.turn_radius_m,
            0.0,
            MAX_LENGTH_M,
        )?;
        in_closed(
            "primitives.turn_in_place_deg",
            m.turn_in_place_deg,
            0.0,
            180.0,
        )?;
        in_closed("goal_tolerance_m", self.goal_tolerance_m, 0.0, MAX_LENGTH_M)?;
        in_open_closed(
            "nbv_position_tolerance_m",
            self.nbv_position_tolerance_m,
            0.0,
            MAX_LENGTH_M,
        )?;
        in_closed(
            "nbv_yaw_tolerance_deg",
            self.nbv_yaw_tolerance_deg,
            0.0,
            180.0,
        )?;
        count_in("nbv_max_calls", self.nbv_max_calls, 1, u32::MAX)?;
        in_closed("baseline_threshold", self.baseline_threshold, 0.0, 1.0)?;
        in_open_closed(
            "opt_resolve_range_m",
            self.opt_resolve_range_m,
            0.0,
            MAX_LENGTH_M,
        )?;
        in_closed("time_budget_ms", self.time_budget_ms, 0.0, MAX_BUDGET_MS)?;
        Ok(())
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

    /// Heading tolerance at the NBV pose (rad).
    pub fn nbv_yaw_tolerance_rad(&self) -> f64 {
        self.nbv_yaw_tolerance_deg * PI / 180.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
