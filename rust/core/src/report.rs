//! What each planning call returns besides the plan: everything a person
//! (or rviz) needs to judge the decision.

use crate::cells::CellClass;
use crate::geometry::Pose2;
use crate::hypotheses::Hypothesis;
use crate::map::GridGeometry;
use crate::objective::Score;
use crate::stage1::Candidate;
use serde::ser::{Serialize, Serializer};
use std::sync::Arc;

/// The three stages of Sec. IV.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Stage {
    /// Stage 1: hypotheses and NBV generation.
    Hypotheses = 1,
    /// Stage 2: navigation to the NBV pose, hypothesis commitment.
    NavigateToNbv = 2,
    /// Stage 3: hypothesis following and replanning.
    Replanning = 3,
}

impl Serialize for Stage {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_u8(*self as u8)
    }
}

impl Stage {
    /// The stage's number in the paper (1, 2, 3).
    pub fn number(self) -> u8 {
        self as u8
    }
}

/// A hypothesis as reported.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct HypothesisReport {
    /// Travelled distance (m).
    pub length_m: f64,
    /// U cells in its footprints.
    pub unknown_cells: usize,
    /// N cells in its footprints.
    pub uncertain_cells: usize,
    /// Its poses.
    pub poses: Vec<Pose2>,
}

impl From<&Hypothesis> for HypothesisReport {
    fn from(h: &Hypothesis) -> Self {
        Self {
            length_m: h.length_m,
            unknown_cells: h.unknown_cells,
            uncertain_cells: h.uncertain_cells,
            poses: h.poses.clone(),
        }
    }
}

/// A scored candidate NBV pose.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CandidateReport {
    /// The candidate pose.
    pub pose: Pose2,
    /// J (Eq. 1).
    pub j: f64,
    /// J_H (Eq. 4), raw.
    pub j_h: f64,
    /// J_d (Eq. 5), raw.
    pub j_d: f64,
}

impl From<&Candidate> for CandidateReport {
    fn from(c: &Candidate) -> Self {
        Self {
            pose: c.pose,
            j: c.score.j,
            j_h: c.score.j_h,
            j_d: c.score.j_d,
        }
    }
}

/// The chosen NBV pose.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct NbvReport {
    /// The NBV pose.
    pub pose: Pose2,
    /// Its score.
    pub score: Score,
    /// Rank of the chosen candidate by J (0 = best; higher when better
    /// candidates failed to relink).
    pub rank: usize,
    /// The common segment from the robot to the NBV pose.
    pub segment: Vec<Pose2>,
    /// nbv-opt: what the look is worth (None for the paper's planner).
    pub worth: Option<crate::worth::Worth>,
}

/// The classified grid the call planned on.
#[derive(Debug, Clone, PartialEq)]
pub struct CellsReport {
    /// The grid's geometry.
    pub geometry: GridGeometry,
    /// Shared with the planning call's snapshot, not copied.
    pub classes: Arc<Vec<CellClass>>,
}

impl Serialize for CellsReport {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let letters: String = self.classes.iter().map(|c| c.letter()).collect();
        let mut st = s.serialize_struct("CellsReport", 2)?;
        st.serialize_field("geometry", &self.geometry)?;
        st.serialize_field("classes", &letters)?;
        st.end()
    }
}

/// Wall-clock time of each step of the call (ms; zero when not run).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct Timings {
    /// Classifying the map and the footprint dilations.
    pub snapshot_ms: f64,
    /// The hypotheses.
    pub hypotheses_ms: f64,
    /// The candidate RRT.
    pub rrt_ms: f64,
    /// Scoring the candidates.
    pub objective_ms: f64,
    /// Relinking.
    pub relink_ms: f64,
    /// The Stage-2 decision.
    pub decision_ms: f64,
    /// A\* (Stage 3 and the baseline).
    pub astar_ms: f64,
    /// Keeping clearance (`plan_clearance_m`) on the plan handed out.
    pub clearance_ms: f64,
    /// The whole call.
    pub total_ms: f64,
}

/// What a planning call decided, as a code: what programs and tests read
/// (the reason says the same in words, with the numbers, for people).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Outcome {
    /// The call failed (the error says why).
    #[default]
    Failed = 0,
    /// The robot is in the goal region.
    GoalReached = 1,
    /// Stage 1: hypothesis 1 crosses no U or N cell; on to Stage 3.
    Certain = 2,
    /// Stage 1: no second hypothesis; on to Stage 3.
    SingleHypothesis = 3,
    /// Stage 1: no candidate relinks to both hypotheses; on to Stage 3.
    NoRelink = 4,
    /// Stage 1, nbv-opt: no look pays for its detour; Stage 2 along
    /// hypothesis 1 to where it comes into view from near, or, with no such
    /// pose, Stage 3.
    NotWorth = 5,
    /// Stage 1: an NBV pose; Stage 2 follows the plan through it.
    Nbv = 6,
    /// Stage 2: on the way through the NBV pose.
    ToNbv = 7,
    /// Stage 2: at the NBV pose, waiting for a map update taken there.
    AtNbv = 8,
    /// Stage 2 decided (on [`Report::trigger`]) and committed; on to Stage 3.
    Committed = 9,
    /// Stage 3, or the baseline: A\* replanned.
    Replanned = 10,
    /// Stage 3, nbv-opt: the way kept, A\*'s way round not taken, until
    /// the cells that close the way are seen from near.
    KeptWay = 11,
}

impl Outcome {
    /// The code's name (`no_relink`, `committed`, …), as the plugin
    /// publishes it.
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Failed => "failed",
            Outcome::GoalReached => "goal_reached",
            Outcome::Certain => "certain",
            Outcome::SingleHypothesis => "single_hypothesis",
            Outcome::NoRelink => "no_relink",
            Outcome::NotWorth => "not_worth",
            Outcome::Nbv => "nbv",
            Outcome::ToNbv => "to_nbv",
            Outcome::AtNbv => "at_nbv",
            Outcome::Committed => "committed",
            Outcome::Replanned => "replanned",
            Outcome::KeptWay => "kept_way",
        }
    }
}

/// What made Stage 2 decide.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Trigger {
    /// A map update taken within the NBV tolerances is in the map.
    View = 1,
    /// Without reported viewpoints: the robot was within the tolerances at
    /// a call and the map has been updated since.
    Arrived = 2,
    /// The robot passed the NBV pose without such an update.
    Passed = 3,
    /// The rest of the segment to the NBV pose now collides.
    SegmentCollides = 4,
    /// `nbv_max_calls` calls without reaching the NBV pose.
    MaxCalls = 5,
}

impl Trigger {
    /// The trigger in words, for the reason.
    pub fn text(self) -> &'static str {
        match self {
            Trigger::View => "map updated from within the NBV tolerances",
            Trigger::Arrived => "NBV reached and the map updated from it",
            Trigger::Passed => "NBV pose passed without a map update within its tolerances",
            Trigger::SegmentCollides => "the common segment now collides",
            Trigger::MaxCalls => "NBV not reached within nbv_max_calls",
        }
    }

    /// The trigger's name (`view`, `passed`, …).
    pub fn name(self) -> &'static str {
        match self {
            Trigger::View => "view",
            Trigger::Arrived => "arrived",
            Trigger::Passed => "passed",
            Trigger::SegmentCollides => "segment_collides",
            Trigger::MaxCalls => "max_calls",
        }
    }
}

/// Everything one planning call decided and why.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Report {
    /// Stage the planner is in after this call.
    pub stage: Stage,
    /// What the call decided.
    pub outcome: Outcome,
    /// With [`Outcome::Committed`]: what made Stage 2 decide.
    pub trigger: Option<Trigger>,
    /// One line saying what was decided and why (for people: programs read
    /// the fields).
    pub reason: String,
    /// What the call's time budget cut short, each step with what it got
    /// done; empty when the budget did not bite. A call that failed on the
    /// budget names the step it could not finish.
    pub cut_short: Vec<String>,
    /// The current hypotheses (shortest first); in Stage 3, the path followed.
    pub hypotheses: Vec<HypothesisReport>,
    /// Scored candidates, best first (from the last Stage 1).
    pub candidates: Vec<CandidateReport>,
    /// The NBV pose, while there is one.
    pub nbv: Option<NbvReport>,
    /// Edges of the candidate RRT as [x0, y0, x1, y1].
    pub rrt_edges: Vec<[f64; 4]>,
    /// Edges of the successful relinking RRT.
    pub relink_edges: Vec<[f64; 4]>,
    /// Cells the D_HYP mask marked for hypothesis 2.
    pub mask_cells: Vec<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    /// The classified grid the call planned on.
    pub cells: Option<Arc<CellsReport>>,
    /// How long each step took (ms).
    pub timings: Timings,
}

impl Report {
    /// Whether the time budget bit during the call.
    pub fn budget_hit(&self) -> bool {
        !self.cut_short.is_empty()
    }

    /// A report of `stage` saying `reason`, otherwise empty.
    pub fn new(stage: Stage, reason: impl Into<String>) -> Self {
        Self {
            stage,
            outcome: Outcome::Failed,
            trigger: None,
            reason: reason.into(),
            cut_short: Vec::new(),
            hypotheses: Vec::new(),
            candidates: Vec::new(),
            nbv: None,
            rrt_edges: Vec::new(),
            relink_edges: Vec::new(),
            mask_cells: Vec::new(),
            cells: None,
            timings: Timings::default(),
        }
    }
}

pub(crate) fn edges(e: &[(Pose2, Pose2)]) -> Vec<[f64; 4]> {
    e.iter().map(|(a, b)| [a.x, a.y, b.x, b.y]).collect()
}

// Outcomes and triggers serialise as their names: one table of names (the
// `name` methods) for the JSON reports, the C ABI and the plugin's topics.
impl serde::Serialize for Outcome {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl serde::Serialize for Trigger {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}
