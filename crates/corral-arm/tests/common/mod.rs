//! Shared helpers of the integration tests.
#![allow(dead_code)]

use corral_arm::{ArmModel, Joints};
use nalgebra::{Isometry3, Vector3};

/// A deterministic generator (64-bit LCG): the tests' "random but seeded" configurations.
pub struct Lcg(pub u64);

impl Lcg {
    pub fn next_f64(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A configuration uniformly inside the limits shrunk by `margin` (rad).
    pub fn joints(&mut self, m: &ArmModel, margin: f64) -> Joints {
        let mut q = Joints::zeros();
        for i in 0..7 {
            let (l, u) = (m.limits.lower[i] + margin, m.limits.upper[i] - margin);
            q[i] = l + self.next_f64() * (u - l);
        }
        q
    }
}

/// Position and rotation-angle distance between two poses.
pub fn pose_distance(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    let dp = (a.translation.vector - b.translation.vector).norm();
    let dr = a.rotation.angle_to(&b.rotation);
    (dp, dr)
}

/// Rotation vector of `R_a · R_bᵀ` (world frame).
pub fn rotation_difference(a: &Isometry3<f64>, b: &Isometry3<f64>) -> Vector3<f64> {
    (a.rotation * b.rotation.inverse()).scaled_axis()
}
