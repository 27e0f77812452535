//! A\* over the planning grid (Sec. IV-A: "classical A\* is used for
//! planning the hypotheses"; Sec. IV-C: Stage 3 replans with it).
//!
//! * Graph: 8-connected cell centres; a diagonal move needs both cells it
//!   cuts past to be passable, so a path never squeezes between two blocked
//!   cells.
//! * Cost: travelled distance (1 or √2 cells).
//! * Heuristic: octile distance to the goal centre minus the goal region's
//!   radius scaled by the octile/euclidean ratio bound (1.0824), clamped at
//!   zero. It never overestimates the cost to the nearest goal cell and is
//!   consistent, so the first goal cell popped ends an optimal search.
//! * Ties on f are broken towards larger g (deeper nodes), which keeps the
//!   search narrow in open space without changing the path cost.
//! * Goal region: the cell containing the goal position when it is
//!   passable; otherwise every passable cell whose centre lies within the
//!   radius of the goal position.
//! * The start cell is expanded even when it is not passable itself: the
//!   robot is there, and noise in its footprint must not freeze it.
//!
//! The validity of each pose (no O, at most C_N N in the footprint, U free)
//! is decided beforehand and handed over as a [`Passable`] bit grid, so the
//! search itself does no footprint work. The scratch buffers are kept
//! between calls (generation stamps avoid clearing them).

use crate::bitgrid::BitGrid;
use crate::budget::Until;
use crate::map::GridGeometry;
use std::collections::BinaryHeap;

const SQRT2: f32 = std::f32::consts::SQRT_2;
/// max over directions of octile(v) / |v| = sqrt(4 − 2√2).
const OCTILE_OVER_EUCLID: f64 = 1.082_392_200_292_394;

/// Which cell centres a pose may occupy: a [`BitGrid`] (blocked border, so
/// the search needs no bounds checks) and its transpose, kept in step, on
/// which jump-point search scans columns as rows.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Passable {
    rows: BitGrid,
    cols: BitGrid,
}

impl Passable {
    /// `passable(index)` for every cell of `g` (row-major, unpadded index).
    pub fn from_fn(g: &GridGeometry, passable: impl FnMut(usize) -> bool) -> Self {
        Self::from_rows(BitGrid::from_fn(g.width, g.height, passable))
    }

    /// The cells set in `rows`.
    pub fn from_rows(rows: BitGrid) -> Self {
        let cols = rows.transpose();
        Self { rows, cols }
    }

    /// [`Passable::from_rows`], transposing into `cols` (`height` ×
    /// `width`, overwritten).
    pub fn from_rows_into(rows: BitGrid, mut cols: BitGrid) -> Self {
        rows.transpose_into(&mut cols);
        Self { rows, cols }
    }

    /// The bit grids back (rows, columns), for reuse.
    pub fn into_parts(self) -> (BitGrid, BitGrid) {
        (self.rows, self.cols)
    }

    /// Width of the grid (cells).
    pub fn width(&self) -> usize {
        self.rows.width()
    }

    /// Height of the grid (cells).
    pub fn height(&self) -> usize {
        self.rows.height()
    }

    /// Whether a pose at the centre of cell (ix, iy) is valid.
    pub fn get(&self, ix: usize, iy: usize) -> bool {
        self.rows.get(ix, iy)
    }

    /// The passable cells as one bit grid.
    pub fn rows(&self) -> &BitGrid {
        &self.rows
    }

    /// Marks a cell blocked.
    pub fn block(&mut self, ix: usize, iy: usize) {
        self.set(ix, iy, false);
    }

    /// Marks a cell passable.
    pub fn unblock(&mut self, ix: usize, iy: usize) {
        self.set(ix, iy, true);
    }

    /// Blocks every cell set in `blocked`.
    pub fn block_all(&mut self, blocked: &BitGrid) {
        self.rows.subtract(blocked);
        self.cols = self.rows.transpose();
    }

    fn set(&mut self, ix: usize, iy: usize, value: bool) {
        self.rows.set(ix, iy, value);
        self.cols.set(iy, ix, value);
    }
}

/// The goal region X_goal: a disc around the goal position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GoalRegion {
    /// Centre of the region, x (m).
    pub x: f64,
    /// Centre of the region, y (m).
    pub y: f64,
    /// Radius of the region (m).
    pub radius_m: f64,
}

impl GoalRegion {
    /// Whether the point (x, y) lies in the region.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        (x - self.x).hypot(y - self.y) <= self.radius_m
    }

    /// Grid cells making up the region (centre within the radius, or
    /// containing the goal position).
    pub fn cells(&self, g: &GridGeometry) -> Vec<usize> {
        let mut out = Vec::new();
        // Clamped to the grid, so a huge radius costs the grid, not the disc.
        let reach =
            ((self.radius_m / g.resolution).ceil() + 1.0).min((g.width + g.height) as f64) as i64;
        let (cx, cy) = g.cell_of_signed(self.x, self.y);
        for iy in (cy - reach).max(0)..=(cy + reach).min(g.height as i64 - 1) {
            for ix in (cx - reach).max(0)..=(cx + reach).min(g.width as i64 - 1) {
                let (x, y) = g.center(ix as usize, iy as usize);
                if self.contains(x, y) || (ix == cx && iy == cy) {
                    out.push(g.index(ix as usize, iy as usize));
                }
            }
        }
        out
    }
}

/// A path of cell indices (row-major, unpadded) from start to goal region.
#[derive(Debug, Clone, PartialEq)]
pub struct GridPath {
    /// The cells along the path, from the start's to the goal region's.
    pub cells: Vec<usize>,
    /// Travelled distance through the cell centres (m).
    pub length_m: f64,
}

/// Why a search found no path.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SearchFailure {
    /// The start cell is off the grid.
    StartOffGrid,
    /// No cell of the goal region is passable.
    GoalBlocked,
    /// Every reachable cell was expanded without meeting the goal region.
    NoPath,
    /// The planning call's time budget ran out during the search.
    OutOfTime,
}

/// How successors are generated.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Method {
    /// Every passable neighbour (the textbook A\*).
    Plain,
    /// Jump-point search (Harabor & Grastien 2011), the variant without
    /// corner cutting: the same shortest paths with far fewer heap
    /// operations, since straight and diagonal runs through open space are
    /// scanned rather than queued — 64 cells per step on the bit grids, as
    /// in Harabor & Grastien's block-based JPS (2014). The default.
    #[default]
    JumpPoint,
}

/// Reusable A\* search state, indexed by the passable grid's padded index.
#[derive(Debug, Default)]
pub struct AStar {
    method: Method,
    g: Vec<f32>,
    parent: Vec<u32>,
    stamp: Vec<u32>,
    /// The goal cells of the current search, as rows and as columns.
    goal: Option<(BitGrid, BitGrid)>,
    /// Padded indices set in `goal` (cleared at the next search).
    goal_cells: Vec<usize>,
    generation: u32,
    heap: BinaryHeap<(u64, u32)>,
    expansions: usize,
    /// Searches give up at this instant (the planning call's budget).
    until: Until,
    /// The last question [`AStar::search_carried`] answered, and its answer.
    carried: Option<Carried>,
}

/// One search's question and answer, kept for the next planning call: a
/// search is a pure function of the grid's geometry, the passable grid, the
/// start cell, the goal region and the method (the scratch state is
/// stamped afresh by every search), so the same question has the same
/// answer, and asking it again costs a comparison of the passable grid —
/// 16 032 words, padding included, on a 1000 × 1000 grid — instead of a
/// search.
#[derive(Debug)]
struct Carried {
    geometry: GridGeometry,
    passable: BitGrid,
    start: usize,
    /// The goal region's centre and radius, bit for bit.
    goal: [u64; 3],
    method: Method,
    answer: Result<GridPath, SearchFailure>,
    expansions: usize,
}

impl Carried {
    fn asks(
        &self,
        g: &GridGeometry,
        passable: &Passable,
        start: usize,
        goal: [u64; 3],
        method: Method,
    ) -> bool {
        self.start == start
            && self.goal == goal
            && self.method == method
            && self.geometry == *g
            && self.passable == passable.rows
    }
}

impl AStar {
    /// A search with jump-point successors (the default method).
    pub fn new() -> Self {
        Self::default()
    }

    /// A search using `method` for successors.
    pub fn with_method(method: Method) -> Self {
        Self {
            method,
            ..Self::default()
        }
    }

    /// Searches from now on give up with [`SearchFailure::OutOfTime`] at
    /// `until`.
    pub fn limit(&mut self, until: Until) {
        self.until = until;
    }

    /// Cells expanded by the last search.
    pub fn expansions(&self) -> usize {
        self.expansions
    }

    /// [`AStar::search`], answered from the last call of this method when
    /// that asked the same question — the same geometry, passable grid
    /// (compared word for word), start cell, goal region and method — as a
    /// planner that plans again on an unchanged window, with the robot on
    /// the same cell, does (docs/DESIGN.md §23). The answer is the one the
    /// search would give. A search cut short by the time budget is not
    /// kept: its question is asked again in full.
    pub fn search_carried(
        &mut self,
        g: &GridGeometry,
        passable: &Passable,
        start: usize,
        goal: &GoalRegion,
    ) -> Result<GridPath, SearchFailure> {
        let key = [goal.x.to_bits(), goal.y.to_bits(), goal.radius_m.to_bits()];
        if let Some(c) = &self.carried {
            if c.asks(g, passable, start, key, self.method) {
                self.expansions = c.expansions;
                return c.answer.clone();
            }
        }
        let answer = self.search(g, passable, start, goal);
        if answer != Err(SearchFailure::OutOfTime) {
            // The last copy's allocation, when the grid keeps its size.
            let grid = match self.carried.take() {
                Some(c)
                    if (c.passable.width(), c.passable.height())
                        == (passable.width(), passable.height()) =>
                {
                    let mut grid = c.passable;
                    grid.copy_from(&passable.rows);
                    grid
                }
                _ => passable.rows.clone(),
            };
            self.carried = Some(Carried {
                geometry: *g,
                passable: grid,
                start,
                goal: key,
                method: self.method,
                answer: answer.clone(),
                expansions: self.expansions,
            });
        }
        answer
    }

    /// Sizes the scratch buffers for `passable` (once per map size) and
    /// clears the previous search's goal cells.
    fn prepare(&mut self, passable: &Passable) {
        let n = passable.rows.bits();
        let same = self
            .goal
            .as_ref()
            .is_some_and(|(r, _)| (r.width(), r.height()) == (passable.width(), passable.height()));
        if !same || self.stamp.len() != n {
            self.g = vec![0.0; n];
            self.parent = vec![0; n];
            self.stamp = vec![0; n];
            self.goal = Some((
                BitGrid::new(passable.width(), passable.height()),
                BitGrid::new(passable.height(), passable.width()),
            ));
            self.goal_cells.clear();
            self.generation = 0;
        }
        let (rows, cols) = self.goal.as_mut().expect("sized above");
        for &p in &self.goal_cells {
            let (x, y) = rows.unpad(p);
            rows.set_bit(p, false);
            cols.set(y, x, false);
        }
        self.goal_cells.clear();
        // Two stamps per generation: open (2k) and closed (2k + 1).
        if self.generation >= u32::MAX / 2 - 1 {
            self.stamp.iter_mut().for_each(|s| *s = 0);
            self.generation = 0;
        }
        self.generation += 1;
        self.heap.clear();
        self.expansions = 0;
    }

    /// Shortest 8-connected path from cell `start` (unpadded index) to the
    /// goal region.
    pub fn search(
        &mut self,
        g: &GridGeometry,
        passable: &Passable,
        start: usize,
        goal: &GoalRegion,
    ) -> Result<GridPath, SearchFailure> {
        debug_assert_eq!((passable.width(), passable.height()), (g.width, g.height));
        if start >= g.len() {
            return Err(SearchFailure::StartOffGrid);
        }
        self.prepare(passable);
        let open = self.generation * 2;
        let closed = open + 1;
        let bits = &passable.rows;
        let pw = bits.stride();
        let pad = |i: usize| bits.pad(i % g.width, i / g.width);

        // The goal's own cell, when a pose there is valid, is the only goal
        // cell: the path then ends on the goal rather than at the region's
        // rim, and a local planner's own goal tolerance does not come on top
        // of the region's radius.
        let own = g
            .cell_of(goal.x, goal.y)
            .map(|(ix, iy)| pad(g.index(ix, iy)));
        match own.filter(|&p| bits.get_bit(p)) {
            Some(p) => self.goal_cells.push(p),
            None => self.goal_cells.extend(
                goal.cells(g)
                    .into_iter()
                    .map(pad)
                    .filter(|&p| bits.get_bit(p)),
            ),
        }
        if self.goal_cells.is_empty() {
            return Err(SearchFailure::GoalBlocked);
        }
        {
            let (rows, cols) = self.goal.as_mut().expect("sized by prepare");
            for &p in &self.goal_cells {
                let (x, y) = rows.unpad(p);
                rows.set_bit(p, true);
                cols.set(y, x, true);
            }
        }

        // Heuristic in cell units, from the goal position in cell coordinates.
        let gx = ((goal.x - g.origin_x) / g.resolution - 0.5) as f32;
        let gy = ((goal.y - g.origin_y) / g.resolution - 0.5) as f32;
        let slack = (goal.radius_m / g.resolution * OCTILE_OVER_EUCLID) as f32;
        let h = |ix: u32, iy: u32| -> f32 {
            let dx = (ix as f32 - gx).abs();
            let dy = (iy as f32 - gy).abs();
            let (lo, hi) = if dx < dy { (dx, dy) } else { (dy, dx) };
            (hi + (SQRT2 - 1.0) * lo - slack).max(0.0)
        };
        let key = |f: f32, gv: f32| -> u64 {
            // Min-heap order on (f, −g) folded into one integer; BinaryHeap
            // is a max-heap, hence the complement. Non-negative f32 bit
            // patterns order like the floats.
            !(((f.to_bits() as u64) << 32) | (u32::MAX - gv.to_bits()) as u64)
        };

        let (sx, sy) = g.coords(start);
        let sp = pad(start);
        self.g[sp] = 0.0;
        self.parent[sp] = sp as u32;
        self.stamp[sp] = open;
        let pack = |ix: usize, iy: usize| ((iy as u32) << 16) | ix as u32;
        self.heap
            .push((key(h(sx as u32, sy as u32), 0.0), pack(sx, sy)));

        let offsets: [(isize, isize, f32); 8] = [
            (1, 0, 1.0),
            (-1, 0, 1.0),
            (0, 1, 1.0),
            (0, -1, 1.0),
            (1, 1, SQRT2),
            (-1, 1, SQRT2),
            (1, -1, SQRT2),
            (-1, -1, SQRT2),
        ];
        let pwi = pw as isize;
        let goal_bits = self.goal.take().expect("sized by prepare");
        let lines = jps::Lines {
            rows: &passable.rows,
            cols: &passable.cols,
            goal_rows: &goal_bits.0,
            goal_cols: &goal_bits.1,
        };
        let result = loop {
            let Some((_, xy)) = self.heap.pop() else {
                break Err(SearchFailure::NoPath);
            };
            let ix = (xy & 0xffff) as usize;
            let iy = (xy >> 16) as usize;
            let p = bits.pad(ix, iy);
            if self.stamp[p] == closed {
                continue;
            }
            self.stamp[p] = closed;
            self.expansions += 1;
            // A jump-point expansion can scan whole grid lines (thousands of
            // cells on an open map): look at the clock every 8 expansions.
            if self.expansions.is_multiple_of(8) && self.until.reached() {
                break Err(SearchFailure::OutOfTime);
            }
            if goal_bits.0.get_bit(p) {
                break Ok(self.reconstruct(g, p, bits));
            }
            let gp = self.g[p];
            let relax = |this: &mut Self, q: usize, qx: usize, qy: usize, cost: f32| {
                let sq = this.stamp[q];
                if sq == closed {
                    return;
                }
                let gq = gp + cost;
                if sq == open && gq >= this.g[q] {
                    return;
                }
                this.g[q] = gq;
                this.parent[q] = p as u32;
                this.stamp[q] = open;
                this.heap.push((
                    key(gq + h(qx as u32, qy as u32), gq),
                    ((qy as u32) << 16) | qx as u32,
                ));
            };
            match self.method {
                Method::Plain => {
                    for &(dx, dy, cost) in &offsets {
                        let q = (p as isize + dx + dy * pwi) as usize;
                        if !bits.get_bit(q) {
                            continue;
                        }
                        if dx != 0 && dy != 0 {
                            // No corner cutting.
                            let a = (p as isize + dx) as usize;
                            let b = (p as isize + dy * pwi) as usize;
                            if !(bits.get_bit(a) && bits.get_bit(b)) {
                                continue;
                            }
                        }
                        relax(
                            self,
                            q,
                            (ix as isize + dx) as usize,
                            (iy as isize + dy) as usize,
                            cost,
                        );
                    }
                }
                Method::JumpPoint => {
                    let parent = self.parent[p] as usize;
                    let (dirs, count) = jps::directions(bits, p, parent);
                    for &(dx, dy) in &dirs[..count] {
                        let Some(q) = lines.jump(p, dx, dy) else {
                            continue;
                        };
                        let (qx, qy) = bits.unpad(q);
                        let (ddx, ddy) = (qx.abs_diff(ix) as f32, qy.abs_diff(iy) as f32);
                        // Jump segments are straight or diagonal: octile = exact length.
                        let cost = ddx.max(ddy) + (SQRT2 - 1.0) * ddx.min(ddy);
                        relax(self, q, qx, qy, cost);
                    }
                }
            }
        };
        self.goal = Some(goal_bits);
        result
    }

    fn reconstruct(&self, g: &GridGeometry, goal: usize, bits: &BitGrid) -> GridPath {
        // Parents may be jump points several cells away: fill in the straight
        // or diagonal run between them cell by cell.
        let pw = bits.stride();
        let mut cells = Vec::new();
        let unpad = |p: usize| {
            let (x, y) = bits.unpad(p);
            g.index(x, y)
        };
        let mut p = goal;
        cells.push(unpad(p));
        loop {
            let parent = self.parent[p] as usize;
            if parent == p {
                break;
            }
            let step_x = ((parent % pw) as isize - (p % pw) as isize).signum();
            let step_y = ((parent / pw) as isize - (p / pw) as isize).signum();
            let step = step_x + step_y * pw as isize;
            let mut q = p;
            while q != parent {
                q = (q as isize + step) as usize;
                cells.push(unpad(q));
            }
            p = parent;
        }
        cells.reverse();
        let length_m = f64::from(self.g[goal]) * g.resolution;
        GridPath { cells, length_m }
    }
}

/// Jump-point search without corner cutting, on the padded bit grids (the
/// border is blocked, so no bounds checks are needed).
mod jps {
    use crate::bitgrid::BitGrid;

    /// Successor directions of `p` reached from `parent`: the natural ones
    /// and the forced ones (a neighbour is forced when the cell behind it,
    /// seen from the direction of travel, is blocked). All eight, subject to
    /// the corner rule, at the start.
    pub(super) fn directions(
        bits: &BitGrid,
        p: usize,
        parent: usize,
    ) -> ([(isize, isize); 8], usize) {
        let pw = bits.stride();
        let pwi = pw as isize;
        let at = |dx: isize, dy: isize| bits.get_bit((p as isize + dx + dy * pwi) as usize);
        let diagonal_ok = |dx: isize, dy: isize| at(dx, 0) && at(0, dy);
        let mut out = [(0isize, 0isize); 8];
        let mut n = 0;
        let mut add = |d: (isize, isize)| {
            out[n] = d;
            n += 1;
        };
        if parent == p {
            for d in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
                add(d);
            }
            for (dx, dy) in [(1, 1), (-1, 1), (1, -1), (-1, -1)] {
                if diagonal_ok(dx, dy) {
                    add((dx, dy));
                }
            }
            return (out, n);
        }
        let dx = ((p % pw) as isize - (parent % pw) as isize).signum();
        let dy = ((p / pw) as isize - (parent / pw) as isize).signum();
        match (dx, dy) {
            (0, dy) => {
                add((0, dy));
                for sx in [-1, 1] {
                    if at(sx, 0) && !at(sx, -dy) {
                        add((sx, 0));
                        if diagonal_ok(sx, dy) {
                            add((sx, dy));
                        }
                    }
                }
            }
            (dx, 0) => {
                add((dx, 0));
                for sy in [-1, 1] {
                    if at(0, sy) && !at(-dx, sy) {
                        add((0, sy));
                        if diagonal_ok(dx, sy) {
                            add((dx, sy));
                        }
                    }
                }
            }
            (dx, dy) => {
                add((dx, 0));
                add((0, dy));
                if diagonal_ok(dx, dy) {
                    add((dx, dy));
                }
            }
        }
        (out, n)
    }

    /// The passable and goal cells, as rows and as columns.
    pub(super) struct Lines<'a> {
        pub rows: &'a BitGrid,
        pub cols: &'a BitGrid,
        pub goal_rows: &'a BitGrid,
        pub goal_cols: &'a BitGrid,
    }

    impl Lines<'_> {
        /// Scans from `p` (padded row index) in direction (dx, dy) and
        /// returns the first jump point: a goal cell, a cell with a forced
        /// neighbour, or (diagonally) a cell from which a straight scan
        /// finds one.
        pub(super) fn jump(&self, p: usize, dx: isize, dy: isize) -> Option<usize> {
            let pw = self.rows.stride() as isize;
            if dy == 0 {
                return scan(self.rows, self.goal_rows, p as isize + dx, dx);
            }
            if dx == 0 {
                return self.vertical(p, dy);
            }
            let step = dx + dy * pw;
            let mut q = p as isize;
            loop {
                q += step;
                let c = q as usize;
                if !self.rows.get_bit(c) {
                    return None;
                }
                if self.goal_rows.get_bit(c) {
                    return Some(c);
                }
                if scan(self.rows, self.goal_rows, q + dx, dx).is_some()
                    || self.vertical(c, dy).is_some()
                {
                    return Some(c);
                }
                // The corner rule for the next diagonal step.
                if !(self.rows.get_bit((q + dx) as usize)
                    && self.rows.get_bit((q + dy * pw) as usize))
                {
                    return None;
                }
            }
        }

        /// A straight scan along a column from the cell after `p`, done as a
        /// row scan on the transposed grids.
        fn vertical(&self, p: usize, dy: isize) -> Option<usize> {
            let (x, y) = self.rows.unpad(p);
            let q = self.cols.pad(y, x) as isize;
            scan(self.cols, self.goal_cols, q + dy, dy).map(|c| {
                let (cy, cx) = self.cols.unpad(c);
                self.rows.pad(cx, cy)
            })
        }
    }

    /// The first jump point of a straight scan along a stored row of
    /// `bits`, from padded index `from` on in direction `d` (±1): the first
    /// cell that is blocked (no jump point), a goal cell, or has a forced
    /// neighbour (a passable cell beside it whose predecessor along the
    /// scan is blocked). 64 cells per step: each condition is a word of
    /// bits, and the first set bit of their union is where the scan stops.
    fn scan(bits: &BitGrid, goal: &BitGrid, from: isize, d: isize) -> Option<usize> {
        let s = bits.stride() as isize;
        let mut c = from;
        loop {
            // Window of 64 cells starting at c (d = 1) or ending at c (d = −1).
            let start = if d > 0 { c } else { c - 63 };
            let open = bits.window(start);
            let side = |o: isize| bits.window(start + o) & !bits.window(start + o - d);
            let stop = !open | side(s) | side(-s) | goal.window(start);
            if stop != 0 {
                let q = if d > 0 {
                    c + stop.trailing_zeros() as isize
                } else {
                    c - stop.leading_zeros() as isize
                } as usize;
                return bits.get_bit(q).then_some(q);
            }
            c += 64 * d;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::{DenseGrid, OccupancyMap};

    fn plan(art: &str) -> (Result<GridPath, SearchFailure>, GridGeometry) {
        let m = DenseGrid::from_ascii(art, 1.0).unwrap();
        let g = m.grid.geometry();
        let passable = Passable::from_fn(&g, |i| {
            let (ix, iy) = g.coords(i);
            m.grid.occupancy(ix, iy).is_none_or(|p| p < 0.5)
        });
        let (sx, sy) = m.marks[&'S'];
        let (gx, gy) = m.marks[&'G'];
        let start = g.index(sx as usize, sy as usize);
        let goal = GoalRegion {
            x: gx,
            y: gy,
            radius_m: 0.0,
        };
        (AStar::new().search(&g, &passable, start, &goal), g)
    }

    /// The carried search answers every question as a fresh search does:
    /// over a run of questions drawn from a few grids (one differing from
    /// another in a single cell), starts, goal regions and methods, asked in
    /// random order so that many repeat the last one and many change one
    /// part of it; and a search cut short by the budget is asked again in
    /// full, not answered from the cut.
    #[test]
    fn a_carried_search_answers_as_a_fresh_search_would() {
        let (w, h) = (48usize, 36usize);
        let g = GridGeometry {
            origin_x: -1.0,
            origin_y: 0.5,
            resolution: 0.25,
            width: w,
            height: h,
        };
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = move |n: u64| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state % n
        };
        let blocked: Vec<bool> = (0..w * h).map(|_| next(5) == 0).collect();
        let a = Passable::from_fn(&g, |i| !blocked[i]);
        let mut b = a.clone();
        b.block(20, 18);
        let mut c = a.clone();
        c.unblock(20, 18);
        let grids = [a, b, c];
        let starts = [g.index(1, 1), g.index(2, 1), g.index(30, 5)];
        let goals = [
            GoalRegion {
                x: 10.0,
                y: 8.5,
                radius_m: 0.0,
            },
            GoalRegion {
                x: 10.0,
                y: 8.5,
                radius_m: 0.6,
            },
            GoalRegion {
                x: 10.0 + 1e-9,
                y: 8.5,
                radius_m: 0.6,
            },
        ];
        let mut carried = [AStar::new(), AStar::with_method(Method::Plain)];
        let mut question = (0, 0, 0, 0);
        let (mut repeats, mut found) = (0, 0);
        for _ in 0..400 {
            // Most often the same question, else one part of it changed.
            match next(6) {
                0 => question.0 = next(3) as usize,
                1 => question.1 = next(3) as usize,
                2 => question.2 = next(3) as usize,
                3 => question.3 = next(2) as usize,
                _ => repeats += 1,
            }
            let (p, s, q, m) = question;
            let astar = &mut carried[m];
            let got = astar.search_carried(&g, &grids[p], starts[s], &goals[q]);
            let expansions = astar.expansions();
            let mut fresh = AStar::with_method(astar.method);
            let want = fresh.search(&g, &grids[p], starts[s], &goals[q]);
            assert_eq!(got, want, "question {question:?}");
            assert_eq!(expansions, fresh.expansions(), "question {question:?}");
            found += usize::from(got.is_ok());
        }
        assert!(repeats > 100, "{repeats} repeated questions");
        assert!(found > 100, "{found} questions with a path");

        let mut astar = AStar::new();
        astar.limit(Until::at(Some(std::time::Instant::now())));
        assert_eq!(
            astar.search_carried(&g, &grids[0], starts[0], &goals[0]),
            Err(SearchFailure::OutOfTime)
        );
        astar.limit(Until::never());
        assert_eq!(
            astar.search_carried(&g, &grids[0], starts[0], &goals[0]),
            AStar::new().search(&g, &grids[0], starts[0], &goals[0])
        );
    }

    #[test]
    fn straight_and_diagonal_costs() {
        let (p, _) = plan("S...G");
        assert!((p.unwrap().length_m - 4.0).abs() < 1e-6);
        let (p, _) = plan(
            "
            ...G
            ....
            ....
            S...
            ",
        );
        assert!((p.unwrap().length_m - 3.0 * std::f64::consts::SQRT_2).abs() < 1e-5);
    }

    #[test]
    fn goes_around_walls_without_cutting_corners() {
        let (p, g) = plan(
            "
            S#G
            .#.
            ...
            ",
        );
        let p = p.unwrap();
        // Down two, across two, up two: every diagonal shortcut would cut
        // past the wall's foot or a wall cell.
        assert!((p.length_m - 6.0).abs() < 1e-5, "{}", p.length_m);
        assert_eq!(p.cells.first(), Some(&g.index(0, 2)));
        assert_eq!(p.cells.last(), Some(&g.index(2, 2)));
    }

    #[test]
    fn enclosed_goal_has_no_path() {
        let (p, _) = plan(
            "
            S..###
            ...#G#
            ...###
            ",
        );
        assert_eq!(p, Err(SearchFailure::NoPath));
        let (p, _) = plan("S.#G");
        assert!(p.is_err());
    }

    #[test]
    fn goal_region_is_a_disc() {
        let m = DenseGrid::from_ascii("S.......#", 1.0).unwrap();
        let g = m.grid.geometry();
        let passable = Passable::from_fn(&g, |i| i != 8);
        let goal = GoalRegion {
            x: 8.5,
            y: 0.5,
            radius_m: 2.0,
        };
        let p = AStar::new().search(&g, &passable, 0, &goal).unwrap();
        // The goal cell itself is blocked; the nearest region cell is at x = 6.5.
        assert_eq!(p.cells.last(), Some(&6));
        let goal = GoalRegion {
            x: 8.5,
            y: 0.5,
            radius_m: 0.4,
        };
        assert_eq!(
            AStar::new().search(&g, &passable, 0, &goal),
            Err(SearchFailure::GoalBlocked)
        );
    }

    #[test]
    fn jump_point_search_finds_the_same_lengths_as_plain_astar() {
        let mut state = 99u64;
        let mut rnd = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let mut jps = AStar::with_method(Method::JumpPoint);
        let mut plain = AStar::with_method(Method::Plain);
        for case in 0..3000 {
            // Some grids wider and taller than a word of the bit grids.
            let side = if case % 5 == 0 { 150 } else { 40 };
            let w = 5 + (rnd() % side) as usize;
            let h = 5 + (rnd() % side) as usize;
            let density = rnd() % 45;
            let g = GridGeometry {
                origin_x: 0.0,
                origin_y: 0.0,
                resolution: 1.0,
                width: w,
                height: h,
            };
            let free: Vec<bool> = (0..w * h).map(|_| rnd() % 100 >= density).collect();
            let passable = Passable::from_fn(&g, |i| free[i]);
            let start = (rnd() as usize) % (w * h);
            let goal_cell = (rnd() as usize) % (w * h);
            let (gx, gy) = g.center_of_index(goal_cell);
            let radius_m = [0.0, 0.0, 1.0, 2.5][case % 4];
            let goal = GoalRegion {
                x: gx,
                y: gy,
                radius_m,
            };
            let a = jps.search(&g, &passable, start, &goal);
            let b = plain.search(&g, &passable, start, &goal);
            match (&a, &b) {
                (Ok(a), Ok(b)) => {
                    assert!(
                        (a.length_m - b.length_m).abs() < 1e-3,
                        "case {case}: jps {} vs plain {}",
                        a.length_m,
                        b.length_m
                    );
                    // The filled-in path is connected and as long as claimed.
                    let len: f64 = a
                        .cells
                        .windows(2)
                        .map(|c| {
                            let (x0, y0) = g.coords(c[0]);
                            let (x1, y1) = g.coords(c[1]);
                            let (dx, dy) = (x0.abs_diff(x1), y0.abs_diff(y1));
                            assert!(
                                dx <= 1 && dy <= 1 && dx + dy > 0,
                                "case {case}: gap in path"
                            );
                            if dx + dy == 2 {
                                std::f64::consts::SQRT_2
                            } else {
                                1.0
                            }
                        })
                        .sum();
                    assert!((len - a.length_m).abs() < 1e-3, "case {case}");
                    assert!(
                        a.cells[1..].iter().all(|&c| free[c]),
                        "case {case}: through a blocked cell"
                    );
                }
                _ => assert_eq!(a.is_ok(), b.is_ok(), "case {case}: {a:?} vs {b:?}"),
            }
        }
    }

    #[test]
    fn matches_dijkstra_on_a_random_maze() {
        // Optimality check against an independent Dijkstra on the same graph.
        let w = 40;
        let h = 30;
        let g = GridGeometry {
            origin_x: 0.0,
            origin_y: 0.0,
            resolution: 1.0,
            width: w,
            height: h,
        };
        let mut state = 12345u64;
        let mut rnd = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let free: Vec<bool> = (0..w * h).map(|i| i == 0 || rnd() % 100 >= 28).collect();
        let passable = Passable::from_fn(&g, |i| free[i]);
        let mut astar = AStar::new();
        for goal_cell in [w * h - 1, w * 20 + 33, 17] {
            if !free[goal_cell] {
                continue;
            }
            let (gx, gy) = g.center_of_index(goal_cell);
            let goal = GoalRegion {
                x: gx,
                y: gy,
                radius_m: 0.0,
            };
            let ours = astar
                .search(&g, &passable, 0, &goal)
                .ok()
                .map(|p| p.length_m);
            let succ = |&(x, y): &(usize, usize)| {
                let mut v = Vec::new();
                for (dx, dy, c) in [
                    (1i64, 0i64, 1000u64),
                    (-1, 0, 1000),
                    (0, 1, 1000),
                    (0, -1, 1000),
                    (1, 1, 1414),
                    (-1, 1, 1414),
                    (1, -1, 1414),
                    (-1, -1, 1414),
                ] {
                    let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                    let ok = |x: i64, y: i64| {
                        x >= 0
                            && y >= 0
                            && (x as usize) < w
                            && (y as usize) < h
                            && free[y as usize * w + x as usize]
                    };
                    if ok(nx, ny)
                        && (dx == 0
                            || dy == 0
                            || (ok(x as i64 + dx, y as i64) && ok(x as i64, y as i64 + dy)))
                    {
                        v.push(((nx as usize, ny as usize), c));
                    }
                }
                v
            };
            let target = g.coords(goal_cell);
            let theirs = pathfinding::prelude::dijkstra(&(0, 0), succ, |p| *p == target)
                .map(|(_, c)| c as f64 / 1000.0);
            match (ours, theirs) {
                (Some(a), Some(b)) => assert!((a - b).abs() < 0.01 * b.max(1.0), "{a} vs {b}"),
                (a, b) => assert_eq!(a.is_some(), b.is_some()),
            }
        }
    }
}
