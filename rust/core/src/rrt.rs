//! The RRT of kinematic motion primitives (Sec. IV-A), used twice: grown
//! from the robot it yields the candidate NBV poses P; grown from a
//! candidate it relinks the candidate to the hypotheses.
//!
//! Each extension picks a target point with the caller's sampler, finds the
//! tree node closest to it (distance plus a heading term, so a node already
//! facing the target wins), and applies the primitive whose end lands
//! closest. An extension is kept only when every pose along the primitive
//! is safe (no O, no U, at most C_N N in the footprint — docs/DESIGN.md §5) and stays
//! within the radius; near-duplicates of existing nodes are dropped so the
//! candidates spread out.

use crate::budget::Until;
use crate::geometry::{angle_diff, wrap_angle, Pose2};
use crate::params::PrimitiveParams;
use rand::{Rng, RngExt};
use serde::Serialize;

/// One motion primitive: a forward arc of `curvature` over `length_m`, or a
/// turn in place by `turn_rad` when `length_m` is zero.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Primitive {
    /// Curvature of the arc (1/m; 0 straight).
    pub curvature: f64,
    /// Arc length (m; 0 for a turn in place).
    pub length_m: f64,
    /// Heading change of a turn in place (rad).
    pub turn_rad: f64,
}

impl Primitive {
    /// The pose reached after a fraction `s` ∈ [0, 1] of the primitive.
    pub fn apply(&self, from: &Pose2, s: f64) -> Pose2 {
        self.apply_from(from, from.yaw.sin_cos(), s)
    }

    /// [`Primitive::apply`] with the start heading's (sin, cos) given: an
    /// extension applies several primitives, at several fractions, from
    /// one pose.
    pub fn apply_from(&self, from: &Pose2, (sin0, cos0): (f64, f64), s: f64) -> Pose2 {
        if self.length_m == 0.0 {
            return Pose2::new(from.x, from.y, wrap_angle(from.yaw + s * self.turn_rad));
        }
        let l = s * self.length_m;
        if self.curvature.abs() < 1e-9 {
            return Pose2::new(from.x + l * cos0, from.y + l * sin0, from.yaw);
        }
        let k = self.curvature;
        let yaw = from.yaw + k * l;
        let (sin1, cos1) = yaw.sin_cos();
        Pose2::new(
            from.x + (sin1 - sin0) / k,
            from.y - (cos1 - cos0) / k,
            wrap_angle(yaw),
        )
    }
}

/// The primitive set of docs/DESIGN.md §5: arcs of curvature
/// {−1/r, 0, +1/r} and, if enabled, turns in place to either side.
pub fn primitive_set(p: &PrimitiveParams) -> Vec<Primitive> {
    let k = 1.0 / p.turn_radius_m;
    let mut v = vec![
        Primitive {
            curvature: 0.0,
            length_m: p.length_m,
            turn_rad: 0.0,
        },
        Primitive {
            curvature: k,
            length_m: p.length_m,
            turn_rad: 0.0,
        },
        Primitive {
            curvature: -k,
            length_m: p.length_m,
            turn_rad: 0.0,
        },
    ];
    if p.turn_in_place_deg > 0.0 {
        let t = p.turn_in_place_deg.to_radians();
        v.push(Primitive {
            curvature: 0.0,
            length_m: 0.0,
            turn_rad: t,
        });
        v.push(Primitive {
            curvature: 0.0,
            length_m: 0.0,
            turn_rad: -t,
        });
    }
    v
}

/// A tree node: a pose, its parent (the root is its own parent), the
/// primitive leading to it and the path length from the root.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Node {
    /// The node's pose.
    pub pose: Pose2,
    /// Index of its parent (the root is its own).
    pub parent: u32,
    /// The primitive that reached it (None for the root).
    pub primitive: Option<Primitive>,
    /// Path length from the root (m).
    pub cost_m: f64,
}

/// A tree of motion primitives.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Tree {
    /// The nodes; the root is node 0.
    pub nodes: Vec<Node>,
}

/// Limits of one growth.
#[derive(Debug, Clone)]
pub struct Growth {
    /// Nodes to add (besides the root).
    pub max_nodes: usize,
    /// Extension attempts before giving up.
    pub max_tries: usize,
    /// Every pose stays within this distance of the root (m).
    pub radius_m: f64,
    /// Spacing of the safety checks along a primitive (m).
    pub check_step_m: f64,
    /// Growth stops at this instant, if given (the planning call's time budget).
    pub deadline: Until,
}

/// Weight of heading misalignment in the nearest-node metric (m): a node
/// facing away from the target counts 2·0.4 m farther than one facing it.
const HEADING_WEIGHT_M: f64 = 0.4;

/// Nearest-node metric: distance plus W·(1 − cos Δ), Δ the angle between
/// the node's heading (unit vector `c`, `s`) and the direction to the
/// target. The cosine comes from a dot product, so no trigonometry runs in
/// the RRT's inner loop; the metric is never below the distance, which the
/// bucket search relies on.
fn score_at(x: f64, y: f64, c: f64, s: f64, tx: f64, ty: f64) -> f64 {
    let (dx, dy) = (tx - x, ty - y);
    let d = (dx * dx + dy * dy).sqrt();
    if d < 1e-9 {
        return 0.0;
    }
    d + HEADING_WEIGHT_M * (1.0 - (dx * c + dy * s) / d)
}

fn score(pose: &Pose2, tx: f64, ty: f64) -> f64 {
    let (s, c) = pose.yaw.sin_cos();
    score_at(pose.x, pose.y, c, s, tx, ty)
}

impl Tree {
    /// A tree holding only its root.
    pub fn new(root: Pose2) -> Self {
        Self {
            nodes: vec![Node {
                pose: root,
                parent: 0,
                primitive: None,
                cost_m: 0.0,
            }],
        }
    }

    /// The root's pose.
    pub fn root(&self) -> Pose2 {
        self.nodes[0].pose
    }

    /// Grows the tree. `target` draws the point to extend towards; `safe`
    /// decides whether a pose at (x, y) may be visited; `stop` is checked
    /// after every new node and ends growth early when it returns true.
    pub fn grow<R: Rng>(
        &mut self,
        primitives: &[Primitive],
        limits: Growth,
        rng: &mut R,
        mut target: impl FnMut(&mut R) -> (f64, f64),
        safe: impl Fn(f64, f64) -> bool,
        mut stop: impl FnMut(&Node) -> bool,
    ) {
        let root = self.root();
        let mut index = Buckets::new(root.x, root.y, limits.radius_m);
        for (i, n) in self.nodes.iter().enumerate() {
            index.insert(i, &n.pose);
        }
        let mut added = 0;
        let mut ranked: Vec<(f64, usize)> = Vec::with_capacity(primitives.len());
        for attempt in 0..limits.max_tries {
            if added >= limits.max_nodes {
                break;
            }
            if attempt % 8 == 0 && limits.deadline.reached() {
                break;
            }
            let (tx, ty) = target(rng);
            let Some(near) = index.nearest(tx, ty) else {
                break;
            };
            let from = self.nodes[near].pose;
            let trig = from.yaw.sin_cos();
            ranked.clear();
            ranked.extend(
                primitives
                    .iter()
                    .enumerate()
                    .map(|(k, p)| (score(&p.apply_from(&from, trig, 1.0), tx, ty), k)),
            );
            ranked.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            for &(_, k) in &ranked {
                let prim = primitives[k];
                let end = prim.apply_from(&from, trig, 1.0);
                if index.has_duplicate(&end) {
                    continue;
                }
                if !Self::primitive_ok(&prim, &from, trig, &root, &limits, &safe) {
                    continue;
                }
                self.nodes.push(Node {
                    pose: end,
                    parent: near as u32,
                    primitive: Some(prim),
                    cost_m: self.nodes[near].cost_m + prim.length_m,
                });
                added += 1;
                index.insert(self.nodes.len() - 1, &end);
                if let Some(last) = self.nodes.last() {
                    if stop(last) {
                        return;
                    }
                }
                break;
            }
        }
    }

    fn primitive_ok(
        prim: &Primitive,
        from: &Pose2,
        trig: (f64, f64),
        root: &Pose2,
        limits: &Growth,
        safe: &impl Fn(f64, f64) -> bool,
    ) -> bool {
        let steps = (prim.length_m / limits.check_step_m).ceil().max(1.0) as usize;
        (1..=steps).all(|s| {
            let p = prim.apply_from(from, trig, s as f64 / steps as f64);
            root.distance(&p) <= limits.radius_m && safe(p.x, p.y)
        })
    }

    /// Node indices from the root to `node`.
    pub fn branch(&self, node: usize) -> Vec<usize> {
        let mut v = vec![node];
        let mut n = node;
        while n != 0 {
            n = self.nodes[n].parent as usize;
            v.push(n);
        }
        v.reverse();
        v
    }

    /// The poses along the branch from the root to `node`, densified every
    /// `step_m` along each primitive (turns in place add one pose).
    pub fn branch_poses(&self, node: usize, step_m: f64) -> Vec<Pose2> {
        let mut out = vec![self.root()];
        let branch = self.branch(node);
        for w in branch.windows(2) {
            let from = self.nodes[w[0]].pose;
            let n = &self.nodes[w[1]];
            let Some(prim) = n.primitive else { continue };
            let steps = (prim.length_m / step_m).ceil().max(1.0) as usize;
            for s in 1..=steps {
                out.push(prim.apply(&from, s as f64 / steps as f64));
            }
        }
        out
    }

    /// Edges as (parent pose, child pose), for display.
    pub fn edges(&self) -> Vec<(Pose2, Pose2)> {
        self.nodes
            .iter()
            .skip(1)
            .map(|n| (self.nodes[n.parent as usize].pose, n.pose))
            .collect()
    }
}

/// Distance below which two nodes with similar headings are duplicates (m).
const DUPLICATE_M: f64 = 0.1;
/// Heading difference below which two close nodes are duplicates (rad).
const DUPLICATE_RAD: f64 = 10.0 * std::f64::consts::PI / 180.0;

/// A bucket grid over the tree's disc, so that nearest-node queries and
/// duplicate checks cost O(nodes nearby) instead of O(all nodes): without
/// it Stage 1 grows with |P|² (and worse, as failed tries multiply).
struct Buckets {
    x0: f64,
    y0: f64,
    /// Bucket side (m).
    size: f64,
    side: i64,
    /// Per bucket: node index, position and heading unit vector.
    cells: Vec<Vec<Entry>>,
    /// Bucket coordinates spanned by the entries (min x, min y, max x,
    /// max y): a query far from a young tree skips the empty rings.
    span: Option<(i64, i64, i64, i64)>,
}

#[derive(Debug, Clone, Copy)]
struct Entry {
    index: u32,
    x: f64,
    y: f64,
    yaw: f64,
    cos: f64,
    sin: f64,
}

/// Bucket side (m) of the nearest-node index, and the most buckets along
/// one side: a larger disc gets larger buckets, so the index never holds
/// more than `MAX_BUCKETS_PER_SIDE`² lists whatever the radius.
const BUCKET_M: f64 = 0.5;
const MAX_BUCKETS_PER_SIDE: f64 = 512.0;

impl Buckets {
    fn new(cx: f64, cy: f64, radius: f64) -> Self {
        let size = BUCKET_M.max(2.0 * radius / MAX_BUCKETS_PER_SIDE);
        let side = ((2.0 * radius) / size).ceil().max(1.0) as i64 + 2;
        Self {
            x0: cx - radius - size,
            y0: cy - radius - size,
            size,
            side,
            cells: vec![Vec::new(); (side * side) as usize],
            span: None,
        }
    }

    fn key(&self, x: f64, y: f64) -> (i64, i64) {
        (
            ((x - self.x0) / self.size).floor() as i64,
            ((y - self.y0) / self.size).floor() as i64,
        )
    }

    fn bucket(&self, bx: i64, by: i64) -> Option<&Vec<Entry>> {
        (bx >= 0 && by >= 0 && bx < self.side && by < self.side)
            .then(|| &self.cells[(by * self.side + bx) as usize])
    }

    fn insert(&mut self, i: usize, pose: &Pose2) {
        let (bx, by) = self.key(pose.x, pose.y);
        let (bx, by) = (bx.clamp(0, self.side - 1), by.clamp(0, self.side - 1));
        let (sin, cos) = pose.yaw.sin_cos();
        self.cells[(by * self.side + bx) as usize].push(Entry {
            index: i as u32,
            x: pose.x,
            y: pose.y,
            yaw: pose.yaw,
            cos,
            sin,
        });
        self.span = Some(match self.span {
            None => (bx, by, bx, by),
            Some((x0, y0, x1, y1)) => (x0.min(bx), y0.min(by), x1.max(bx), y1.max(by)),
        });
    }

    /// The node minimising `score` (distance plus heading term), ties to
    /// the lower index — the same answer as a scan over every node. Rings
    /// of buckets are searched outwards until no closer node can exist.
    fn nearest(&self, tx: f64, ty: f64) -> Option<usize> {
        let (x0, y0, x1, y1) = self.span?;
        let (kx, ky) = self.key(tx, ty);
        // Rings nearer than the entries' span are empty, and so are those
        // beyond it.
        let first = (x0 - kx).max(kx - x1).max(y0 - ky).max(ky - y1).max(0);
        let last = (kx - x0)
            .abs()
            .max((kx - x1).abs())
            .max((ky - y0).abs())
            .max((ky - y1).abs());
        let mut best: Option<(f64, usize)> = None;
        for ring in first..=last {
            if let Some((b, _)) = best {
                if (ring - 1) as f64 * self.size > b {
                    break;
                }
            }
            // Only the ring's perimeter, clipped to the span: O(ring)
            // buckets, not O(ring²).
            let mut visit = |bx: i64, by: i64| {
                let Some(cell) = self.bucket(bx, by) else {
                    return;
                };
                for e in cell {
                    let i = e.index as usize;
                    let sc = score_at(e.x, e.y, e.cos, e.sin, tx, ty);
                    if best.is_none_or(|(b, bi)| sc < b || (sc == b && i < bi)) {
                        best = Some((sc, i));
                    }
                }
            };
            if ring == 0 {
                visit(kx, ky);
                continue;
            }
            let (lo_x, hi_x) = ((kx - ring).max(x0), (kx + ring).min(x1));
            for by in [ky - ring, ky + ring] {
                if (y0..=y1).contains(&by) {
                    for bx in lo_x..=hi_x {
                        visit(bx, by);
                    }
                }
            }
            let (lo_y, hi_y) = ((ky - ring + 1).max(y0), (ky + ring - 1).min(y1));
            for bx in [kx - ring, kx + ring] {
                if (x0..=x1).contains(&bx) {
                    for by in lo_y..=hi_y {
                        visit(bx, by);
                    }
                }
            }
        }
        best.map(|(_, i)| i)
    }

    fn has_duplicate(&self, p: &Pose2) -> bool {
        // Only the buckets the duplicate disc overlaps: usually one.
        let (lx, ly) = self.key(p.x - DUPLICATE_M, p.y - DUPLICATE_M);
        let (hx, hy) = self.key(p.x + DUPLICATE_M, p.y + DUPLICATE_M);
        (ly..=hy).any(|by| {
            (lx..=hx).any(|bx| {
                self.bucket(bx, by).is_some_and(|cell| {
                    cell.iter().any(|e| {
                        let (dx, dy) = (e.x - p.x, e.y - p.y);
                        dx * dx + dy * dy < DUPLICATE_M * DUPLICATE_M
                            && angle_diff(e.yaw, p.yaw) < DUPLICATE_RAD
                    })
                })
            })
        })
    }
}

/// A uniformly distributed point in the disc of `radius` around (cx, cy).
pub fn sample_disc<R: Rng>(rng: &mut R, cx: f64, cy: f64, radius: f64) -> (f64, f64) {
    let r = radius * rng.random_range(0.0..1.0f64).sqrt();
    let a = rng.random_range(0.0..std::f64::consts::TAU);
    (cx + r * a.cos(), cy + r * a.sin())
}

/// The deterministic generator behind every random choice: a seed mixed
/// with the context of the draw (goal epoch, candidate rank, ...).
pub fn rng_for(seed: u64, stream: u64) -> rand_pcg::Pcg64Mcg {
    use rand::SeedableRng;
    // splitmix64 of the pair, so nearby seeds give unrelated streams.
    let mut z = seed ^ stream.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    rand_pcg::Pcg64Mcg::seed_from_u64(z)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arcs_end_where_geometry_says() {
        let p = Primitive {
            curvature: 1.0,
            length_m: std::f64::consts::FRAC_PI_2,
            turn_rad: 0.0,
        };
        let e = p.apply(&Pose2::new(0.0, 0.0, 0.0), 1.0);
        // A quarter circle of radius 1 turning left from the origin, facing +x.
        assert!((e.x - 1.0).abs() < 1e-9 && (e.y - 1.0).abs() < 1e-9);
        assert!((e.yaw - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
        let t = Primitive {
            curvature: 0.0,
            length_m: 0.0,
            turn_rad: 1.0,
        };
        assert_eq!(
            t.apply(&Pose2::new(1.0, 2.0, 0.5), 1.0),
            Pose2::new(1.0, 2.0, 1.5)
        );
    }

    #[test]
    fn bucket_nearest_equals_a_full_scan() {
        let mut rng = rng_for(3, 3);
        let nodes: Vec<Node> = (0..500)
            .map(|_| {
                let (x, y) = sample_disc(&mut rng, 1.0, -2.0, 4.0);
                let yaw = rng.random_range(-3.0..3.0);
                Node {
                    pose: Pose2::new(x, y, yaw),
                    parent: 0,
                    primitive: None,
                    cost_m: 0.0,
                }
            })
            .collect();
        let mut b = Buckets::new(1.0, -2.0, 4.0);
        for (i, n) in nodes.iter().enumerate() {
            b.insert(i, &n.pose);
        }
        for _ in 0..300 {
            let (tx, ty) = sample_disc(&mut rng, 1.0, -2.0, 6.0);
            let scan = nodes
                .iter()
                .enumerate()
                .map(|(i, n)| (score(&n.pose, tx, ty), i))
                .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)))
                .map(|(_, i)| i);
            assert_eq!(b.nearest(tx, ty), scan);
        }
    }

    #[test]
    fn growth_respects_radius_safety_and_seed() {
        let prims = primitive_set(&PrimitiveParams::default());
        let limits = Growth {
            max_nodes: 150,
            max_tries: 3000,
            radius_m: 2.0,
            check_step_m: 0.1,
            deadline: Until::never(),
        };
        let grow = |seed| {
            let mut t = Tree::new(Pose2::new(0.0, 0.0, 0.0));
            let mut rng = rng_for(seed, 0);
            // A wall at x = 1 the tree must not cross.
            t.grow(
                &prims,
                limits.clone(),
                &mut rng,
                |r| sample_disc(r, 0.0, 0.0, 2.0),
                |x, _| x < 1.0,
                |_| false,
            );
            t
        };
        let t = grow(7);
        assert!(t.nodes.len() > 50, "{}", t.nodes.len());
        for n in &t.nodes {
            assert!(n.pose.distance_to(0.0, 0.0) <= 2.0 + 1e-9);
            assert!(n.pose.x < 1.0);
        }
        let poses = t.branch_poses(t.nodes.len() - 1, 0.1);
        assert!(poses.iter().all(|p| p.x < 1.0));
        assert_eq!(grow(7).nodes, t.nodes);
        assert_ne!(grow(8).nodes, t.nodes);
    }
}
