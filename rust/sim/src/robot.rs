//! The robot: unicycle kinematics with Jackal-like limits, and a local
//! controller that tracks the global plan (pure pursuit, turning in place
//! when the plan points far off its heading, and turning to the plan's
//! final heading at its end — as move_base's local planner does).

use crate::world::World;
use nbv_core::geometry::{angle_diff, wrap_angle};
use nbv_core::Pose2;
use serde::{Deserialize, Serialize};

/// The robot's outline against the true world, centred on its pose.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Body {
    /// A disc (m): the experiments' robot, which the planners also see as
    /// a disc (`footprint_radius_m`).
    Disc { radius_m: f64 },
    /// A rectangle, `length_m` along the heading by `width_m` (m): the
    /// robot that move_base's local planners see through their footprint.
    /// Its corners reach further than its sides, so turning beside a wall
    /// can be blocked, as on the real robot.
    Rectangle { length_m: f64, width_m: f64 },
}

impl Body {
    /// A Clearpath Jackal's body.
    pub const JACKAL: Body = Body::Rectangle {
        length_m: 0.51,
        width_m: 0.43,
    };

    /// The largest disc inside the body (m): the clearance a start needs in
    /// every heading.
    pub fn inscribed_radius_m(&self) -> f64 {
        match *self {
            Body::Disc { radius_m } => radius_m,
            Body::Rectangle { length_m, width_m } => 0.5 * length_m.min(width_m),
        }
    }

    /// Whether the body at `pose` overlaps a box or leaves the world.
    pub fn touches(&self, pose: &Pose2, world: &World) -> bool {
        match *self {
            Body::Disc { radius_m } => world.collides(pose.x, pose.y, radius_m),
            Body::Rectangle { length_m, width_m } => {
                world.rectangle_collides(pose, 0.5 * length_m, 0.5 * width_m)
            }
        }
    }
}

/// Kinematic limits and size.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotModel {
    pub body: Body,
    pub max_speed_mps: f64,
    pub max_turn_rps: f64,
    pub max_accel_mps2: f64,
    pub max_turn_accel_rps2: f64,
}

impl Default for RobotModel {
    fn default() -> Self {
        Self {
            body: Body::Disc { radius_m: 0.25 },
            max_speed_mps: 0.8,
            max_turn_rps: 1.5,
            max_accel_mps2: 1.5,
            max_turn_accel_rps2: 4.0,
        }
    }
}

/// Controller gains.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerParams {
    pub lookahead_m: f64,
    /// Turn in place when the target is more than this far off the heading (rad).
    pub rotate_in_place_rad: f64,
    /// Within this of the plan's end, turn to its final heading (m).
    pub end_tolerance_m: f64,
    pub end_yaw_tolerance_rad: f64,
}

impl Default for ControllerParams {
    fn default() -> Self {
        Self {
            lookahead_m: 0.6,
            rotate_in_place_rad: 1.0,
            end_tolerance_m: 0.12,
            end_yaw_tolerance_rad: 0.1,
        }
    }
}

impl RobotModel {
    /// A Jackal: its rectangular body with the default limits (the ROS
    /// simulator node's robot, driven by move_base's local planners).
    pub fn jackal() -> Self {
        Self {
            body: Body::JACKAL,
            ..Self::default()
        }
    }
}

/// The robot's state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Robot {
    pub pose: Pose2,
    pub v: f64,
    pub w: f64,
    /// Steps refused because the body would have touched a box (a
    /// simulated bumper: a local planner that keeps its footprint clear of
    /// obstacles never makes one).
    pub contacts: u64,
}

impl Robot {
    pub fn new(pose: Pose2) -> Self {
        Self {
            pose,
            v: 0.0,
            w: 0.0,
            contacts: 0,
        }
    }

    /// The velocity command towards the plan: pure pursuit, checked against
    /// the obstacles around the robot as a local planner checks its local
    /// costmap (near obstacles are seen without noise). When the command
    /// would hit something within the horizon, shorter lookaheads (tracking
    /// the plan more tightly round a corner) and then turning in place are
    /// tried.
    pub fn command(
        &self,
        plan: &[Pose2],
        model: &RobotModel,
        c: &ControllerParams,
        world: &World,
    ) -> (f64, f64) {
        self.command_from(&self.pose, plan, model, c, world)
    }

    /// [`Robot::command`] for a robot that believes it is at `believed`:
    /// the plan (in the map frame) is tracked from the believed pose, while
    /// the collision check, like a local costmap's sensors, sees the true
    /// surroundings.
    pub fn command_from(
        &self,
        believed: &Pose2,
        plan: &[Pose2],
        model: &RobotModel,
        c: &ControllerParams,
        world: &World,
    ) -> (f64, f64) {
        const HORIZON_S: f64 = 0.6;
        let mut fallback = (0.0, 0.0);
        let tracker = Robot {
            pose: *believed,
            ..*self
        };
        for scale in [1.0, 0.5, 0.25] {
            let cmd = tracker.pursuit(
                plan,
                model,
                &ControllerParams {
                    lookahead_m: c.lookahead_m * scale,
                    ..*c
                },
            );
            if cmd.0 == 0.0 || !self.predicts_collision(cmd, HORIZON_S, model, world) {
                return cmd; // turning in place is always safe
            }
            fallback = (0.0, cmd.1.signum() * model.max_turn_rps * 0.5);
        }
        fallback
    }

    fn predicts_collision(
        &self,
        cmd: (f64, f64),
        horizon_s: f64,
        model: &RobotModel,
        world: &World,
    ) -> bool {
        let mut p = self.pose;
        let dt = 0.05;
        let steps = (horizon_s / dt).ceil() as usize;
        (0..steps).any(|_| {
            p = Pose2::new(
                p.x + cmd.0 * dt * p.yaw.cos(),
                p.y + cmd.0 * dt * p.yaw.sin(),
                p.yaw + cmd.1 * dt,
            );
            model.body.touches(&p, world)
        })
    }

    /// Pure pursuit towards the plan.
    fn pursuit(&self, plan: &[Pose2], model: &RobotModel, c: &ControllerParams) -> (f64, f64) {
        let Some(last) = plan.last() else {
            return (0.0, 0.0);
        };
        let p = self.pose;
        if p.distance(last) <= c.end_tolerance_m {
            let err = wrap_angle(last.yaw - p.yaw);
            if err.abs() <= c.end_yaw_tolerance_rad {
                return (0.0, 0.0);
            }
            return (
                0.0,
                (2.0 * err).clamp(-model.max_turn_rps, model.max_turn_rps),
            );
        }
        // Closest plan pose, then the first pose a lookahead further on.
        let closest = plan
            .iter()
            .enumerate()
            .min_by(|a, b| p.distance(a.1).total_cmp(&p.distance(b.1)))
            .map_or(0, |(i, _)| i);
        let target = plan[closest..]
            .iter()
            .find(|q| p.distance(q) >= c.lookahead_m)
            .unwrap_or(last);
        let bearing = (target.y - p.y).atan2(target.x - p.x);
        let alpha = wrap_angle(bearing - p.yaw);
        if alpha.abs() > c.rotate_in_place_rad {
            return (0.0, model.max_turn_rps * alpha.signum());
        }
        let l = p.distance(target).max(1e-3);
        let kappa = 2.0 * alpha.sin() / l;
        let to_end = p.distance(last);
        let v = (model.max_speed_mps * (1.0 - 0.5 * alpha.abs() / c.rotate_in_place_rad))
            .min(0.2 + to_end)
            .min(model.max_speed_mps);
        let w = (kappa * v).clamp(-model.max_turn_rps, model.max_turn_rps);
        (v, w)
    }

    /// Integrates one step under the limits. A step that would touch a box
    /// (or leave the world) is not taken and counts as a contact; turning on
    /// the spot is then tried alone. Returns whether the robot moved.
    pub fn step(&mut self, cmd: (f64, f64), dt: f64, model: &RobotModel, world: &World) -> bool {
        let dv = (cmd.0 - self.v).clamp(-model.max_accel_mps2 * dt, model.max_accel_mps2 * dt);
        let dw = (cmd.1 - self.w).clamp(
            -model.max_turn_accel_rps2 * dt,
            model.max_turn_accel_rps2 * dt,
        );
        self.v = (self.v + dv).clamp(-model.max_speed_mps, model.max_speed_mps);
        self.w = (self.w + dw).clamp(-model.max_turn_rps, model.max_turn_rps);
        let yaw = self.pose.yaw + 0.5 * self.w * dt;
        let next = Pose2::new(
            self.pose.x + self.v * dt * yaw.cos(),
            self.pose.y + self.v * dt * yaw.sin(),
            wrap_angle(self.pose.yaw + self.w * dt),
        );
        if model.body.touches(&next, world) {
            self.contacts += 1;
            self.v = 0.0;
            let turned = Pose2::new(self.pose.x, self.pose.y, next.yaw);
            // A disc always turns freely; a rectangle's corners may not.
            if model.body.touches(&turned, world) {
                self.w = 0.0;
                return false;
            }
            let moved = angle_diff(turned.yaw, self.pose.yaw) > 0.0;
            self.pose = turned;
            return moved;
        }
        self.pose = next;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn follows_a_straight_plan_and_turns_to_its_end_heading() {
        let world = World::empty([-10.0, -10.0, 10.0, 10.0], (0.0, 0.0));
        let plan: Vec<Pose2> = (0..=30)
            .map(|k| Pose2::new(0.1 * f64::from(k), 0.0, 0.0))
            .chain([Pose2::new(3.0, 0.0, 1.5)])
            .collect();
        let mut r = Robot::new(Pose2::new(0.0, 0.3, 0.0));
        let (m, c) = (RobotModel::default(), ControllerParams::default());
        for _ in 0..400 {
            let cmd = r.command(&plan, &m, &c, &world);
            r.step(cmd, 0.05, &m, &world);
        }
        assert!(r.pose.distance_to(3.0, 0.0) < 0.15, "{:?}", r.pose);
        assert!(angle_diff(r.pose.yaw, 1.5) < 0.15, "{:?}", r.pose);
    }

    #[test]
    fn a_box_stops_the_robot() {
        let mut world = World::empty([-10.0, -10.0, 10.0, 10.0], (0.0, 0.0));
        world.boxes.push(crate::world::Aabb {
            min: [1.0, -1.0, 0.0],
            max: [1.5, 1.0, 1.0],
        });
        let plan: Vec<Pose2> = (0..=30)
            .map(|k| Pose2::new(0.1 * f64::from(k), 0.0, 0.0))
            .collect();
        let mut r = Robot::new(Pose2::new(0.0, 0.0, 0.0));
        let (m, c) = (RobotModel::default(), ControllerParams::default());
        for _ in 0..200 {
            let cmd = r.command(&plan, &m, &c, &world);
            r.step(cmd, 0.05, &m, &world);
        }
        assert!(r.pose.x < 1.0 - m.body.inscribed_radius_m() + 1e-9);
        assert!(!m.body.touches(&r.pose, &world));
    }

    #[test]
    fn a_rectangle_beside_a_wall_cannot_turn_into_it() {
        let mut world = World::empty([-10.0, -10.0, 10.0, 10.0], (0.0, 0.0));
        world.boxes.push(crate::world::Aabb {
            min: [-2.0, 0.24, 0.0],
            max: [2.0, 1.0, 1.0],
        });
        let m = RobotModel::jackal();
        // Heading along the wall, the side 0.025 m from it: its front
        // corner (0.33 m from the centre) meets the wall after 0.1 rad.
        let mut r = Robot::new(Pose2::new(0.0, 0.0, 0.0));
        assert!(!m.body.touches(&r.pose, &world));
        for _ in 0..20 {
            r.step((0.0, 1.0), 0.05, &m, &world);
        }
        assert!((0.0..0.11).contains(&r.pose.yaw), "{r:?}");
        assert!(
            (r.pose.x, r.pose.y) == (0.0, 0.0) && r.contacts > 10,
            "{r:?}"
        );
        assert!(!m.body.touches(&r.pose, &world));
        // The experiments' disc of the same inscribed radius turns freely.
        let disc = RobotModel::default();
        let mut d = Robot::new(Pose2::new(0.0, -0.01, 0.0));
        for _ in 0..20 {
            d.step((0.0, 1.0), 0.05, &disc, &world);
        }
        assert!(d.pose.yaw > 0.5 && d.contacts == 0, "{d:?}");
    }
}
