//! Inverse kinematics: damped least squares with the Eq. 8 null-space term, from the seed
//! and then from a fixed list of restarts around the ready pose.

use crate::control::ControlParams;
use crate::kinematics::{clamp_to, down_yaw, pose_error, rot_z};
use crate::model::{panda_ready, ArmModel, Joints};
use crate::monitor::{MonitorEvent, MonitorParams};
use corral_core::math::wrap_angle;
use nalgebra::{Isometry3, Vector6};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Errors of the arm model.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ArmError {
    /// IK found no admissible configuration.
    #[error(
        "pusher target ({:.3}, {:.3}, {:.3}) m (table frame) is unreachable: best error \
         {position_error:.4} m / {orientation_error:.4} rad over {attempts} starts{}; \
         move the target or the base closer (corral_arm::default_base_for)",
        target[0], target[1], target[2],
        match last_event { Some(e) => format!(", last converged solution rejected: {e}"), None => String::new() }
    )]
    Unreachable {
        /// Requested tool-tip position in the table frame (m).
        target: [f64; 3],
        /// Smallest position error reached (m).
        position_error: f64,
        /// Orientation error at that solution (rad).
        orientation_error: f64,
        /// Starts tried (seed + restarts).
        attempts: usize,
        /// Monitor that rejected the last converged solution, if any did.
        last_event: Option<MonitorEvent>,
    },
    /// An input was NaN or infinite.
    #[error("{what} is not finite")]
    NonFinite {
        /// Which input.
        what: &'static str,
    },
}

/// Parameters of [`ArmModel::ik`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct IkParams {
    /// Position tolerance (m). Default 1e-4.
    pub tolerance_m: f64,
    /// Orientation tolerance (rad). Default 1e-3.
    pub tolerance_rad: f64,
    /// Iterations per start. Default 100.
    pub max_iterations: usize,
    /// Restarts after the seed, taken in order from a fixed list around
    /// [`crate::PANDA_READY`] turned towards the target (no randomness). Default 8.
    pub restarts: usize,
    /// δ of the damped pseudo-inverse during the iterations. Default 0.05.
    pub damping: f64,
    /// λ of the null-space term during the iterations (per iteration). Default 0.5.
    pub nullspace_gain: f64,
    /// Weight of the manipulability gradient. Default 1.0.
    pub manipulability_weight: f64,
    /// Weight of the joint-limit cost gradient. Default 0.05.
    pub joint_limit_weight: f64,
    /// Largest joint step per iteration (rad, whole vector scaled). Default 0.3.
    pub max_step_rad: f64,
    /// Iterates are kept this far inside the joint limits (rad); should be ≥ the monitor's
    /// margin. Default 0.05.
    pub limit_margin: f64,
}

impl Default for IkParams {
    fn default() -> Self {
        Self {
            tolerance_m: 1e-4,
            tolerance_rad: 1e-3,
            max_iterations: 100,
            restarts: 8,
            damping: 0.05,
            nullspace_gain: 0.5,
            manipulability_weight: 1.0,
            joint_limit_weight: 0.05,
            max_step_rad: 0.3,
            limit_margin: 0.05,
        }
    }
}

/// Restart offsets from the ready pose (after turning joint 1 towards the target and joint 7
/// to the target yaw): nearer / farther reach, elbow left / right, wrist flips.
const RESTART_OFFSETS: [[f64; 7]; 12] = [
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.0, 0.5, 0.0, 0.7, 0.0, 0.2, 0.0],
    [0.0, -0.3, 0.0, -0.4, 0.0, -0.1, 0.0],
    [0.0, 0.9, 0.0, 1.3, 0.0, 0.4, 0.0],
    [-0.4, 0.2, 0.6, 0.3, 0.0, 0.0, 0.0],
    [0.4, 0.2, -0.6, 0.3, 0.0, 0.0, 0.0],
    [0.0, 0.3, 0.0, 0.5, 0.0, 0.8, 0.0],
    [0.0, -0.5, 0.0, -0.6, 0.0, 0.5, 0.0],
    [0.0, 0.4, 0.0, 0.4, 1.0, 0.0, -1.0],
    [0.0, 0.4, 0.0, 0.4, -1.0, 0.0, 1.0],
    [-0.8, 0.3, 1.0, 0.4, 0.0, 0.0, 0.0],
    [0.8, 0.3, -1.0, 0.4, 0.0, 0.0, 0.0],
];

impl ArmModel {
    /// Inverse kinematics for a tool-tip pose in the table frame, with the default
    /// [`MonitorParams`]; see [`ArmModel::ik_with`].
    pub fn ik(
        &self,
        target: &Isometry3<f64>,
        seed: &Joints,
        p: &IkParams,
    ) -> Result<Joints, ArmError> {
        self.ik_with(target, seed, p, &MonitorParams::default())
    }

    /// Inverse kinematics: damped least squares `Δq = J⁺ e + λ (I − J⁺J)(w_m ∇m − w_l ∇H)`
    /// (e = the pose error, capped at 5 cm / 0.3 rad per iteration), iterates clamped
    /// `limit_margin` inside the joint limits; first from `seed`, then from
    /// `restarts` fixed seeds. The first solution within the tolerances that passes
    /// `monitor` is returned.
    pub fn ik_with(
        &self,
        target: &Isometry3<f64>,
        seed: &Joints,
        p: &IkParams,
        monitor: &MonitorParams,
    ) -> Result<Joints, ArmError> {
        let t = target.translation.vector;
        let tr = target.rotation.to_rotation_matrix().into_inner();
        if !(t.iter().all(|x| x.is_finite()) && tr.iter().all(|x| x.is_finite())) {
            return Err(ArmError::NonFinite { what: "IK target" });
        }
        if !seed.iter().all(|x| x.is_finite()) {
            return Err(ArmError::NonFinite { what: "IK seed" });
        }
        let cp = ControlParams {
            damping: p.damping,
            nullspace_gain: p.nullspace_gain,
            manipulability_weight: p.manipulability_weight,
            joint_limit_weight: p.joint_limit_weight,
            ..ControlParams::default()
        };
        // the box the iterates stay in: `limit_margin` inside the limits (a margin larger
        // than half a joint's range pins that joint to the middle)
        let margin = if p.limit_margin >= 0.0 {
            p.limit_margin
        } else {
            0.0
        };
        let mid = (self.lower() + self.upper()) * 0.5;
        let lo = self.lower().add_scalar(margin).zip_map(&mid, f64::min);
        let hi = self.upper().add_scalar(-margin).zip_map(&mid, f64::max);
        let mut best = (f64::INFINITY, f64::INFINITY);
        let mut last_event = None;
        let mut attempts = 0;
        let starts = std::iter::once(*seed).chain(self.restart_seeds(target, p.restarts));
        for start in starts {
            attempts += 1;
            let mut q = start.zip_zip_map(&lo, &hi, clamp_to);
            let mut converged = false;
            for _ in 0..p.max_iterations.max(1) {
                let k = self.kin(&q);
                let e = pose_error(&tr, &t, k.tip_r(), k.tip_p());
                let (ep, er) = (e.fixed_rows::<3>(0).norm(), e.fixed_rows::<3>(3).norm());
                if ep + er < best.0 + best.1 {
                    best = (ep, er);
                }
                if ep <= p.tolerance_m && er <= p.tolerance_rad {
                    converged = true;
                    break;
                }
                let sp = if ep > 0.05 { 0.05 / ep } else { 1.0 };
                let sr = if er > 0.3 { 0.3 / er } else { 1.0 };
                let v = Vector6::new(
                    e[0] * sp,
                    e[1] * sp,
                    e[2] * sp,
                    e[3] * sr,
                    e[4] * sr,
                    e[5] * sr,
                );
                let mut dq = self.eq8(&q, &k, &v, &cp);
                let n = dq.amax();
                if n > p.max_step_rad {
                    dq *= p.max_step_rad / n;
                }
                q = (q + dq).zip_zip_map(&lo, &hi, clamp_to);
            }
            if converged {
                match self.check(&q, monitor) {
                    None => return Ok(q),
                    Some(ev) => last_event = Some(ev),
                }
            }
        }
        Err(ArmError::Unreachable {
            target: [t.x, t.y, t.z],
            position_error: best.0,
            orientation_error: best.1,
            attempts,
            last_event,
        })
    }

    /// The deterministic restart seeds for `target`: [`crate::PANDA_READY`] with joint 1
    /// turned towards the target and joint 7 set for its yaw, plus fixed offsets (at most
    /// 12).
    pub fn restart_seeds(&self, target: &Isometry3<f64>, n: usize) -> Vec<Joints> {
        let ready = panda_ready();
        // target azimuth in the base frame
        let pb = rot_z(-self.base.yaw) * (target.translation.vector - self.base_position());
        let azimuth = pb.y.atan2(pb.x);
        let target_yaw = down_yaw(&target.rotation.to_rotation_matrix().into_inner());
        // tool yaw at the ready pose (table frame)
        let ready_yaw = down_yaw(self.kin(&ready).tip_r());
        let lo = self.lower();
        let hi = self.upper();
        RESTART_OFFSETS
            .iter()
            .take(n)
            .map(|off| {
                let mut q = ready + Joints::from(*off);
                q[0] = wrap_angle(q[0] + azimuth);
                // turning joint 1 by a turns the tool yaw by +a, joint 7 by b turns it by −b
                let want = wrap_angle(ready_yaw + q[0] - target_yaw);
                q[6] = pick_branch(ready[6] + want + off[6], lo[6], hi[6]);
                q.zip_zip_map(&lo, &hi, clamp_to)
            })
            .collect()
    }
}

/// `x + 2πk` inside `[lo, hi]` closest to the middle of the range, or `x` clamped.
fn pick_branch(x: f64, lo: f64, hi: f64) -> f64 {
    let mid = 0.5 * (lo + hi);
    let k = ((mid - x) / (2.0 * PI)).round();
    let y = x + 2.0 * PI * k;
    clamp_to(y, lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pick_branch_prefers_the_middle_of_the_range() {
        // joint 7: [−2.8973, 2.8973]
        assert!((pick_branch(0.5, -2.8973, 2.8973) - 0.5).abs() < 1e-12);
        assert!((pick_branch(0.5 + 2.0 * PI, -2.8973, 2.8973) - 0.5).abs() < 1e-12);
        assert!((pick_branch(-3.5, -2.8973, 2.8973) - (2.0 * PI - 3.5)).abs() < 1e-12);
        // inside the gap of a range shorter than 2π: clamped
        assert_eq!(pick_branch(3.0, -2.8973, 2.8973), 2.8973);
    }
}
