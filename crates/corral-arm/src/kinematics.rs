//! Forward kinematics, the geometric Jacobian, manipulability and the joint-limit cost, all
//! in the table frame (the base pose included).

use crate::model::{ArmModel, Joints, Matrix6x7, FLANGE, N_JOINTS, TOOL};
use corral_core::math::{wrap_angle, Pose2};
use nalgebra::{
    ArrayStorage, Isometry3, Matrix3, Matrix6, Rotation3, Translation3, UnitQuaternion, Vector3,
    Vector6,
};

/// Number of frames returned by [`ArmModel::frames`]: base, joints 1..7, flange, tool tip.
pub const N_FRAMES: usize = 10;

/// Frames as rotation matrices and origins, with the tool-tip Jacobian: what one control step
/// needs, computed once per configuration.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Kin {
    /// Frame orientations in the table frame.
    pub r: [Matrix3<f64>; N_FRAMES],
    /// Frame origins in the table frame.
    pub p: [Vector3<f64>; N_FRAMES],
    /// Geometric Jacobian of the tool tip (linear rows first), table frame.
    pub j: Matrix6x7<f64>,
}

impl Default for Kin {
    fn default() -> Self {
        Self {
            r: [Matrix3::identity(); N_FRAMES],
            p: [Vector3::zeros(); N_FRAMES],
            j: Matrix6x7::zeros(),
        }
    }
}

/// The configuration-independent trigonometry of a model: `(sin α, cos α)` of each DH row
/// and the base rotation.
#[derive(Debug, Clone, Copy)]
pub(crate) struct KinConsts {
    /// `(sin α_{i−1}, cos α_{i−1})` per joint.
    pub alpha: [(f64, f64); N_JOINTS],
    /// Base orientation `Rot_z(yaw)`.
    pub base_r: Matrix3<f64>,
}

impl KinConsts {
    /// The constants of `m`.
    pub fn of(m: &ArmModel) -> Self {
        Self {
            alpha: std::array::from_fn(|i| m.dh[i].alpha.sin_cos()),
            base_r: rot_z(m.base.yaw),
        }
    }
}

/// Sines and cosines of the seven joint angles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Trig {
    /// `sin q_i`.
    pub s: [f64; N_JOINTS],
    /// `cos q_i`.
    pub c: [f64; N_JOINTS],
}

impl Trig {
    /// Largest joint increment [`Trig::advance`] takes by series (rad); larger ones are
    /// evaluated directly.
    const SERIES_MAX: f64 = 0.05;

    /// `sin`/`cos` of `q`, evaluated directly.
    pub fn of(q: &Joints) -> Self {
        let mut t = Self {
            s: [0.0; N_JOINTS],
            c: [1.0; N_JOINTS],
        };
        for i in 0..N_JOINTS {
            (t.s[i], t.c[i]) = q[i].sin_cos();
        }
        t
    }

    /// The trig of `q_new` from that of `q_old` (`self`) by the angle-addition formulas, with
    /// `sin δ`, `cos δ` of the increment `δ = q_new − q_old` by their Taylor series (truncation
    /// error below 1e-17 for `|δ| ≤ 0.05`; a control step moves a joint by ≤ 0.003 rad at
    /// 1 kHz). If any joint moved more (or is not finite) all are evaluated directly. Rounding
    /// drifts by ~1e-16 per step, so callers resynchronise with [`Trig::of`] now and then.
    #[inline]
    pub fn advance(&self, q_old: &Joints, q_new: &Joints) -> Self {
        let d: [f64; N_JOINTS] = std::array::from_fn(|i| q_new[i] - q_old[i]);
        if !d.iter().all(|x| x.abs() <= Self::SERIES_MAX) {
            return Self::of(q_new);
        }
        let mut t = *self;
        for i in 0..N_JOINTS {
            let d = d[i];
            let d2 = d * d;
            // Horner forms of the series, with the reciprocals as constants (no division)
            let sd = d
                * (1.0 - d2 * (1.0 / 6.0) * (1.0 - d2 * (1.0 / 20.0) * (1.0 - d2 * (1.0 / 42.0))));
            let cd = 1.0
                - d2 * 0.5
                    * (1.0
                        - d2 * (1.0 / 12.0)
                            * (1.0 - d2 * (1.0 / 30.0) * (1.0 - d2 * (1.0 / 56.0))));
            let (s, c) = (self.s[i], self.c[i]);
            t.s[i] = s * cd + c * sd;
            t.c[i] = c * cd - s * sd;
        }
        t
    }
}

impl Kin {
    /// Tool-tip orientation.
    #[inline]
    pub fn tip_r(&self) -> &Matrix3<f64> {
        &self.r[TOOL]
    }
    /// Tool-tip position.
    #[inline]
    pub fn tip_p(&self) -> &Vector3<f64> {
        &self.p[TOOL]
    }
}

/// `x` limited to `[lo, hi]` without `f64::clamp`'s panic on `lo > hi` or NaN bounds
/// (the upper bound wins then).
#[inline]
pub(crate) fn clamp_to(x: f64, lo: f64, hi: f64) -> f64 {
    x.max(lo).min(hi)
}

/// Rotation about z by `a`.
#[inline]
pub(crate) fn rot_z(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// An [`Isometry3`] from a rotation matrix (assumed orthonormal) and a translation.
#[inline]
pub(crate) fn iso(r: &Matrix3<f64>, p: &Vector3<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(*p),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r)),
    )
}

/// Logarithm of a rotation matrix as a scaled axis (rotation vector), robust near π.
pub(crate) fn rot_log(m: &Matrix3<f64>) -> Vector3<f64> {
    // sin θ · axis from the skew part, cos θ from the trace
    let v = Vector3::new(
        m[(2, 1)] - m[(1, 2)],
        m[(0, 2)] - m[(2, 0)],
        m[(1, 0)] - m[(0, 1)],
    ) * 0.5;
    let s = v.norm();
    let c = ((m.trace() - 1.0) * 0.5).clamp(-1.0, 1.0);
    let theta = s.atan2(c);
    if c > -0.99 {
        if s < 1e-12 {
            return v;
        }
        return v * (theta / s);
    }
    // near π: the symmetric part is (1 − cos θ)·a·aᵀ + cos θ·I
    let b = (m + m.transpose()) * 0.5 - Matrix3::identity() * c;
    let i = (0..3)
        .max_by(|&x, &y| b[(x, x)].total_cmp(&b[(y, y)]))
        .unwrap_or(0);
    let mut a = b.column(i).into_owned();
    let n = a.norm();
    if n < 1e-15 {
        return Vector3::zeros();
    }
    a /= n;
    if a.dot(&v) < 0.0 {
        a = -a;
    }
    a * theta
}

/// Pose error `target ⊖ current` as a 6-vector in the table frame: position difference
/// (m), then the rotation vector of `R_target · R_currentᵀ` (rad).
pub(crate) fn pose_error(
    target_r: &Matrix3<f64>,
    target_p: &Vector3<f64>,
    r: &Matrix3<f64>,
    p: &Vector3<f64>,
) -> Vector6<f64> {
    let dp = target_p - p;
    let w = rot_log(&(target_r * r.transpose()));
    Vector6::new(dp.x, dp.y, dp.z, w.x, w.y, w.z)
}

/// The pusher orientation for yaw `theta`: tool z axis straight down, tool x axis
/// `(cos θ, sin θ, 0)`, i.e. `Rot_z(θ) · Rot_x(π)`.
#[inline]
pub(crate) fn down_rotation(theta: f64) -> Matrix3<f64> {
    let (s, c) = theta.sin_cos();
    Matrix3::new(c, s, 0.0, s, -c, 0.0, 0.0, 0.0, -1.0)
}

/// Yaw of a (nearly) downward-pointing orientation: inverse of [`down_rotation`], and for a
/// tilted tool the yaw of the closest downward orientation's x axis.
#[inline]
pub(crate) fn down_yaw(r: &Matrix3<f64>) -> f64 {
    (r[(1, 0)] + r[(0, 1)]).atan2(r[(0, 0)] - r[(1, 1)])
}

impl ArmModel {
    /// Frames and tool-tip Jacobian at `q` (the one kinematics pass everything else uses).
    pub(crate) fn kin(&self, q: &Joints) -> Kin {
        let mut k = Kin::default();
        self.kin_into(&KinConsts::of(self), &Trig::of(q), &mut k);
        k
    }

    /// The kinematics pass from the sines and cosines of the joint angles and the model's
    /// configuration-independent trigonometry, written into `out` (no allocation, no trig).
    ///
    /// Per joint, `R_i = R_{i−1} Rot_x(α) Rot_z(q_i)` is formed column-wise (`R_{i−1} Rot_x(α)`
    /// mixes columns 1 and 2, `Rot_z(q_i)` then columns 0 and 1) and the origin moves by
    /// `R_{i−1} Rot_x(α) (a, 0, d)ᵀ = a x_{i−1} + d z_i`.
    pub(crate) fn kin_into(&self, kc: &KinConsts, t: &Trig, out: &mut Kin) {
        type V3 = [f64; 3];
        #[inline(always)]
        fn lin(u: &V3, a: f64, v: &V3, b: f64) -> V3 {
            [
                u[0] * a + v[0] * b,
                u[1] * a + v[1] * b,
                u[2] * a + v[2] * b,
            ]
        }
        let [mut x, mut y, mut z] = kc.base_r.data.0;
        let mut p: V3 = [self.base.x, self.base.y, self.base.z];
        let mut zs = [[0.0; 3]; N_JOINTS];
        let mut ps = [[0.0; 3]; N_JOINTS];
        out.r[0] = kc.base_r;
        out.p[0] = Vector3::from(p);
        for i in 0..N_JOINTS {
            let row = &self.dh[i];
            let (sa, ca) = kc.alpha[i];
            let (s, c) = (t.s[i], t.c[i]);
            let m1 = lin(&y, ca, &z, sa);
            let m2 = lin(&z, ca, &y, -sa);
            let dp = lin(&x, row.a, &m2, row.d);
            p = [p[0] + dp[0], p[1] + dp[1], p[2] + dp[2]];
            let nx = lin(&x, c, &m1, s);
            y = lin(&m1, c, &x, -s);
            x = nx;
            z = m2;
            out.r[i + 1] = Matrix3::from_data(ArrayStorage([x, y, z]));
            out.p[i + 1] = Vector3::from(p);
            zs[i] = z;
            ps[i] = p;
        }
        let flange = lin(&p, 1.0, &z, self.flange);
        let tip = lin(&flange, 1.0, &z, self.tool.length);
        out.r[FLANGE] = out.r[7];
        out.p[FLANGE] = Vector3::from(flange);
        out.r[TOOL] = out.r[7];
        out.p[TOOL] = Vector3::from(tip);
        for i in 0..N_JOINTS {
            let (z, o) = (&zs[i], &ps[i]);
            let d = [tip[0] - o[0], tip[1] - o[1], tip[2] - o[2]];
            out.j.data.0[i] = [
                z[1] * d[2] - z[2] * d[1],
                z[2] * d[0] - z[0] * d[2],
                z[0] * d[1] - z[1] * d[0],
                z[0],
                z[1],
                z[2],
            ];
        }
    }

    /// All frames in the table frame: `[base, joint 1, …, joint 7, flange, tool tip]`. Joint
    /// `i`'s frame is the modified-DH frame `i` (it rotates about its own z axis by `q_i`).
    pub fn frames(&self, q: &Joints) -> [Isometry3<f64>; N_FRAMES] {
        let k = self.kin(q);
        std::array::from_fn(|i| iso(&k.r[i], &k.p[i]))
    }

    /// Tool-tip pose in the table frame (tool z axis = flange z axis).
    pub fn fk(&self, q: &Joints) -> Isometry3<f64> {
        let k = self.kin(q);
        iso(k.tip_r(), k.tip_p())
    }

    /// Geometric Jacobian of the tool tip in the table frame: rows 0–2 map q̇ to the tip's
    /// linear velocity (m/s), rows 3–5 to the angular velocity (rad/s). Column `i` is
    /// `[z_i × (p_tip − p_i); z_i]` with `z_i`, `p_i` the axis and origin of frame `i`.
    pub fn jacobian(&self, q: &Joints) -> Matrix6x7<f64> {
        self.kin(q).j
    }

    /// Yoshikawa's manipulability `√det(J Jᵀ)` of the tool-tip Jacobian (0 at a singularity).
    pub fn manipulability(&self, q: &Joints) -> f64 {
        manipulability_of(&self.kin(q).j)
    }

    /// Gradient of [`ArmModel::manipulability`] with respect to q, analytic:
    /// `∂w/∂q_k = w · tr(J⁺ ∂J/∂q_k)` with the geometric-Jacobian derivatives (the kinematic
    /// Hessian). At an exact singularity (J Jᵀ not positive definite) it falls back to central
    /// differences.
    pub fn manipulability_gradient(&self, q: &Joints) -> Joints {
        let k = self.kin(q);
        match manipulability_gradient_of(&k) {
            Some(g) => g,
            None => {
                let h = 1e-6;
                let mut g = Joints::zeros();
                for i in 0..N_JOINTS {
                    let mut qp = *q;
                    let mut qm = *q;
                    qp[i] += h;
                    qm[i] -= h;
                    g[i] = (self.manipulability(&qp) - self.manipulability(&qm)) / (2.0 * h);
                }
                g
            }
        }
    }

    /// Joint-limit cost (Zghal et al. / Chan & Dubey), scaled by 1/7 so it is 1 with every
    /// joint mid-range:
    /// `H(q) = (1/7) Σ (q_max − q_min)² / (4 (q_max − q)(q − q_min))`; it grows without
    /// bound towards a limit and is `+∞` at or beyond one.
    pub fn joint_limit_cost(&self, q: &Joints) -> f64 {
        let mut h = 0.0;
        for i in 0..N_JOINTS {
            let (l, u) = (self.limits.lower[i], self.limits.upper[i]);
            let (du, dl) = (u - q[i], q[i] - l);
            if du <= 0.0 || dl <= 0.0 {
                return f64::INFINITY;
            }
            h += (u - l) * (u - l) / (4.0 * du * dl);
        }
        h / N_JOINTS as f64
    }

    /// Gradient of [`ArmModel::joint_limit_cost`]:
    /// `∂H/∂q_i = (1/7)(q_max − q_min)² (2q_i − q_max − q_min) / (4 (q_max − q_i)² (q_i − q_min)²)`.
    /// At or beyond a limit it is evaluated 0.1 % of the range inside, so it stays finite and
    /// points back into the range.
    pub fn joint_limit_gradient(&self, q: &Joints) -> Joints {
        let mut g = Joints::zeros();
        for i in 0..N_JOINTS {
            let (l, u) = (self.limits.lower[i], self.limits.upper[i]);
            let range = u - l;
            let eps = 1e-3 * range;
            let x = clamp_to(q[i], l + eps, u - eps);
            let (du, dl) = (u - x, x - l);
            g[i] = range * range * (2.0 * x - u - l) / (4.0 * du * du * dl * dl);
        }
        g / N_JOINTS as f64
    }

    /// The tool-tip pose that puts the pusher at `(pose.x, pose.y, height)` in the table
    /// frame pointing straight down (tool z axis = −z of the table) with its x axis at yaw
    /// `pose.theta`: tool x = `(cos θ, sin θ, 0)`, tool y = `(sin θ, −cos θ, 0)`.
    pub fn pusher_target(&self, pose: &Pose2, height: f64) -> Isometry3<f64> {
        iso(
            &down_rotation(pose.theta),
            &Vector3::new(pose.x, pose.y, height),
        )
    }

    /// The planar pusher pose of `q`: tool-tip `(x, y)` and the yaw of the tool x axis
    /// (wrapped to (−π, π]); the inverse of [`ArmModel::pusher_target`].
    pub fn pusher_pose(&self, q: &Joints) -> Pose2 {
        let k = self.kin(q);
        pusher_pose_of(&k)
    }

    /// Frame origins projected on the table, `[base, joint 1, …, joint 7, flange, tool tip]`
    /// (for drawing the arm's shadow), metres in the table frame.
    pub fn joint_points_xy(&self, q: &Joints) -> Vec<[f64; 2]> {
        let k = self.kin(q);
        k.p.iter().map(|p| [p.x, p.y]).collect()
    }
}

/// Planar pusher pose from a kinematics pass.
#[inline]
pub(crate) fn pusher_pose_of(k: &Kin) -> Pose2 {
    let p = k.tip_p();
    Pose2::new(p.x, p.y, wrap_angle(down_yaw(k.tip_r())))
}

/// `√det(J Jᵀ)` via a Cholesky factorisation (0 when not positive definite).
pub(crate) fn manipulability_of(j: &Matrix6x7<f64>) -> f64 {
    let a: Matrix6<f64> = j * j.transpose();
    match a.cholesky() {
        Some(ch) => ch.l_dirty().diagonal().iter().product::<f64>().abs(),
        None => 0.0,
    }
}

/// Analytic manipulability gradient; `None` when J Jᵀ is not positive definite.
///
/// With `P = (J Jᵀ)⁻¹ J` (so `J⁺ = Pᵀ`), `∂w/∂q_k = w Σ_j ⟨P_j, ∂J_j/∂q_k⟩` and the columns
/// of the kinematic Hessian are `∂J_j/∂q_k = [z_k × Jv_j; z_k × z_j]` for `k < j` and
/// `[z_j × Jv_k; 0]` for `k ≥ j`. Triple products turn both sums into prefix/suffix sums:
/// `∂w/∂q_k = w (⟨z_k, Σ_{j>k} (Jv_j × Pv_j + z_j × Pw_j)⟩ + ⟨Jv_k, Σ_{j≤k} Pv_j × z_j⟩)`.
pub(crate) fn manipulability_gradient_of(k: &Kin) -> Option<Joints> {
    let j = &k.j;
    let a: Matrix6<f64> = j * j.transpose();
    let ch = a.cholesky()?;
    let w: f64 = ch.l_dirty().diagonal().iter().product::<f64>().abs();
    let p = ch.solve(j);
    let col = |m: &Matrix6x7<f64>, c: usize, r0: usize| -> Vector3<f64> {
        Vector3::new(m[(r0, c)], m[(r0 + 1, c)], m[(r0 + 2, c)])
    };
    let mut jv = [Vector3::zeros(); N_JOINTS];
    let mut z = [Vector3::zeros(); N_JOINTS];
    let mut pv = [Vector3::zeros(); N_JOINTS];
    let mut pw = [Vector3::zeros(); N_JOINTS];
    for c in 0..N_JOINTS {
        jv[c] = col(j, c, 0);
        z[c] = col(j, c, 3);
        pv[c] = col(&p, c, 0);
        pw[c] = col(&p, c, 3);
    }
    Some(gradient_sums(w, &jv, &z, &pv, &pw))
}

/// The prefix/suffix sums of [`manipulability_gradient_of`] from the columns of J
/// (`jv`, `z`) and of `P = (J Jᵀ)⁻¹ J` (`pv`, `pw`), scaled by the manipulability `w`.
pub(crate) fn gradient_sums(
    w: f64,
    jv: &[Vector3<f64>; N_JOINTS],
    z: &[Vector3<f64>; N_JOINTS],
    pv: &[Vector3<f64>; N_JOINTS],
    pw: &[Vector3<f64>; N_JOINTS],
) -> Joints {
    // suffix sums S_k = Σ_{j>k} (Jv_j × Pv_j + z_j × Pw_j)
    let mut suffix = [Vector3::zeros(); N_JOINTS];
    let mut acc = Vector3::zeros();
    for c in (0..N_JOINTS).rev() {
        suffix[c] = acc;
        acc += jv[c].cross(&pv[c]) + z[c].cross(&pw[c]);
    }
    let mut g = Joints::zeros();
    let mut prefix = Vector3::zeros();
    for c in 0..N_JOINTS {
        prefix += pv[c].cross(&z[c]);
        g[c] = w * (z[c].dot(&suffix[c]) + jv[c].dot(&prefix));
    }
    g
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Unit;
    use std::f64::consts::PI;

    #[test]
    fn rot_log_inverts_the_exponential_including_near_pi() {
        assert_eq!(rot_log(&Matrix3::identity()), Vector3::zeros());
        let axes = [
            Vector3::new(0.0, 0.0, 1.0),
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(0.3, -0.5, 0.8).normalize(),
        ];
        for axis in axes {
            for angle in [1e-9, 0.3, 2.0, PI - 0.05, PI - 1e-7, PI] {
                let r = Rotation3::from_axis_angle(&Unit::new_normalize(axis), angle);
                let w = rot_log(r.matrix());
                let back = Rotation3::new(w);
                assert!(
                    (back.matrix() - r.matrix()).amax() < 1e-9,
                    "axis {axis} angle {angle}: {w}"
                );
                assert!((w.norm() - angle).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn down_yaw_inverts_down_rotation() {
        for theta in [-3.0, -1.0, 0.0, 0.5, 2.0, 3.1] {
            let r = down_rotation(theta);
            assert!((r.determinant() - 1.0).abs() < 1e-12);
            assert!((down_yaw(&r) - theta).abs() < 1e-12);
        }
    }
}
