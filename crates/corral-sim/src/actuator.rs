//! What moves the pusher in Γ: the floating pusher of the planners (it reaches every pose
//! instantly and exactly) or a robot arm that has to get there (issue 8, paper 002 Sec. VI).
//!
//! [`ExecutionWorld`](crate::ExecutionWorld) asks its [`PusherActuator`] for every pusher
//! motion: a lifted transit, the lowering at a push start, and every physics step on the
//! table. An arm can refuse (out of reach, at a joint limit, near a singularity, about to hit
//! itself); the world then stops the motion, the arm is back in the configuration the push
//! started from, and the event is kept for the executor ([`ExecutionWorld::arm_stop`]).
//!
//! `()` is the floating pusher; [`ArmTracker`] (a 7-DoF Panda with null-space control and
//! constraint monitors) is the arm.

use corral_arm::{ArmStats, ArmTracker, MonitorEvent};
use corral_core::math::{Pose2, Vec2};

/// Executes the pusher's motions for [`ExecutionWorld`](crate::ExecutionWorld). Every method
/// has a default that accepts the motion unchanged — the floating pusher, `impl for ()`.
pub trait PusherActuator: Send {
    /// A lifted move above the table to `to` (between pushes).
    fn transit(&mut self, to: &Pose2) -> Result<(), MonitorEvent> {
        let _ = to;
        Ok(())
    }
    /// Lowering onto the table at `at` to start pushing: the configuration reached is the
    /// one to return to if a monitor fires during the push.
    fn lower(&mut self, at: &Pose2) -> Result<(), MonitorEvent> {
        let _ = at;
        Ok(())
    }
    /// One physics step of `dt` seconds on the table toward `target`; returns the pose the
    /// pusher reached. On an event the actuator is back at the configuration of the last
    /// [`Self::lower`], at [`Self::pose`].
    fn step(&mut self, target: &Pose2, dt: f64) -> Result<Pose2, MonitorEvent> {
        let _ = dt;
        Ok(*target)
    }
    /// Where the actuator holds the pusher now (`None`: wherever it was commanded).
    fn pose(&self) -> Option<Pose2> {
        None
    }
    /// The robot's outline projected on the table (joint origins, base first), for drawing.
    fn outline(&self) -> Option<Vec<Vec2>> {
        None
    }
    /// The arm's counters (`None` for the floating pusher).
    fn arm_stats(&self) -> Option<ArmStats> {
        None
    }
}

/// The floating pusher: every motion is executed exactly as commanded.
impl PusherActuator for () {}

/// A Panda arm: transits and lowering by inverse kinematics, steps on the table by the
/// Eq. 8 controller at the arm's control rate, all checked by the monitors.
///
/// With `round` set (a disk pusher, whose heading is meaningless) the pusher's commanded
/// heading is ignored and the wrist keeps its yaw, so joint 7 does not turn for nothing.
#[derive(Debug, Clone)]
pub struct ArmActuator {
    arm: ArmTracker,
    round: bool,
    /// The pusher's yaw as the arm holds it (kept so a round pusher's command needs no
    /// forward kinematics per step).
    yaw: f64,
}

impl ArmActuator {
    /// The arm `arm` moving a pusher that is `round` (a disk: its heading is the arm's, not
    /// the command's) or not.
    pub fn new(arm: ArmTracker, round: bool) -> Self {
        let yaw = arm.pusher_pose().theta;
        Self { arm, round, yaw }
    }

    /// The arm.
    pub fn arm(&self) -> &ArmTracker {
        &self.arm
    }

    fn aim(&self, p: &Pose2) -> Pose2 {
        if self.round {
            Pose2::new(p.x, p.y, self.yaw)
        } else {
            *p
        }
    }

    fn held(&mut self) {
        self.yaw = self.arm.pusher_pose().theta;
    }
}

impl PusherActuator for ArmActuator {
    fn transit(&mut self, to: &Pose2) -> Result<(), MonitorEvent> {
        let h = self.arm.params().transit_height;
        let to = self.aim(to);
        let r = self.arm.move_to(&to, h);
        self.held();
        r
    }
    fn lower(&mut self, at: &Pose2) -> Result<(), MonitorEvent> {
        let h = self.arm.params().push_height;
        let at = self.aim(at);
        let r = self.arm.move_to(&at, h);
        self.held();
        r?;
        self.arm.begin_push();
        Ok(())
    }
    fn step(&mut self, target: &Pose2, dt: f64) -> Result<Pose2, MonitorEvent> {
        let t = self.aim(target);
        let reached = match self.arm.track(&t, dt) {
            Ok(p) => p,
            Err(e) => {
                // back at the push's start
                self.held();
                return Err(e);
            }
        };
        self.yaw = reached.theta;
        Ok(if self.round {
            Pose2::new(reached.x, reached.y, target.theta)
        } else {
            reached
        })
    }
    fn pose(&self) -> Option<Pose2> {
        Some(self.arm.pusher_pose())
    }
    fn outline(&self) -> Option<Vec<Vec2>> {
        let q = self.arm.q();
        Some(
            self.arm
                .model()
                .joint_points_xy(&q)
                .into_iter()
                .map(|[x, y]| Vec2::new(x, y))
                .collect(),
        )
    }
    fn arm_stats(&self) -> Option<ArmStats> {
        Some(*self.arm.stats())
    }
}
