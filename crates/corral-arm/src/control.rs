//! Resolved-rate control with null-space projection (paper 002, Sec. VI, Eq. 8):
//! `q̇ = J⁺ v + λ (I − J⁺J) q̇_null`, `q̇_null = ∇w = w_m ∇m(q) − w_l ∇H(q)`.

use crate::kinematics::{manipulability_gradient_of, Kin};
use crate::model::{ArmModel, Joints, N_JOINTS};
use nalgebra::{Matrix6, Vector6};
use serde::{Deserialize, Serialize};

/// Gains of the Eq. 8 controller and of the pose feedback that forms its Cartesian command.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ControlParams {
    /// δ of the damped pseudo-inverse `J⁺ = Jᵀ(J Jᵀ + δ² I)⁻¹` (same units as J).
    /// Default 0.01: the smallest singular value of J over a 0.45 m table is 0.02–0.21
    /// (median 0.14), so δ² = 1e-4 shortens the commanded twist by 0.5 % in the weakest
    /// direction typically and by 16 % at the worst near-edge point (the pose feedback makes
    /// up for it); it only dominates near a singularity, where the monitor stops the arm.
    pub damping: f64,
    /// λ of Eq. 8 (1/s per unit gradient). Default 1.0: at IK solutions over the table the
    /// null-space speed is then 0.008 rad/s (median), at most 0.09 rad/s, small next to the
    /// joint speeds of a push (≈ 0.1–0.3 rad/s) but growing fast near a joint limit.
    pub nullspace_gain: f64,
    /// w_m: weight of the manipulability gradient in q̇_null. Default 1.0 (‖∇m‖ is
    /// 0.03–0.12 over the table).
    pub manipulability_weight: f64,
    /// w_l: weight of the joint-limit cost gradient in q̇_null (subtracted: descend the
    /// cost). Default 0.05: ‖∇H‖ is 0.3–0.8 over most of the table, so both terms weigh about
    /// the same there (≈ 0.04 vs ≈ 0.05), while ∇H grows like 1/distance² towards a limit
    /// (‖∇H‖ up to 42 at the table's edges) and then dominates.
    pub joint_limit_weight: f64,
    /// Position feedback gain (1/s) on top of the feed-forward velocity. Default 50: a time
    /// constant of 20 ms, stable for control periods up to 40 ms.
    pub position_gain: f64,
    /// Orientation feedback gain (1/s). Default 50, as the position gain.
    pub orientation_gain: f64,
    /// Control steps of [`crate::ArmTracker::track`] for which the null-space gradient
    /// `w_m ∇m − w_l ∇H` is held before it is recomputed (1 = every step; 0 counts as 1).
    /// Default 10, i.e. every 10 ms at 1 kHz. The gradient is a secondary objective that
    /// changes slowly (the joints move ≤ 3 mrad in 10 ms); the projection `(I − J⁺J)` uses the
    /// current step's J every step, so the held gradient never moves the tool to first
    /// order, and the monitors still check every step's configuration. [`ArmModel::joint_velocity`]
    /// always evaluates the gradient at the given q.
    #[serde(default = "default_nullspace_period")]
    pub nullspace_period: u32,
}

fn default_nullspace_period() -> u32 {
    10
}

impl Default for ControlParams {
    fn default() -> Self {
        Self {
            damping: 0.01,
            nullspace_gain: 1.0,
            manipulability_weight: 1.0,
            joint_limit_weight: 0.05,
            position_gain: 50.0,
            orientation_gain: 50.0,
            nullspace_period: default_nullspace_period(),
        }
    }
}

impl ArmModel {
    /// Eq. 8 at `q` for the tool-tip twist `twist` (table frame; linear m/s in rows 0–2,
    /// angular rad/s in rows 3–5):
    /// `q̇ = Jᵀ(J Jᵀ + δ² I)⁻¹ v + λ (I − J⁺J)(w_m ∇m − w_l ∇H)`.
    ///
    /// The null-space projector uses the undamped pseudo-inverse `J⁺ = Jᵀ(J Jᵀ)⁻¹`, so the
    /// null-space term leaves the tool still to first order whatever the damping (falls back
    /// to the damped one where J Jᵀ is not positive definite). The result is scaled as a
    /// whole (direction kept) so that no joint exceeds its velocity limit.
    pub fn joint_velocity(&self, q: &Joints, twist: &Vector6<f64>, p: &ControlParams) -> Joints {
        let k = self.kin(q);
        let qd = self.eq8(q, &k, twist, p);
        self.scale_to_limits(qd)
    }

    /// Eq. 8 from a kinematics pass, without the velocity-limit scaling. Non-finite inputs
    /// give zero.
    pub(crate) fn eq8(
        &self,
        q: &Joints,
        k: &Kin,
        twist: &Vector6<f64>,
        p: &ControlParams,
    ) -> Joints {
        let j = &k.j;
        let jt = j.transpose();
        let a: Matrix6<f64> = j * jt;
        let damped = a + Matrix6::identity() * (p.damping * p.damping);
        let Some(ch_d) = damped.cholesky() else {
            return Joints::zeros();
        };
        let mut qd = jt * ch_d.solve(twist);
        if p.nullspace_gain != 0.0 {
            let mut grad = Joints::zeros();
            if p.manipulability_weight != 0.0 {
                if let Some(g) = manipulability_gradient_of(k) {
                    grad += g * p.manipulability_weight;
                }
            }
            if p.joint_limit_weight != 0.0 {
                grad -= self.joint_limit_gradient(q) * p.joint_limit_weight;
            }
            let jg = j * grad;
            let back = match a.cholesky() {
                Some(ch) => jt * ch.solve(&jg),
                None => jt * ch_d.solve(&jg),
            };
            qd += (grad - back) * p.nullspace_gain;
        }
        if qd.iter().all(|x| x.is_finite()) {
            qd
        } else {
            Joints::zeros()
        }
    }

    /// `qd` scaled by the largest factor ≤ 1 that keeps every joint within its velocity limit.
    pub fn scale_to_limits(&self, qd: Joints) -> Joints {
        let mut s: f64 = 1.0;
        for i in 0..N_JOINTS {
            let v = qd[i].abs();
            let m = self.limits.max_velocity[i];
            if v > m {
                s = s.min(m / v);
            }
        }
        qd * s
    }
}
