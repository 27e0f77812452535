//! Pictures of maps and plans: a world-coordinate canvas with the paper's
//! figure-1 colours, a legend and a metre scale, saved as PNG.
//!
//! Text and shapes come from `embedded-graphics` (built-in bitmap fonts, so
//! no font file is needed); `image` encodes the PNG.

use embedded_graphics::mono_font::{ascii::FONT_6X10, MonoTextStyle};
use embedded_graphics::pixelcolor::Rgb888;
use embedded_graphics::prelude::*;
use embedded_graphics::primitives::{Circle, Line, PrimitiveStyle, Rectangle};
use embedded_graphics::text::{Baseline, Text};
use image::{Rgb, RgbImage};
use nbv_core::cells::CellClass;
use nbv_core::report::CellsReport;
use nbv_core::Pose2;
use std::path::Path;

/// Colours (figure 1 of the paper, on a white page).
pub mod colors {
    use embedded_graphics::pixelcolor::Rgb888;
    pub const BACKGROUND: Rgb888 = Rgb888::new(255, 255, 255);
    pub const FREE: Rgb888 = Rgb888::new(250, 250, 250);
    pub const OBSTACLE: Rgb888 = Rgb888::new(60, 60, 60);
    pub const UNCERTAIN: Rgb888 = Rgb888::new(110, 170, 255);
    pub const UNKNOWN: Rgb888 = Rgb888::new(255, 200, 220);
    pub const HYPOTHESIS: Rgb888 = Rgb888::new(20, 60, 200);
    pub const CANDIDATE: Rgb888 = Rgb888::new(150, 60, 190);
    pub const NBV: Rgb888 = Rgb888::new(220, 20, 20);
    pub const NBV_OPT: Rgb888 = Rgb888::new(230, 120, 0);
    pub const RRT: Rgb888 = Rgb888::new(40, 170, 60);
    pub const START: Rgb888 = Rgb888::new(255, 140, 0);
    pub const GOAL: Rgb888 = Rgb888::new(230, 190, 0);
    pub const TRUTH: Rgb888 = Rgb888::new(0, 0, 0);
    pub const TRAJECTORY: Rgb888 = Rgb888::new(0, 150, 150);
    pub const TEXT: Rgb888 = Rgb888::new(0, 0, 0);
}

/// A canvas showing the world rectangle `bounds` at `px_per_m`, with a
/// strip on the right for the legend.
pub struct Canvas {
    image: RgbImage,
    bounds: [f64; 4],
    px_per_m: f64,
    map_width_px: u32,
    map_height_px: u32,
    legend: Vec<(Rgb888, String)>,
    /// Draw a metre scale under the map (off for charts).
    pub scale_bar: bool,
}

impl OriginDimensions for Canvas {
    fn size(&self) -> Size {
        Size::new(self.image.width(), self.image.height())
    }
}

impl DrawTarget for Canvas {
    type Color = Rgb888;
    type Error = std::convert::Infallible;

    fn draw_iter<I: IntoIterator<Item = Pixel<Rgb888>>>(
        &mut self,
        pixels: I,
    ) -> Result<(), Self::Error> {
        for Pixel(p, c) in pixels {
            if p.x >= 0
                && p.y >= 0
                && (p.x as u32) < self.image.width()
                && (p.y as u32) < self.image.height()
            {
                self.image
                    .put_pixel(p.x as u32, p.y as u32, Rgb([c.r(), c.g(), c.b()]));
            }
        }
        Ok(())
    }
}

const LEGEND_PX: u32 = 190;
const MARGIN_PX: u32 = 30;

impl Canvas {
    pub fn new(bounds: [f64; 4], px_per_m: f64) -> Self {
        let map_width_px = ((bounds[2] - bounds[0]) * px_per_m).ceil().max(1.0) as u32;
        let map_height_px = ((bounds[3] - bounds[1]) * px_per_m).ceil().max(1.0) as u32;
        let image = RgbImage::from_pixel(
            map_width_px + LEGEND_PX,
            map_height_px + MARGIN_PX,
            Rgb([255, 255, 255]),
        );
        Self {
            image,
            bounds,
            px_per_m,
            map_width_px,
            map_height_px,
            legend: Vec::new(),
            scale_bar: true,
        }
    }

    /// Pixel of a world point.
    pub fn px(&self, x: f64, y: f64) -> Point {
        Point::new(
            ((x - self.bounds[0]) * self.px_per_m) as i32,
            ((self.bounds[3] - y) * self.px_per_m) as i32,
        )
    }

    /// Fills a world rectangle.
    pub fn fill_rect(&mut self, min: (f64, f64), max: (f64, f64), color: Rgb888) {
        let a = self.px(min.0, max.1);
        let b = self.px(max.0, min.1);
        let size = Size::new((b.x - a.x).max(1) as u32, (b.y - a.y).max(1) as u32);
        let _ = Rectangle::new(a, size)
            .into_styled(PrimitiveStyle::with_fill(color))
            .draw(self);
    }

    pub fn outline_rect(&mut self, min: (f64, f64), max: (f64, f64), color: Rgb888, width: u32) {
        let a = self.px(min.0, max.1);
        let b = self.px(max.0, min.1);
        let size = Size::new((b.x - a.x).max(1) as u32, (b.y - a.y).max(1) as u32);
        let _ = Rectangle::new(a, size)
            .into_styled(PrimitiveStyle::with_stroke(color, width))
            .draw(self);
    }

    /// The classified grid, one rectangle per cell.
    ///
    /// Each cell edge is turned into a pixel once, and a cell spans from
    /// its own edge to its neighbour's: rounding both corners of every cell
    /// on its own (x and x + resolution) rounds a shared edge two ways where
    /// the scale is no multiple of the cell size, and left 1-pixel seams of
    /// background in regular columns across the picture.
    pub fn cells(&mut self, cells: &CellsReport) {
        let g = cells.geometry;
        let columns: Vec<i32> = (0..=g.width)
            .map(|ix| self.px(g.origin_x + ix as f64 * g.resolution, 0.0).x)
            .collect();
        let rows: Vec<i32> = (0..=g.height)
            .map(|iy| self.px(0.0, g.origin_y + iy as f64 * g.resolution).y)
            .collect();
        for iy in 0..g.height {
            for ix in 0..g.width {
                let color = match cells.classes[g.index(ix, iy)] {
                    CellClass::Free => colors::FREE,
                    CellClass::Obstacle => colors::OBSTACLE,
                    CellClass::Uncertain => colors::UNCERTAIN,
                    CellClass::Unknown => colors::UNKNOWN,
                };
                // Rows count down the picture: cell iy lies between row
                // edges iy + 1 (its top) and iy.
                let (left, top) = (columns[ix], rows[iy + 1]);
                let size = Size::new(
                    (columns[ix + 1] - left).max(1) as u32,
                    (rows[iy] - top).max(1) as u32,
                );
                let _ = Rectangle::new(Point::new(left, top), size)
                    .into_styled(PrimitiveStyle::with_fill(color))
                    .draw(self);
            }
        }
    }

    pub fn line(&mut self, a: (f64, f64), b: (f64, f64), color: Rgb888, width: u32) {
        let (pa, pb) = (self.px(a.0, a.1), self.px(b.0, b.1));
        let _ = Line::new(pa, pb)
            .into_styled(PrimitiveStyle::with_stroke(color, width))
            .draw(self);
    }

    pub fn polyline(&mut self, pts: &[(f64, f64)], color: Rgb888, width: u32) {
        for w in pts.windows(2) {
            self.line(w[0], w[1], color, width);
        }
    }

    pub fn disc(&mut self, c: (f64, f64), diameter_px: u32, color: Rgb888) {
        let p = self.px(c.0, c.1) - Point::new(diameter_px as i32 / 2, diameter_px as i32 / 2);
        let _ = Circle::new(p, diameter_px)
            .into_styled(PrimitiveStyle::with_fill(color))
            .draw(self);
    }

    pub fn ring(&mut self, c: (f64, f64), radius_m: f64, color: Rgb888, width: u32) {
        let d = (2.0 * radius_m * self.px_per_m).max(3.0) as u32;
        let p = self.px(c.0, c.1) - Point::new(d as i32 / 2, d as i32 / 2);
        let _ = Circle::new(p, d)
            .into_styled(PrimitiveStyle::with_stroke(color, width))
            .draw(self);
    }

    /// A pose: a dot with a heading tick of `length_m`.
    pub fn pose(&mut self, p: &Pose2, length_m: f64, color: Rgb888, dot_px: u32) {
        self.disc((p.x, p.y), dot_px, color);
        self.line(
            (p.x, p.y),
            (p.x + length_m * p.yaw.cos(), p.y + length_m * p.yaw.sin()),
            color,
            2,
        );
    }

    pub fn text(&mut self, at: Point, s: &str, color: Rgb888) {
        let style = MonoTextStyle::new(&FONT_6X10, color);
        let _ = Text::with_baseline(s, at, style, Baseline::Top).draw(self);
    }

    /// Adds a legend entry (drawn by [`Canvas::save`]).
    pub fn legend(&mut self, color: Rgb888, label: impl Into<String>) {
        self.legend.push((color, label.into()));
    }

    fn finish(&mut self) {
        let x0 = self.map_width_px as i32 + 10;
        let entries = std::mem::take(&mut self.legend);
        for (k, (color, label)) in entries.iter().enumerate() {
            let y = 10 + 16 * k as i32;
            let _ = Rectangle::new(Point::new(x0, y), Size::new(12, 12))
                .into_styled(PrimitiveStyle::with_fill(*color))
                .draw(self);
            let _ = Rectangle::new(Point::new(x0, y), Size::new(12, 12))
                .into_styled(PrimitiveStyle::with_stroke(colors::TEXT, 1))
                .draw(self);
            self.text(Point::new(x0 + 18, y + 1), label, colors::TEXT);
        }
        if self.scale_bar {
            self.draw_scale_bar();
        }
        // Frame of the map area.
        let _ = Rectangle::new(
            Point::zero(),
            Size::new(self.map_width_px, self.map_height_px),
        )
        .into_styled(PrimitiveStyle::with_stroke(colors::TEXT, 1))
        .draw(self);
    }

    fn draw_scale_bar(&mut self) {
        // Scale bar: the largest of 10, 5, 2, 1, 0.5 m that fits a quarter of the width.
        let width_m = self.map_width_px as f64 / self.px_per_m;
        let bar_m = [10.0, 5.0, 2.0, 1.0, 0.5]
            .into_iter()
            .find(|m| *m <= width_m / 4.0)
            .unwrap_or(0.5);
        let y = self.map_height_px as i32 + 14;
        let len = (bar_m * self.px_per_m) as i32;
        let _ = Line::new(Point::new(10, y), Point::new(10 + len, y))
            .into_styled(PrimitiveStyle::with_stroke(colors::TEXT, 3))
            .draw(self);
        for x in [10, 10 + len] {
            let _ = Line::new(Point::new(x, y - 5), Point::new(x, y + 5))
                .into_styled(PrimitiveStyle::with_stroke(colors::TEXT, 1))
                .draw(self);
        }
        self.text(
            Point::new(16 + len, y - 5),
            &format!("{bar_m} m"),
            colors::TEXT,
        );
        // Frame of the map area.
        let _ = Rectangle::new(
            Point::zero(),
            Size::new(self.map_width_px, self.map_height_px),
        )
        .into_styled(PrimitiveStyle::with_stroke(colors::TEXT, 1))
        .draw(self);
    }

    /// Draws the legend and scale, then writes the PNG.
    pub fn save(mut self, path: &Path) -> Result<(), String> {
        self.finish();
        self.image
            .save(path)
            .map_err(|e| format!("{}: {e}", path.display()))
    }

    /// The finished image (legend and scale drawn).
    pub fn into_image(mut self) -> RgbImage {
        self.finish();
        self.image
    }
}

/// A picture of one planning decision: the classified grid, the candidate
/// RRT, the hypotheses, the candidates, the chosen NBV pose with its
/// segment, start and goal.
pub fn report_picture(
    report: &nbv_core::Report,
    start: &Pose2,
    goal: (f64, f64),
    goal_radius_m: f64,
) -> Option<Canvas> {
    let cells = report.cells.as_ref()?;
    let px_per_m = (900.0
        / (cells.geometry.width.max(cells.geometry.height) as f64 * cells.geometry.resolution))
        .clamp(8.0, 60.0);
    let mut c = Canvas::new(cells.geometry.bounds(), px_per_m);
    c.cells(cells);
    c.legend(colors::FREE, "free (F)");
    c.legend(colors::OBSTACLE, "obstacle (O)");
    c.legend(colors::UNCERTAIN, "uncertain (N)");
    c.legend(colors::UNKNOWN, "unknown (U)");
    if !report.rrt_edges.is_empty() {
        for e in &report.rrt_edges {
            c.line((e[0], e[1]), (e[2], e[3]), colors::RRT, 1);
        }
        c.legend(colors::RRT, "candidate RRT");
    }
    for (k, h) in report.hypotheses.iter().enumerate() {
        let pts: Vec<(f64, f64)> = h.poses.iter().map(|p| (p.x, p.y)).collect();
        c.polyline(&pts, colors::HYPOTHESIS, 3);
        if let Some(last) = pts.get(pts.len() / 2) {
            let at = c.px(last.0, last.1) + Point::new(6, -12);
            c.text(
                at,
                &format!("H{} {:.1} m", k + 1, h.length_m),
                colors::HYPOTHESIS,
            );
        }
    }
    if !report.hypotheses.is_empty() {
        c.legend(colors::HYPOTHESIS, "path hypotheses");
    }
    if !report.candidates.is_empty() {
        for cand in &report.candidates {
            c.disc((cand.pose.x, cand.pose.y), 5, colors::CANDIDATE);
        }
        c.legend(
            colors::CANDIDATE,
            format!("candidates ({})", report.candidates.len()),
        );
    }
    if let Some(nbv) = &report.nbv {
        let pts: Vec<(f64, f64)> = nbv.segment.iter().map(|p| (p.x, p.y)).collect();
        c.polyline(&pts, colors::NBV, 3);
        c.pose(&nbv.pose, 0.6, colors::NBV, 11);
        c.legend(colors::NBV, format!("NBV (J = {:.2})", nbv.score.j));
    }
    c.pose(start, 0.6, colors::START, 11);
    c.legend(colors::START, "start");
    c.ring(goal, goal_radius_m.max(0.1), colors::GOAL, 3);
    c.disc(goal, 7, colors::GOAL);
    c.legend(colors::GOAL, "goal");
    Some(c)
}

/// A picture of an episode: the final map's classified cells, the true
/// obstacles outlined, the trajectory, the hypotheses and NBV poses the
/// planner chose, start and goal.
pub fn episode_picture(
    world: &crate::world::World,
    result: &crate::episode::EpisodeResult,
    trace: &crate::episode::EpisodeTrace,
    thresholds: nbv_core::Thresholds,
) -> Canvas {
    let b = world.bounds;
    let mut c = Canvas::new(b, 900.0 / (b[2] - b[0]).max(b[3] - b[1]));
    c.fill_rect((b[0], b[1]), (b[2], b[3]), colors::UNKNOWN);
    c.legend(colors::UNKNOWN, "unknown (U)");
    if let Some(map) = &trace.final_map {
        if let Ok(classes) = nbv_core::ClassGrid::classify(map, thresholds) {
            let report = CellsReport {
                geometry: *classes.geometry(),
                classes: classes.shared_classes(),
            };
            c.cells(&report);
        }
    }
    c.legend(colors::FREE, "free (F)");
    c.legend(colors::OBSTACLE, "obstacle (O)");
    c.legend(colors::UNCERTAIN, "uncertain (N)");
    for bx in &world.boxes {
        c.outline_rect(
            (bx.min[0], bx.min[1]),
            (bx.max[0], bx.max[1]),
            colors::TRUTH,
            2,
        );
    }
    c.legend(colors::TRUTH, "true obstacles");
    for hyps in &trace.hypotheses {
        for h in hyps {
            let pts: Vec<(f64, f64)> = h.iter().map(|p| (p.x, p.y)).collect();
            c.polyline(&pts, colors::HYPOTHESIS, 2);
        }
    }
    if !trace.hypotheses.is_empty() {
        c.legend(colors::HYPOTHESIS, "hypotheses at Stage 1");
    }
    let pts: Vec<(f64, f64)> = trace.trajectory.iter().map(|p| (p.x, p.y)).collect();
    c.polyline(&pts, colors::TRAJECTORY, 3);
    c.legend(
        colors::TRAJECTORY,
        format!("trajectory ({:.1} m)", result.distance_m),
    );
    for p in &trace.nbv_poses {
        c.pose(p, 0.6, colors::NBV, 11);
    }
    if !trace.nbv_poses.is_empty() {
        c.legend(colors::NBV, "NBV pose");
    }
    if let Some(s) = trace.trajectory.first() {
        c.pose(s, 0.6, colors::START, 11);
    }
    c.legend(colors::START, "start");
    c.ring(world.goal, world.goal_radius_m, colors::GOAL, 3);
    c.legend(colors::GOAL, "goal");
    let title = format!(
        "{} | {} | noise {} | {:?}: {}",
        result.world,
        result.planner.label(),
        result.noise,
        result.outcome,
        result.reason.chars().take(60).collect::<String>()
    );
    c.text(Point::new(6, 6), &title, colors::TEXT);
    c
}

/// A bar chart of an experiment: mean distance over successes with its
/// 95 % CI per group and planner, S / U / F under each bar, one panel per
/// noise level.
pub fn experiment_chart(results: &crate::experiment::Results) -> Canvas {
    use crate::episode::PlannerKind;
    let noises: Vec<String> = results.rows.iter().fold(Vec::new(), |mut v, r| {
        if !v.contains(&r.noise) {
            v.push(r.noise.clone());
        }
        v
    });
    let groups: Vec<String> = results.rows.iter().fold(Vec::new(), |mut v, r| {
        if !v.contains(&r.group) {
            v.push(r.group.clone());
        }
        v
    });
    let planners: Vec<PlannerKind> = results.rows.iter().fold(Vec::new(), |mut v, r| {
        if !v.contains(&r.planner) {
            v.push(r.planner);
        }
        v
    });
    let ymax = results
        .rows
        .iter()
        .filter_map(|r| Some(r.distance_mean_m? + r.distance_ci95_m.unwrap_or(0.0)))
        .fold(1.0, f64::max)
        * 1.15;
    let per_group = planners.len() as f64 + 1.0;
    let per_noise = groups.len() as f64 * per_group + 1.0;
    let width = noises.len() as f64 * per_noise;
    // Canvas units: x in bars, y in metres scaled so the plot is twice as
    // wide as it is tall.
    let k = 0.5 * width / ymax;
    let height = ymax * k;
    let mut c = Canvas::new(
        [0.0, -0.12 * height, width, height],
        (900.0 / width).clamp(20.0, 120.0),
    );
    c.scale_bar = false;
    let y = |m: f64| m * k;
    let colour = |p: PlannerKind| match p {
        PlannerKind::Nbv => colors::NBV,
        PlannerKind::NbvOpt => colors::NBV_OPT,
        PlannerKind::B35 => colors::HYPOTHESIS,
        PlannerKind::B7 => colors::RRT,
    };
    // Horizontal grid lines every 5 m.
    let mut m = 0.0;
    while m <= ymax {
        c.line((0.0, y(m)), (width, y(m)), Rgb888::new(225, 225, 225), 1);
        let at = c.px(0.0, y(m)) + Point::new(2, -11);
        c.text(at, &format!("{m:.0} m"), colors::TEXT);
        m += 5.0;
    }
    for (ni, noise) in noises.iter().enumerate() {
        let x0 = ni as f64 * per_noise + 0.5;
        let at = c.px(x0, y(ymax)) + Point::new(0, 2);
        c.text(at, &format!("{noise} noise"), colors::TEXT);
        for (gi, group) in groups.iter().enumerate() {
            let gx = x0 + gi as f64 * per_group;
            let at = c.px(gx, 0.0) + Point::new(0, 26);
            c.text(at, group, colors::TEXT);
            for (pi, planner) in planners.iter().enumerate() {
                let Some(r) = results
                    .rows
                    .iter()
                    .find(|r| &r.noise == noise && &r.group == group && r.planner == *planner)
                else {
                    continue;
                };
                let bx = gx + pi as f64;
                if let Some(mean) = r.distance_mean_m {
                    c.fill_rect((bx + 0.1, 0.0), (bx + 0.9, y(mean)), colour(*planner));
                    if let Some(ci) = r.distance_ci95_m {
                        c.line(
                            (bx + 0.5, y(mean - ci)),
                            (bx + 0.5, y(mean + ci)),
                            colors::TEXT,
                            2,
                        );
                        c.line(
                            (bx + 0.35, y(mean + ci)),
                            (bx + 0.65, y(mean + ci)),
                            colors::TEXT,
                            2,
                        );
                        c.line(
                            (bx + 0.35, y(mean - ci)),
                            (bx + 0.65, y(mean - ci)),
                            colors::TEXT,
                            2,
                        );
                    }
                }
                let at = c.px(bx + 0.05, 0.0) + Point::new(0, 4);
                c.text(
                    at,
                    &format!("{}/{}/{}", r.success, r.unreachable, r.failure),
                    colors::TEXT,
                );
            }
        }
    }
    for p in &planners {
        c.legend(colour(*p), format!("{} distance", p.label()));
    }
    c.legend(colors::TEXT, "95 % CI; S/U/F below");
    c
}

/// A picture of a world: its boxes, start poses (by group) and goal region.
pub fn world_picture(world: &crate::world::World) -> Canvas {
    let b = world.bounds;
    let mut c = Canvas::new(b, 600.0 / (b[2] - b[0]).max(b[3] - b[1]));
    // 1 m grid, as in the paper's figure of the environments.
    let mut x = b[0].ceil();
    while x <= b[2] {
        c.line((x, b[1]), (x, b[3]), Rgb888::new(230, 230, 230), 1);
        x += 1.0;
    }
    let mut y = b[1].ceil();
    while y <= b[3] {
        c.line((b[0], y), (b[2], y), Rgb888::new(230, 230, 230), 1);
        y += 1.0;
    }
    for bx in &world.boxes {
        c.fill_rect(
            (bx.min[0], bx.min[1]),
            (bx.max[0], bx.max[1]),
            colors::OBSTACLE,
        );
    }
    c.legend(colors::OBSTACLE, "obstacles (1 m tall)");
    let palette = [
        colors::HYPOTHESIS,
        colors::CANDIDATE,
        colors::START,
        colors::RRT,
    ];
    let groups = crate::experiment::group_order(world);
    for (gi, g) in groups.iter().enumerate() {
        let color = palette[gi % palette.len()];
        for s in world.starts.iter().filter(|s| &s.group == g) {
            c.pose(&s.pose, 0.4, color, 9);
        }
        c.legend(color, format!("starts: {g}"));
    }
    c.ring(world.goal, world.goal_radius_m, colors::GOAL, 3);
    c.disc(world.goal, 7, colors::GOAL);
    c.legend(
        colors::GOAL,
        format!("goal ({}, {})", world.goal.0, world.goal.1),
    );
    c.text(
        Point::new(6, 6),
        &format!("{} world", world.name),
        colors::TEXT,
    );
    c
}

#[cfg(test)]
mod tests {
    use super::*;
    use nbv_core::map::GridGeometry;
    use std::sync::Arc;

    /// Cells tile the picture whatever the scale: on a real map at 0.08 m
    /// the picture's scale is no multiple of the cell size, and edges
    /// rounded cell by cell left 1-pixel seams of background between cells.
    #[test]
    fn cells_tile_the_picture_at_any_scale() {
        let geometry = GridGeometry {
            origin_x: -3.37,
            origin_y: 11.93,
            resolution: 0.08,
            width: 137,
            height: 61,
        };
        let cells = CellsReport {
            geometry,
            classes: Arc::new(vec![CellClass::Unknown; geometry.width * geometry.height]),
        };
        for px_per_m in [8.0, 12.5, 13.7, 25.0, 30.0, 37.5, 60.0] {
            let mut c = Canvas::new(geometry.bounds(), px_per_m);
            c.cells(&cells);
            let (w, h) = (c.map_width_px, c.map_height_px);
            let image = c.image.clone();
            let unknown = Rgb([
                colors::UNKNOWN.r(),
                colors::UNKNOWN.g(),
                colors::UNKNOWN.b(),
            ]);
            // Every pixel the grid covers (the last row and column may be
            // a partial pixel the rounding up of the canvas added).
            for y in 0..h - 1 {
                for x in 0..w - 1 {
                    assert_eq!(
                        *image.get_pixel(x, y),
                        unknown,
                        "background at pixel ({x}, {y}) at {px_per_m} px/m"
                    );
                }
            }
        }
    }
}
