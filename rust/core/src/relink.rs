//! Relinking (Sec. IV-A): the best candidates, in order of J, try to grow
//! an RRT from the candidate NBV pose that reaches both hypotheses
//! (docs/DESIGN.md §9). The first that succeeds becomes the NBV
//! pose; its links say how the robot gets from the NBV pose back onto each
//! hypothesis.
//!
//! A link must land on a hypothesis pose no earlier along it than the pose
//! nearest to the candidate: a link running back towards the start, where
//! the hypotheses coincide, would prove nothing about either of them.

use crate::geometry::Pose2;
use crate::hypotheses::Hypothesis;
use crate::rrt::{sample_disc, Growth, Primitive, Tree};
use rand::{Rng, RngExt};

/// Where a relinking tree meets one hypothesis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Link {
    /// Tree node that reaches the hypothesis.
    pub node: usize,
    /// Index of the hypothesis pose it reaches.
    pub pose_index: usize,
}

/// A successful relinking: the tree grown from the candidate and one link
/// per hypothesis (same order as the hypotheses given).
#[derive(Debug, Clone)]
pub struct Relinked {
    /// The tree grown from the candidate.
    pub tree: Tree,
    /// Where it reaches each hypothesis.
    pub links: Vec<Link>,
}

impl Relinked {
    /// The route from the NBV pose along hypothesis `k`: the tree branch to
    /// the link, then the hypothesis from the pose after the link on. A
    /// link at the hypothesis's last pose keeps that pose: the branch's
    /// node is only within `tolerance_m` of it, and a route ending there
    /// would end up to that far short of the goal region, where move_base's
    /// local planner would end the goal.
    pub fn route(&self, k: usize, hypothesis: &Hypothesis, step_m: f64) -> Vec<Pose2> {
        let link = self.links[k];
        let mut poses = self.tree.branch_poses(link.node, step_m);
        let from = (link.pose_index + 1).min(hypothesis.poses.len().saturating_sub(1));
        poses.extend_from_slice(&hypothesis.poses[from..]);
        poses
    }
}

/// Settings of one relinking attempt.
#[derive(Debug, Clone)]
pub struct RelinkSettings {
    /// How the relinking tree grows.
    pub growth: Growth,
    /// How close (m) a node must come to a hypothesis pose to reach it.
    pub tolerance_m: f64,
}

/// Tries to link `candidate` to every hypothesis in `hyps`.
pub fn relink<R: Rng>(
    candidate: Pose2,
    hyps: &[&Hypothesis],
    primitives: &[Primitive],
    settings: RelinkSettings,
    rng: &mut R,
    safe: impl Fn(f64, f64) -> bool,
) -> Option<Relinked> {
    let radius = settings.growth.radius_m;
    // Eligible link poses per hypothesis: from the one nearest the candidate
    // on, within the tree's radius.
    let eligible: Vec<Vec<usize>> = hyps
        .iter()
        .map(|h| {
            let nearest = h
                .poses
                .iter()
                .enumerate()
                .min_by(|a, b| candidate.distance(a.1).total_cmp(&candidate.distance(b.1)))
                .map_or(0, |(i, _)| i);
            (nearest..h.poses.len())
                .filter(|&i| candidate.distance(&h.poses[i]) <= radius)
                .collect()
        })
        .collect();
    if eligible.iter().any(Vec::is_empty) {
        return None;
    }
    let mut links: Vec<Option<Link>> = vec![None; hyps.len()];
    let mut tree = Tree::new(candidate);
    let tol = settings.tolerance_m;
    let near: Vec<NearPoses> = hyps
        .iter()
        .zip(&eligible)
        .map(|(h, e)| NearPoses::new(&h.poses, e, tol))
        .collect();
    let try_link = |node_index: usize, pose: &Pose2, links: &mut Vec<Option<Link>>| {
        for (k, h) in hyps.iter().enumerate() {
            if links[k].is_some() {
                continue;
            }
            if let Some(i) = near[k].first_within(&h.poses, pose, tol) {
                links[k] = Some(Link {
                    node: node_index,
                    pose_index: i,
                });
            }
        }
        links.iter().all(Option::is_some)
    };
    if !try_link(0, &candidate, &mut links) {
        let mut count = 1usize;
        let links_cell = std::cell::RefCell::new(&mut links);
        let unreached = |links: &Vec<Option<Link>>| -> Vec<usize> {
            (0..hyps.len()).filter(|&k| links[k].is_none()).collect()
        };
        tree.grow(
            primitives,
            settings.growth,
            rng,
            |r| {
                // Half the draws aim at a pose of a hypothesis not yet reached.
                let open = unreached(&links_cell.borrow());
                if !open.is_empty() && r.random_range(0.0..1.0f64) < 0.5 {
                    let k = open[r.random_range(0..open.len())];
                    let i = eligible[k][r.random_range(0..eligible[k].len())];
                    (hyps[k].poses[i].x, hyps[k].poses[i].y)
                } else {
                    sample_disc(r, candidate.x, candidate.y, radius)
                }
            },
            &safe,
            |node| {
                let done = try_link(count, &node.pose, &mut links_cell.borrow_mut());
                count += 1;
                done
            },
        );
    }
    let links: Option<Vec<Link>> = links.into_iter().collect();
    links.map(|links| Relinked { tree, links })
}

/// The eligible poses of one hypothesis hashed into square buckets of the
/// link tolerance, so that "the first eligible pose within the tolerance
/// of a new node" looks at the nine buckets around the node instead of
/// every eligible pose (a hypothesis has hundreds; a relinking tree asks
/// once per node).
struct NearPoses {
    size: f64,
    buckets: std::collections::HashMap<(i64, i64), Vec<usize>>,
}

impl NearPoses {
    fn new(poses: &[Pose2], eligible: &[usize], tolerance_m: f64) -> Self {
        let size = tolerance_m.max(1e-3);
        let mut buckets: std::collections::HashMap<(i64, i64), Vec<usize>> =
            std::collections::HashMap::new();
        for &i in eligible {
            let key = Self::key(size, &poses[i]);
            buckets.entry(key).or_default().push(i);
        }
        Self { size, buckets }
    }

    fn key(size: f64, p: &Pose2) -> (i64, i64) {
        ((p.x / size).floor() as i64, (p.y / size).floor() as i64)
    }

    /// The lowest eligible index whose pose lies within `tolerance_m` of
    /// `pose` — what a scan of the eligible poses in order would find.
    fn first_within(&self, poses: &[Pose2], pose: &Pose2, tolerance_m: f64) -> Option<usize> {
        let (kx, ky) = Self::key(self.size, pose);
        let mut best: Option<usize> = None;
        for by in ky - 1..=ky + 1 {
            for bx in kx - 1..=kx + 1 {
                let Some(list) = self.buckets.get(&(bx, by)) else {
                    continue;
                };
                // Lists hold indices in increasing order: the first hit is
                // the list's lowest.
                if let Some(&i) = list
                    .iter()
                    .find(|&&i| poses[i].distance(pose) <= tolerance_m)
                {
                    best = Some(best.map_or(i, |b| b.min(i)));
                }
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rrt::Tree;

    fn hypothesis(poses: Vec<Pose2>) -> Hypothesis {
        Hypothesis {
            poses,
            length_m: 0.0,
            unknown_cells: 0,
            uncertain_cells: 0,
        }
    }

    #[test]
    fn a_route_linked_at_the_last_pose_still_ends_on_it() {
        // The tree's root is 0.4 m from the hypothesis's end, within the
        // link tolerance: the route must not end at the root, short of the
        // goal region.
        let h = hypothesis(vec![
            Pose2::new(0.0, 0.0, 0.0),
            Pose2::new(1.0, 0.0, 0.0),
            Pose2::new(2.0, 0.0, 0.0),
        ]);
        let root = Pose2::new(1.6, 0.0, 0.0);
        let at = |pose_index| Relinked {
            tree: Tree::new(root),
            links: vec![Link {
                node: 0,
                pose_index,
            }],
        };
        let end = at(2).route(0, &h, 0.1);
        assert_eq!(end.first(), Some(&root));
        assert_eq!(end.last(), Some(&h.poses[2]));
        // A link before the end still continues after the linked pose.
        let mid = at(1).route(0, &h, 0.1);
        assert_eq!(mid, vec![root, h.poses[2]]);
    }
}
