//! The three execution monitors of paper 002, Sec. VI (joint limits, singularity,
//! self-collision), checked at the control rate.

use crate::collision::self_collision_of;
use crate::kinematics::{manipulability_of, Kin};
use crate::model::{ArmModel, Joints, N_JOINTS};
use serde::{Deserialize, Serialize};

/// Thresholds of the monitors.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MonitorParams {
    /// Smallest acceptable manipulability `√det(J Jᵀ)`. Default 0.005.
    ///
    /// Measured (`examples/survey.rs`, default tool pointing down 1 cm over a 0.45 m ×
    /// 0.42 m table, base from [`crate::default_base_for`]): IK solutions have 0.006–0.123,
    /// 5th percentile 0.011, median 0.059 (ready pose 0.080). The lowest values are at the
    /// near edge (≈ 0.29 m from the base axis, elbow folded to its limit; smallest singular
    /// value still ≈ 0.1), the far reach drops from 0.04 at 0.80 m to < 0.005 at 0.81 m, and
    /// the arm straight up (`[0, 0, 0, −0.1, 0, 1.5, 0]`, two singular values ≈ 0.04) has
    /// 0.003. 0.005 passes the whole reachable table and stops genuine stretch-outs.
    pub manipulability_min: f64,
    /// Margin kept from each joint's position limit (rad). Default 0.02 (≈ 1.1°).
    pub joint_limit_margin: f64,
    /// Smallest acceptable clearance between capsules of non-adjacent links (m). Default
    /// 0.005: the capsules are already a few millimetres generous.
    pub self_collision_margin: f64,
}

impl Default for MonitorParams {
    fn default() -> Self {
        Self {
            manipulability_min: 0.005,
            joint_limit_margin: 0.02,
            self_collision_margin: 0.005,
        }
    }
}

/// Why the arm stopped (or refused to move).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum MonitorEvent {
    /// A joint came within the margin of (or beyond) a limit.
    JointLimit {
        /// Joint index, 0-based (0 = joint 1).
        joint: usize,
        /// Its position (rad).
        value: f64,
    },
    /// Manipulability below the threshold.
    Singularity {
        /// `√det(J Jᵀ)` reached.
        manipulability: f64,
    },
    /// Two capsules closer than the margin.
    SelfCollision {
        /// The capsule frames (see [`crate::Capsule::link`]), lower first.
        links: (usize, usize),
        /// Their clearance (m; negative = overlap).
        distance: f64,
    },
    /// No admissible configuration for the requested pusher pose (IK failed, the tracking
    /// error grew beyond its bound, or the request was not finite).
    Unreachable,
}

impl std::fmt::Display for MonitorEvent {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MonitorEvent::JointLimit { joint, value } => {
                write!(f, "joint {} at its limit ({value:.4} rad)", joint + 1)
            }
            MonitorEvent::Singularity { manipulability } => {
                write!(f, "near a singularity (manipulability {manipulability:.4})")
            }
            MonitorEvent::SelfCollision { links, distance } => write!(
                f,
                "self-collision between frames {} and {} (clearance {distance:.4} m)",
                links.0, links.1
            ),
            MonitorEvent::Unreachable => write!(f, "pusher pose unreachable"),
        }
    }
}

impl ArmModel {
    /// Checks `q` against the monitors, in the order joint limits (first joint found), then
    /// singularity, then self-collision; `None` when all pass. Non-finite joints report
    /// `JointLimit`.
    pub fn check(&self, q: &Joints, p: &MonitorParams) -> Option<MonitorEvent> {
        if let Some(e) = self.check_limits(q, p) {
            return Some(e);
        }
        self.check_kin(&self.kin(q), p)
    }

    /// The joint-limit monitor alone.
    pub(crate) fn check_limits(&self, q: &Joints, p: &MonitorParams) -> Option<MonitorEvent> {
        for i in 0..N_JOINTS {
            let v = q[i];
            let ok = v >= self.limits.lower[i] + p.joint_limit_margin
                && v <= self.limits.upper[i] - p.joint_limit_margin;
            if !ok {
                return Some(MonitorEvent::JointLimit { joint: i, value: v });
            }
        }
        None
    }

    /// Singularity and self-collision monitors from a kinematics pass.
    pub(crate) fn check_kin(&self, k: &Kin, p: &MonitorParams) -> Option<MonitorEvent> {
        let m = manipulability_of(&k.j);
        if m.is_nan() || m < p.manipulability_min {
            return Some(MonitorEvent::Singularity { manipulability: m });
        }
        let (d, links) = self_collision_of(self, k);
        if d.is_nan() || d < p.self_collision_margin {
            return Some(MonitorEvent::SelfCollision { links, distance: d });
        }
        None
    }
}
