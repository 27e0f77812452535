//! Stage 1 (Sec. IV-A): hypotheses, candidate NBV poses, the objective,
//! and relinking.
//!
//! 1. Hypothesis 1; if it crosses no U or N cell, go straight to Stage 3.
//! 2. Hypothesis 2 on the D_HYP-masked map; none → Stage 3.
//! 3. An RRT of motion primitives within R_RRT of the robot; its nodes are
//!    the candidate NBV poses P.
//! 4. J for every candidate; sort by decreasing J.
//! 5. Relink the best N_REL candidates in turn; the first that links to
//!    both hypotheses is the NBV pose, and the RRT branch from the robot to
//!    it is the common segment handed to move_base. None → Stage 3.

use crate::astar::{AStar, GoalRegion, SearchFailure};
use crate::budget::{elapsed_ms, Deadline, Until};
use crate::geometry::path_length;
use crate::geometry::Pose2;
use crate::hypotheses::{generate, masked_passable, Hypothesis, HypothesisSet, HypothesisSettings};
use crate::objective::{evaluate, target_cells, Score};
use crate::params::{Params, Variant};
use crate::relink::{relink, RelinkSettings, Relinked};
use crate::rrt::{primitive_set, rng_for, sample_disc, Growth, Tree};
use crate::snapshot::Snapshot;
use crate::worth::{self, Worth};
use rayon::prelude::*;
use std::time::Instant;

/// Shares of the call's time budget after which the candidate RRT stops
/// growing and the objective stops scoring; relinking may use the rest.
/// The RRT gets half: candidates are what the rest works on. Scoring is
/// cheap next to relinking's trees for the usual few hundred candidates.
const RRT_SHARE: f64 = 0.5;
const OBJECTIVE_SHARE: f64 = 0.75;

/// A scored candidate NBV pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    /// The candidate pose.
    pub pose: Pose2,
    /// Its score.
    pub score: Score,
}

/// The chosen NBV pose and what it links to.
#[derive(Debug, Clone)]
pub struct NbvChoice {
    /// The NBV pose.
    pub pose: Pose2,
    /// Its score.
    pub score: Score,
    /// Rank of the chosen candidate in the J ordering (0 = best).
    pub rank: usize,
    /// The common segment: the RRT branch from the robot to the NBV pose.
    pub segment: Vec<Pose2>,
    /// The relinking tree and its links to the hypotheses.
    pub relinked: Relinked,
    /// The route from the NBV pose along each hypothesis (shortest first).
    pub routes: Vec<Vec<Pose2>>,
    /// nbv-opt: what the look is worth (None for the paper's planner).
    pub worth: Option<Worth>,
    /// nbv-opt: no look off hypothesis 1 pays, and the pose is on it: where
    /// driving along it blind settles its likeliest block
    /// ([`worth::decision_pose`]).
    pub on_route: bool,
}

/// Wall-clock time of each step (ms).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct Stage1Timings {
    /// The hypotheses.
    pub hypotheses_ms: f64,
    /// The candidate RRT.
    pub rrt_ms: f64,
    /// Scoring the candidates.
    pub objective_ms: f64,
    /// Relinking (and, for nbv-opt, what the views are worth).
    pub relink_ms: f64,
}

/// How Stage 1 ended.
#[derive(Debug, Clone)]
pub enum Stage1Result {
    /// Hypothesis 1 crosses no U or N cell: Stage 3 directly.
    Certain,
    /// No second hypothesis exists: Stage 3 directly.
    SingleHypothesis,
    /// Two hypotheses but no candidate could be relinked: Stage 3 follows the shortest.
    NoRelink,
    /// Two hypotheses and an NBV pose: Stage 2.
    Nbv(Box<NbvChoice>),
    /// nbv-opt: no look pays for its detour (the best one's worth, if any
    /// candidate relinked): Stage 3 follows the shortest.
    NotWorth(Option<Worth>),
}

/// Everything Stage 1 computed.
#[derive(Debug, Clone)]
pub struct Stage1 {
    /// The hypotheses.
    pub hypotheses: HypothesisSet,
    /// Candidates sorted by decreasing J (ties by growth order).
    pub candidates: Vec<Candidate>,
    /// The candidate RRT (None when Stage 1 ended before it).
    pub tree: Option<Tree>,
    /// How Stage 1 ended.
    pub result: Stage1Result,
    /// How long each step took.
    pub timings: Stage1Timings,
    /// The steps the time budget cut short, each with what it got done.
    pub cut_short: Vec<String>,
}

impl Stage1 {
    /// The hypotheses, shortest first.
    pub fn ranked(&self) -> Vec<&Hypothesis> {
        self.hypotheses.ranked()
    }
}

/// Runs Stage 1 from `start`. `stream` separates the random streams of
/// successive Stage-1 runs under one seed.
pub fn run(
    snap: &Snapshot,
    astar: &mut AStar,
    start: Pose2,
    goal: &GoalRegion,
    params: &Params,
    stream: u64,
    deadline: &Deadline,
) -> Result<Stage1, SearchFailure> {
    let mut timings = Stage1Timings::default();
    let t = Instant::now();
    let settings = HypothesisSettings::from_params(params);
    let hypotheses = generate(snap, astar, start, goal, settings, deadline)?;
    timings.hypotheses_ms = elapsed_ms(t);
    let done = |hypotheses: HypothesisSet, result, timings| {
        let cut_short = hypotheses
            .cut_short
            .map(|k| format!("hypothesis {k} (not found in time)"))
            .into_iter()
            .collect();
        Ok(Stage1 {
            hypotheses,
            candidates: Vec::new(),
            tree: None,
            result,
            timings,
            cut_short,
        })
    };
    if hypotheses.first.is_certain() {
        return done(hypotheses, Stage1Result::Certain, timings);
    }
    if hypotheses.others.is_empty() {
        return done(hypotheses, Stage1Result::SingleHypothesis, timings);
    }

    // Candidate NBV poses: an RRT of motion primitives around the robot.
    let t = Instant::now();
    let primitives = primitive_set(&params.primitives);
    let step = 0.5 * snap.geometry().resolution;
    let n = params.num_candidates as usize;
    // A disc wider than the map's diagonal holds nothing more of it: the
    // trees' work and index are bounded by the map, not by R_RRT.
    let g = snap.geometry();
    let radius = params
        .r_rrt_m
        .min((g.width as f64).hypot(g.height as f64) * g.resolution);
    let growth = Growth {
        max_nodes: n,
        max_tries: n * params.rrt_tries_per_node as usize,
        radius_m: radius,
        check_step_m: step,
        deadline: deadline.until(RRT_SHARE),
    };
    let mut tree = Tree::new(start);
    let mut rng = rng_for(params.seed, stream.wrapping_mul(1 << 20));
    let safe = |x: f64, y: f64| snap.safe_at(x, y);
    tree.grow(
        &primitives,
        growth,
        &mut rng,
        |r| sample_disc(r, start.x, start.y, radius),
        safe,
        |_| false,
    );
    timings.rrt_ms = elapsed_ms(t);
    let t_rrt_end = Instant::now();

    // The objective over every candidate (Eq. 1).
    let t = Instant::now();
    let ranked = hypotheses.ranked();
    let targets = target_cells(snap, &ranked, &start, params.beta);
    // The candidates: every node but the root, or with `nbv_reached_driving`
    // only those reached by a forward arc.
    let nodes: Vec<usize> = (1..tree.nodes.len())
        .filter(|&k| {
            !params.nbv_reached_driving || tree.nodes[k].primitive.is_some_and(|p| p.length_m > 0.0)
        })
        .collect();
    let poses: Vec<Pose2> = nodes.iter().map(|&k| tree.nodes[k].pose).collect();
    let scored = evaluate(
        snap,
        &targets,
        &poses,
        &params.camera,
        params.alpha,
        params.gamma,
        &deadline.until(OBJECTIVE_SHARE),
    );
    // A further hypothesis the budget cut short (K > 2): the call goes on
    // with those found.
    let mut cut_short: Vec<String> = hypotheses
        .cut_short
        .map(|k| format!("hypothesis {k} (not found in time)"))
        .into_iter()
        .collect();
    if tree.nodes.len() <= n && deadline.at(RRT_SHARE).is_some_and(|d| t_rrt_end >= d) {
        cut_short.push(format!(
            "RRT ({} of {n} candidate nodes)",
            tree.nodes.len() - 1
        ));
    }
    let unscored = scored.iter().filter(|s| s.is_none()).count();
    if unscored > 0 {
        cut_short.push(format!(
            "objective ({} of {} candidates scored)",
            scored.len() - unscored,
            scored.len()
        ));
    }
    // Candidates the budget left unscored are dropped.
    let kept: Vec<usize> = (0..scored.len()).filter(|&i| scored[i].is_some()).collect();
    let nodes: Vec<usize> = kept.iter().map(|&i| nodes[i]).collect();
    let poses: Vec<Pose2> = kept.iter().map(|&i| poses[i]).collect();
    let scores: Vec<Score> = kept.iter().filter_map(|&i| scored[i]).collect();
    let mut order: Vec<usize> = (0..poses.len()).collect();
    order.sort_by(|&a, &b| scores[b].j.total_cmp(&scores[a].j).then(a.cmp(&b)));
    let candidates: Vec<Candidate> = order
        .iter()
        .map(|&i| Candidate {
            pose: poses[i],
            score: scores[i],
        })
        .collect();
    timings.objective_ms = elapsed_ms(t);

    let t = Instant::now();
    let relink_settings = RelinkSettings {
        growth: Growth {
            max_nodes: params.relink_max_nodes as usize,
            max_tries: params.relink_max_nodes as usize * params.rrt_tries_per_node as usize,
            radius_m: radius,
            check_step_m: step,
            deadline: deadline.until(1.0),
        },
        tolerance_m: params.relink_tolerance_m,
    };
    let relink_one = |rank: usize, pose: Pose2| {
        if deadline.expired() {
            return None;
        }
        let mut rng = rng_for(params.seed, stream.wrapping_mul(1 << 20) + 1 + rank as u64);
        relink(
            pose,
            &ranked,
            &primitives,
            relink_settings.clone(),
            &mut rng,
            safe,
        )
    };
    let result = match params.variant {
        Variant::Paper => {
            // Relinking of the best N_REL candidates; the first success wins.
            // Attempts run in parallel, but `find_map_first` keeps the choice
            // of the sequential order, and each attempt has its own random
            // stream.
            let tried = (params.n_rel as usize).min(order.len());
            let found = order[..tried]
                .par_iter()
                .enumerate()
                .find_map_first(|(rank, &i)| relink_one(rank, poses[i]).map(|r| (rank, i, r)));
            match found {
                None => Stage1Result::NoRelink,
                Some((rank, i, relinked)) => {
                    let routes = ranked
                        .iter()
                        .enumerate()
                        .map(|(k, h)| relinked.route(k, h, step))
                        .collect();
                    Stage1Result::Nbv(Box::new(NbvChoice {
                        pose: poses[i],
                        score: scores[i],
                        rank,
                        segment: tree.branch_poses(nodes[i], step),
                        relinked,
                        routes,
                        worth: None,
                        on_route: false,
                    }))
                }
            }
        }
        Variant::Opt => {
            let masked = masked_passable(snap, &snap.passable, &hypotheses.mask, deadline);
            match masked {
                Err(_) => Stage1Result::NotWorth(None),
                Ok(masked) => {
                    let prior = worth::prior(
                        snap,
                        astar,
                        ranked[0],
                        ranked[1],
                        &masked,
                        goal,
                        &params.camera,
                        params.opt_resolve_range_m,
                        &deadline.until(OBJECTIVE_SHARE),
                    );
                    let opt = prior.as_ref().map(|prior| OptCandidates {
                        snap,
                        prior,
                        ranked: &ranked,
                        start,
                        tree: &tree,
                        nodes: &nodes,
                        poses: &poses,
                        params,
                        step,
                        until: deadline.until(OBJECTIVE_SHARE),
                        pull_until: deadline.until(1.0),
                    });
                    let found = opt.as_ref().map(|o| o.best(&relink_one));
                    let on_route = |w: Option<Worth>| {
                        opt.as_ref()
                            .and_then(|o| o.on_route(w, &relink_one))
                            .map(|c| Stage1Result::Nbv(Box::new(c)))
                    };
                    if prior.is_none() {
                        cut_short.push("nbv-opt's estimate (no look taken)".to_string());
                    }
                    match found {
                        // Lengths are known to a cell (8-connected A\*
                        // against pulled lines): a margin below one cell is
                        // no evidence that the look pays.
                        Some(Ok((w, i, relinked, segment, routes)))
                            if w.margin_m > snap.geometry().resolution =>
                        {
                            Stage1Result::Nbv(Box::new(NbvChoice {
                                pose: poses[i],
                                score: scores[i],
                                rank: order.iter().position(|&k| k == i).unwrap_or(0),
                                segment,
                                relinked,
                                routes,
                                worth: Some(w),
                                on_route: false,
                            }))
                        }
                        // No look off the way pays: drive hypothesis 1
                        // blind, as the estimate assumed, and decide where
                        // that settles its likeliest block.
                        Some(Ok((w, ..))) => {
                            on_route(Some(w)).unwrap_or(Stage1Result::NotWorth(Some(w)))
                        }
                        // Views that would show something, none relinked.
                        Some(Err(true)) => Stage1Result::NoRelink,
                        // No view shows anything, or no estimate in time.
                        Some(Err(false)) => on_route(None).unwrap_or(Stage1Result::NotWorth(None)),
                        None => Stage1Result::NotWorth(None),
                    }
                }
            }
        }
    };
    timings.relink_ms = elapsed_ms(t);

    if deadline.expired() {
        cut_short.push(match &result {
            Stage1Result::Nbv(c) => format!("relinking (candidate #{} linked)", c.rank + 1),
            _ => "relinking (no candidate linked)".to_string(),
        });
    }
    Ok(Stage1 {
        hypotheses,
        candidates,
        tree: Some(tree),
        result,
        timings,
        cut_short,
    })
}

/// nbv-opt's choice among the candidates (docs/DESIGN.md §26).
struct OptCandidates<'a> {
    snap: &'a Snapshot,
    prior: &'a worth::Prior,
    ranked: &'a [&'a Hypothesis],
    start: Pose2,
    tree: &'a Tree,
    nodes: &'a [usize],
    poses: &'a [Pose2],
    params: &'a Params,
    step: f64,
    /// When scoring what the views show must stop.
    until: Until,
    /// When string pulling must stop (the rest of a path is kept as it is).
    pull_until: Until,
}

/// The best look found: its worth, the candidate, its links, the segment
/// and the routes (shortest hypothesis first).
type OptFound = (Worth, usize, Relinked, Vec<Pose2>, Vec<Vec<Pose2>>);

impl OptCandidates<'_> {
    /// Ranks the candidates by their estimated margin (segment and routes
    /// as the crow flies), relinks the best N_REL, shortcuts the segment
    /// and the routes of each that links, and returns the one whose margin,
    /// with those lengths, is largest — positive or not. `Err(true)` when
    /// candidates show something of hypothesis 1 but none relinks,
    /// `Err(false)` when none shows anything.
    fn best(
        &self,
        relink_one: &(dyn Fn(usize, Pose2) -> Option<Relinked> + Sync),
    ) -> Result<OptFound, bool> {
        // With more than two hypotheses, "the other way" once a view has
        // shown hypothesis 1 blocked is the shortest of the others.
        let (h1, others) = (self.ranked[0], &self.ranked[1..]);
        let l1 = worth::pulled_length(self.snap, h1, &self.until);
        let shows = worth::shows(
            self.snap,
            self.prior,
            self.poses,
            &self.params.camera,
            self.params.opt_resolve_range_m,
            &self.until,
        );
        let estimate: Vec<f64> = self
            .poses
            .iter()
            .zip(&shows)
            .map(|(p, &v)| {
                let b1 = worth::join_estimate(p, h1);
                let b2 = others
                    .iter()
                    .map(|h| worth::join_estimate(p, h))
                    .fold(f64::INFINITY, f64::min);
                Worth::new(self.prior, v, b2 - b1, self.start.distance(p) + b1 - l1).margin_m
            })
            .collect();
        let mut order: Vec<usize> = (0..self.poses.len()).filter(|&i| shows[i] > 0.0).collect();
        order.sort_by(|&a, &b| estimate[b].total_cmp(&estimate[a]).then(a.cmp(&b)));
        order.truncate(self.params.n_rel as usize);
        let linked: Vec<(usize, Relinked)> = order
            .par_iter()
            .enumerate()
            .filter_map(|(rank, &i)| relink_one(rank, self.poses[i]).map(|r| (i, r)))
            .collect();
        linked
            .into_iter()
            .map(|(i, relinked)| {
                let segment = self.segment(self.nodes[i]);
                let routes: Vec<Vec<Pose2>> = self
                    .ranked
                    .iter()
                    .enumerate()
                    .map(|(k, h)| self.route(&relinked, k, h))
                    .collect();
                let r1 = path_length(&routes[0]);
                let r2 = routes[1..]
                    .iter()
                    .map(|r| path_length(r))
                    .fold(f64::INFINITY, f64::min);
                let w = Worth::new(
                    self.prior,
                    shows[i],
                    r2 - r1,
                    path_length(&segment) + r1 - l1,
                );
                (w, i, relinked, segment, routes)
            })
            .fold(None, |best: Option<OptFound>, c| match best {
                Some(b) if b.0.margin_m >= c.0.margin_m => Some(b),
                _ => Some(c),
            })
            .ok_or(!order.is_empty())
    }

    /// Hypothesis 1 driven blind: the pose on it from which driving along
    /// it settles its likeliest block ([`worth::decision_pose`]), linked
    /// to every hypothesis from there, with hypothesis 1 up to it as the
    /// segment. None when that pose is the robot's, or it does not link.
    fn on_route(
        &self,
        worth: Option<Worth>,
        relink_one: &(dyn Fn(usize, Pose2) -> Option<Relinked> + Sync),
    ) -> Option<NbvChoice> {
        let h1 = self.ranked[0];
        let j = worth::decision_pose(
            self.snap,
            self.prior,
            h1,
            &self.params.camera,
            self.params.opt_resolve_range_m,
        )?;
        let pose = h1.poses[j];
        let segment = worth::shortcut_safe(self.snap, &h1.poses[..=j], 0, j, &self.pull_until);
        // Its own random stream: after those of the N_REL candidates.
        let (relinked, routes) = match relink_one(self.params.n_rel as usize, pose) {
            Some(relinked) => {
                let routes = self
                    .ranked
                    .iter()
                    .enumerate()
                    .map(|(k, h)| self.route(&relinked, k, h))
                    .collect();
                (relinked, routes)
            }
            // No link found from there: the way to every other hypothesis
            // is back along hypothesis 1 to the start (Stage 2 judges the
            // routes from the robot, and Stage 3 replans from wherever it
            // commits to). Headings are compared wrapped (`angle_diff`).
            None => {
                let back: Vec<Pose2> = h1.poses[..=j]
                    .iter()
                    .rev()
                    .map(|p| Pose2::new(p.x, p.y, p.yaw + std::f64::consts::PI))
                    .collect();
                let routes = std::iter::once(h1.poses[j..].to_vec())
                    .chain(self.ranked[1..].iter().map(|h| {
                        let mut r = back.clone();
                        r.extend_from_slice(h.poses.get(1..).unwrap_or_default());
                        r
                    }))
                    .collect();
                (
                    Relinked {
                        tree: Tree::new(pose),
                        links: Vec::new(),
                    },
                    routes,
                )
            }
        };
        Some(NbvChoice {
            pose,
            score: Score::default(),
            rank: 0,
            segment,
            relinked,
            routes,
            worth,
            on_route: true,
        })
    }

    /// The branch to `node`, shortcut up to the node's parent; the last
    /// motion primitive stays, so the NBV pose is reached with the heading
    /// the objective scored.
    fn segment(&self, node: usize) -> Vec<Pose2> {
        let parent = self.tree.nodes[node].parent as usize;
        let head = self.tree.branch_poses(parent, self.step);
        let full = self.tree.branch_poses(node, self.step);
        let mut segment =
            worth::shortcut_safe(self.snap, &head, 0, head.len() - 1, &self.pull_until);
        segment.extend_from_slice(&full[head.len()..]);
        segment
    }

    /// The route along hypothesis `k`, shortcut from the end of its first
    /// motion primitive (which leaves the NBV pose along its heading) to
    /// R_RRT past the link.
    fn route(&self, relinked: &Relinked, k: usize, h: &Hypothesis) -> Vec<Pose2> {
        let route = relinked.route(k, h, self.step);
        let branch = relinked.tree.branch(relinked.links[k].node);
        let keep = branch
            .get(1)
            .map_or(0, |&n| relinked.tree.branch_poses(n, self.step).len() - 1);
        let linked_at = relinked
            .tree
            .branch_poses(relinked.links[k].node, self.step)
            .len()
            - 1;
        let end = worth::index_within(&route, linked_at, self.params.r_rrt_m);
        worth::shortcut_safe(self.snap, &route, keep, end, &self.pull_until)
    }
}
