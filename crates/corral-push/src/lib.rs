//! # corral-push
//!
//! Pushing for corral. A push is `u = (α, β)` in the object's body frame (paper 002,
//! Sec. III-B, Fig. 3): α fixes the contact point P on the object's boundary (the boundary
//! point in body direction α from the object's centre), β is the pushing direction. The
//! pusher starts just behind P (its own depth plus a clearance) and moves along β.
//!
//! This crate holds the parameterisation, the start position, the analytic quasi-static
//! prior used to pick the first push toward a waypoint ([`quasi_static_push`]) and the
//! lazy feasibility check FEASIBLE(u₀) / OCCLUDED(P₀) that OCP runs while planning
//! (Alg. 3 line 11, Alg. 4 line 3), and the closed-loop strategy [`ClosedLoopPusher`] that
//! turns object waypoints into pushes during execution.
#![warn(missing_docs)]

pub mod strategy;

pub use strategy::{ClosedLoopPusher, ObjectPushModel, PushCommand, StrategyParams};

use corral_core::math::{wrap_angle, Pose2, Vec2};
use corral_core::scene::{Pusher, Shape, State};
use corral_core::task::Task;
use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_4;

/// A push in the object's body frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PushAction {
    /// Contact angle α (rad, body frame).
    pub alpha: f64,
    /// Pushing direction β (rad, body frame).
    pub beta: f64,
}

/// Parameters of the push parameterisation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PushParams {
    /// Gap between pusher and object at the start of a push (m).
    pub clearance: f64,
    /// Gain from desired rotation (rad) to contact-angle offset (rad/rad).
    pub rotation_gain: f64,
    /// Largest contact-angle offset used to rotate the object (rad).
    pub max_offset: f64,
}

impl Default for PushParams {
    fn default() -> Self {
        Self {
            clearance: 0.005,
            rotation_gain: 0.5,
            max_offset: FRAC_PI_4,
        }
    }
}

/// Why a push cannot start.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "reason", rename_all = "kebab-case")]
pub enum Infeasible {
    /// The start position is off the table.
    OffTable {
        /// Where the pusher would have to go.
        start: Vec2,
    },
    /// Another object occupies the start position (OCCLUDED(P₀)).
    Occluded {
        /// Index of the blocking object.
        by: usize,
    },
    /// A static obstacle occupies the start position.
    Obstacle {
        /// Index of the obstacle.
        index: usize,
    },
    /// The ray at angle α misses the shape (degenerate shape).
    NoContact,
}

impl std::fmt::Display for Infeasible {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Infeasible::OffTable { start } => write!(
                f,
                "the pusher start ({:.3}, {:.3}) is off the table",
                start.x, start.y
            ),
            Infeasible::Occluded { by } => {
                write!(f, "the pusher start is occluded by object index {by}")
            }
            Infeasible::Obstacle { index } => {
                write!(f, "the pusher start is inside obstacle {index}")
            }
            Infeasible::NoContact => write!(f, "no contact point on the object at that angle"),
        }
    }
}

/// Contact point P on the boundary of `shape` at `pose`, in world coordinates: where the
/// ray from far outside, in body direction α, toward the object's origin first hits it.
/// Works for non-convex compounds too (the outermost hit).
pub fn contact_point(shape: &Shape, pose: &Pose2, alpha: f64) -> Option<Vec2> {
    let dir = Vec2::from_angle(pose.theta + alpha);
    let far = shape.bounding_radius() * 2.0 + 0.01;
    let origin = pose.position() + dir * far;
    shape.ray_cast(pose, origin, -dir).map(|t| origin - dir * t)
}

/// Pusher pose at the start of push `u`: behind the contact point along −β by the pusher's
/// depth plus the clearance, facing β.
pub fn start_pose(
    shape: &Shape,
    pose: &Pose2,
    u: PushAction,
    pusher: &Pusher,
    params: &PushParams,
) -> Option<Pose2> {
    let p = contact_point(shape, pose, u.alpha)?;
    let b = pose.theta + u.beta;
    let back = Vec2::from_angle(b) * (pusher.depth() + params.clearance);
    Some(Pose2::from_parts(p - back, wrap_angle(b)))
}

/// The analytic quasi-static prior: the push that moves the object from `pose` toward
/// `target` with no model of the object yet. β points at the target; the contact is on the
/// opposite side, offset by an angle proportional to the desired rotation (a push whose line
/// passes beside the centre of friction turns the object: offset δ > 0 turns it
/// counter-clockwise). When the target is (almost) only a rotation, the object is pushed
/// tangentially at its rim.
pub fn quasi_static_push(pose: &Pose2, target: &Pose2, params: &PushParams) -> PushAction {
    let d = target.position() - pose.position();
    let dth = wrap_angle(target.theta - pose.theta);
    if d.norm() < 1e-6 {
        // pure rotation: push tangentially at the +x face
        let s = if dth >= 0.0 { 1.0 } else { -1.0 };
        return PushAction {
            alpha: 0.0,
            beta: s * std::f64::consts::FRAC_PI_2,
        };
    }
    let beta = wrap_angle(d.angle() - pose.theta);
    let delta = (params.rotation_gain * dth).clamp(-params.max_offset, params.max_offset);
    PushAction {
        alpha: wrap_angle(beta + std::f64::consts::PI + delta),
        beta,
    }
}

/// FEASIBLE(u₀): whether the pusher can be lowered at the start of push `u` on object
/// `object` in arrangement `s` — its start position P₀ on the table (the footprint may
/// overhang the table's edge: the pusher moves above the table's plane), its footprint not
/// overlapping any other object or obstacle. Returns the start pose when feasible.
pub fn check_start(
    task: &Task,
    s: &State,
    object: usize,
    u: PushAction,
    params: &PushParams,
) -> Result<Pose2, Infeasible> {
    let obj = &task.objects[object];
    let start = start_pose(&obj.shape, &s.poses[object], u, &task.pusher, params)
        .ok_or(Infeasible::NoContact)?;
    let foot = task.pusher.convex(&start);
    let (lo, hi) = foot.aabb();
    if !task.workspace.contains_outer(lo) || !task.workspace.contains_outer(hi) {
        return Err(Infeasible::OffTable {
            start: start.position(),
        });
    }
    let reach = task.pusher.reach();
    let feet = task.pusher.parts(&start);
    for (j, (o, p)) in task.objects.iter().zip(&s.poses).enumerate() {
        if j == object || p.position().dist(start.position()) > o.shape.bounding_radius() + reach {
            continue;
        }
        if feet.iter().any(|f| o.shape.overlaps_convex(p, f, 0.0)) {
            return Err(Infeasible::Occluded { by: j });
        }
    }
    for (k, ob) in task.obstacles.iter().enumerate() {
        if feet.iter().any(|f| ob.convex().overlaps(f, 0.0)) {
            return Err(Infeasible::Obstacle { index: k });
        }
    }
    Ok(start)
}

/// FEASIBLE(u₀) for the first waypoint of a trajectory: the quasi-static prior's push toward
/// `first_waypoint`, checked with [`check_start`].
pub fn first_push_feasible(
    task: &Task,
    s: &State,
    object: usize,
    first_waypoint: &Pose2,
    params: &PushParams,
) -> Result<(PushAction, Pose2), Infeasible> {
    let u = quasi_static_push(&s.poses[object], first_waypoint, params);
    check_start(task, s, object, u, params).map(|p| (u, p))
}

#[cfg(test)]
mod tests {
    use super::*;
    use corral_core::task::TaskSpec;

    fn task(second: [f64; 3]) -> Task {
        let toml = format!(
            r#"
            [workspace]
            size = [0.4, 0.4]
            [[classes]]
            name = "a"
            [[objects]]
            id = 0
            class = "a"
            shape = {{ type = "box", size = [0.04, 0.04] }}
            pose = [0.0, 0.0, 0.0]
            [[objects]]
            id = 1
            class = "a"
            shape = {{ type = "box", size = [0.04, 0.04] }}
            pose = [{}, {}, {}]
            [[goal.regions]]
            class = "a"
            circles = [{{ center = [0.1, 0.1], radius = 0.05 }}]
            "#,
            second[0], second[1], second[2]
        );
        TaskSpec::from_toml(&toml, "inline")
            .unwrap()
            .validate(None)
            .unwrap()
    }

    #[test]
    fn prior_pushes_from_behind() {
        let u = quasi_static_push(
            &Pose2::new(0.0, 0.0, 0.0),
            &Pose2::new(0.1, 0.0, 0.0),
            &PushParams::default(),
        );
        assert!(u.beta.abs() < 1e-12);
        assert!((wrap_angle(u.alpha - std::f64::consts::PI)).abs() < 1e-12);
        let t = task([0.15, 0.15, 0.0]);
        let p = start_pose(
            &t.objects[0].shape,
            &t.initial.poses[0],
            u,
            &t.pusher,
            &PushParams::default(),
        )
        .unwrap();
        // contact at x = −0.02, pusher radius 0.01 + clearance 0.005 behind it
        assert!((p.x + 0.035).abs() < 1e-9 && p.y.abs() < 1e-9);
    }

    #[test]
    fn prior_in_body_frame_of_rotated_object() {
        let pose = Pose2::new(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        let u = quasi_static_push(
            &pose,
            &Pose2::new(0.1, 0.0, std::f64::consts::FRAC_PI_2),
            &PushParams::default(),
        );
        // world direction +x is body direction −π/2
        assert!((u.beta + std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn occluded_start_is_infeasible() {
        // a cube right behind object 0 (on the −x side) blocks a push toward +x
        let t = task([-0.045, 0.0, 0.0]);
        let r = first_push_feasible(
            &t,
            &t.initial,
            0,
            &Pose2::new(0.1, 0.0, 0.0),
            &PushParams::default(),
        );
        assert_eq!(r.unwrap_err(), Infeasible::Occluded { by: 1 });
        // pushing toward −x starts on the free +x side
        assert!(first_push_feasible(
            &t,
            &t.initial,
            0,
            &Pose2::new(-0.0, 0.1, 0.0),
            &PushParams::default()
        )
        .is_ok());
    }

    #[test]
    fn start_off_table_is_infeasible() {
        let t = task([0.15, 0.15, 0.0]);
        let mut s = t.initial.clone();
        s.poses[0] = Pose2::new(-0.19, 0.0, 0.0);
        let r = first_push_feasible(
            &t,
            &s,
            0,
            &Pose2::new(0.0, 0.0, 0.0),
            &PushParams::default(),
        );
        assert!(matches!(r, Err(Infeasible::OffTable { .. })));
    }
}
