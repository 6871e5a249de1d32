//! The control step of [`crate::ArmTracker::track`], computed lean: one kinematics pass per
//! new configuration shared by the monitors and the next step's Eq. 8, one `J Jᵀ` and its
//! Cholesky factor shared by the singularity monitor and the pseudo-inverse, joint trig by
//! angle addition, a held null-space gradient and a conservative skip of the self-collision
//! test. The reference path (every quantity recomputed every step) is
//! [`ArmModel::joint_velocity`] / [`ArmModel::check`]; the tracker's tests compare the two.

// dense 6 × 6 linear algebra reads best with explicit indices
#![allow(clippy::needless_range_loop)]

use crate::collision::self_collision_of;
use crate::control::ControlParams;
use crate::kinematics::{rot_log, Kin, KinConsts, Trig};
use crate::model::{rigid_body, ArmModel, Joints, Matrix6x7, FLANGE, N_JOINTS, TOOL};
use nalgebra::{Matrix3, Vector3, Vector6};

/// A symmetric 6 × 6 matrix, row-major.
pub(crate) type Mat6 = [[f64; 6]; 6];

/// `J Jᵀ`: the 21 distinct entries, each a 7-term dot product of two rows.
#[inline]
pub(crate) fn gram(j: &Matrix6x7<f64>) -> Mat6 {
    let cols = &j.data.0;
    // the rows of J as 7-vectors
    let rows: [[f64; N_JOINTS]; 6] = std::array::from_fn(|r| std::array::from_fn(|c| cols[c][r]));
    let dot = |a: &[f64; N_JOINTS], b: &[f64; N_JOINTS]| {
        a[0] * b[0]
            + a[1] * b[1]
            + a[2] * b[2]
            + a[3] * b[3]
            + a[4] * b[4]
            + a[5] * b[5]
            + a[6] * b[6]
    };
    let mut a = [[0.0; 6]; 6];
    for r in 0..6 {
        for s in 0..=r {
            let v = dot(&rows[r], &rows[s]);
            a[r][s] = v;
            a[s][r] = v;
        }
    }
    a
}

/// `L D Lᵀ = A + shift·I` factorisation of a symmetric 6 × 6 matrix (L unit lower
/// triangular, D diagonal): no square roots, one division per column.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Ldl6 {
    /// L strictly below the diagonal, D on it (the upper part is unused).
    m: Mat6,
    /// `1 / D`.
    inv_d: [f64; 6],
    /// `det(A + shift·I) = Π D`.
    det: f64,
}

impl Ldl6 {
    /// The factors of `a + shift·I` (right-looking: each column's pivot scales the column
    /// and updates the trailing lower triangle); `None` when it is not (numerically)
    /// positive definite.
    #[inline]
    pub fn new(a: &Mat6, shift: f64) -> Option<Self> {
        let mut m = *a;
        let mut inv_d = [0.0; 6];
        let mut det = 1.0;
        for j in 0..6 {
            m[j][j] += shift;
        }
        for j in 0..6 {
            let p = m[j][j];
            if p.is_nan() || p <= 0.0 {
                return None;
            }
            let inv = 1.0 / p;
            inv_d[j] = inv;
            det *= p;
            // column j of L D (before scaling) updates the trailing triangle
            let mut col = [0.0; 6];
            for i in j + 1..6 {
                col[i] = m[i][j];
                m[i][j] *= inv;
            }
            for i in j + 1..6 {
                for k in j + 1..=i {
                    m[i][k] -= m[i][j] * col[k];
                }
            }
        }
        Some(Self { m, inv_d, det })
    }

    /// The factors of `a` and of `a + shift·I` ([`Ldl6::new`] of both).
    #[inline]
    pub fn pair(a: &Mat6, shift: f64) -> (Option<Self>, Option<Self>) {
        (Self::new(a, 0.0), Self::new(a, shift))
    }

    /// `√det(A + shift·I)`.
    #[inline]
    pub fn sqrt_det(&self) -> f64 {
        self.det.abs().sqrt()
    }

    /// `(A + shift·I)⁻¹ b`.
    #[inline]
    pub fn solve(&self, b: &[f64; 6]) -> [f64; 6] {
        let mut y = *b;
        for i in 0..6 {
            for k in 0..i {
                y[i] -= self.m[i][k] * y[k];
            }
        }
        for i in 0..6 {
            y[i] *= self.inv_d[i];
        }
        for i in (0..6).rev() {
            for k in i + 1..6 {
                y[i] -= self.m[k][i] * y[k];
            }
        }
        y
    }
}

/// `J x` for a 7-vector `x`.
#[inline]
fn j_mul(j: &Matrix6x7<f64>, x: &Joints) -> [f64; 6] {
    let mut out = [0.0; 6];
    for (c, col) in j.data.0.iter().enumerate() {
        for r in 0..6 {
            out[r] += col[r] * x[c];
        }
    }
    out
}

/// `Jᵀ y` for a 6-vector `y`.
#[inline]
fn jt_mul(j: &Matrix6x7<f64>, y: &[f64; 6]) -> Joints {
    let mut out = Joints::zeros();
    for (c, col) in j.data.0.iter().enumerate() {
        let mut t = 0.0;
        for r in 0..6 {
            t += col[r] * y[r];
        }
        out[c] = t;
    }
    out
}

/// Everything the tracker keeps about one configuration.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Config {
    /// The configuration.
    pub q: Joints,
    /// Its joint trig.
    pub trig: Trig,
    /// Its kinematics.
    pub kin: Kin,
    /// Factor of `J Jᵀ` (`None`: not positive definite, manipulability 0).
    pub chol: Option<Ldl6>,
    /// Factor of `J Jᵀ + δ² I` (`None`: not positive definite, Eq. 8 gives 0).
    pub damped: Option<Ldl6>,
}

impl Config {
    /// A configuration evaluated from scratch, `damping` = δ of Eq. 8.
    pub fn new(m: &ArmModel, kc: &KinConsts, q: Joints, damping: f64) -> Self {
        let mut c = Self {
            q,
            trig: Trig::of(&q),
            kin: Kin::default(),
            chol: None,
            damped: None,
        };
        c.evaluate(m, kc, damping);
        c
    }

    /// Recomputes the kinematics, `J Jᵀ` and the factors of `J Jᵀ` and `J Jᵀ + δ² I` from
    /// `q` and `trig`.
    #[inline]
    pub fn evaluate(&mut self, m: &ArmModel, kc: &KinConsts, damping: f64) {
        m.kin_into(kc, &self.trig, &mut self.kin);
        (self.chol, self.damped) = Ldl6::pair(&gram(&self.kin.j), damping * damping);
    }

    /// Yoshikawa's manipulability `√det(J Jᵀ)` (0 when `J Jᵀ` is not positive definite), as
    /// [`ArmModel::manipulability`].
    #[inline]
    pub fn manipulability(&self) -> f64 {
        self.chol.as_ref().map_or(0.0, Ldl6::sqrt_det)
    }

    /// The null-space gradient `w_m ∇m − w_l ∇H` of Eq. 8 at this configuration, as
    /// [`ArmModel::eq8`] forms it (the manipulability term is left out where `J Jᵀ` is not
    /// positive definite).
    #[inline]
    pub fn nullspace_gradient(&self, m: &ArmModel, p: &ControlParams) -> Joints {
        let mut grad = Joints::zeros();
        if p.manipulability_weight != 0.0 {
            if let Some(ch) = &self.chol {
                grad += manipulability_gradient(&self.kin.j, ch) * p.manipulability_weight;
            }
        }
        if p.joint_limit_weight != 0.0 {
            grad -= m.joint_limit_gradient(&self.q) * p.joint_limit_weight;
        }
        grad
    }

    /// Eq. 8 without the velocity-limit scaling, as [`ArmModel::eq8`], with the null-space
    /// gradient `grad` given (`None`: no null-space term) and projected with this
    /// configuration's J: `q̇ = Jᵀ((J Jᵀ + δ² I)⁻¹ v − λ (J Jᵀ)⁻¹ J g) + λ g` (δ as given to
    /// [`Config::evaluate`]). Non-finite results give zero.
    #[inline]
    pub fn eq8(&self, twist: &Vector6<f64>, grad: Option<&Joints>, p: &ControlParams) -> Joints {
        let Some(ch_d) = &self.damped else {
            return Joints::zeros();
        };
        let j = &self.kin.j;
        let mut y = ch_d.solve(&[twist[0], twist[1], twist[2], twist[3], twist[4], twist[5]]);
        let mut qd = Joints::zeros();
        if let Some(g) = grad {
            let lambda = p.nullspace_gain;
            let jg = j_mul(j, g);
            let z = match &self.chol {
                Some(ch) => ch.solve(&jg),
                None => ch_d.solve(&jg),
            };
            for r in 0..6 {
                y[r] -= lambda * z[r];
            }
            qd = g * lambda;
        }
        qd += jt_mul(j, &y);
        if qd.iter().all(|x| x.is_finite()) {
            qd
        } else {
            Joints::zeros()
        }
    }
}

/// The analytic manipulability gradient of [`crate::kinematics::manipulability_gradient_of`]
/// from an existing factor of `J Jᵀ`.
fn manipulability_gradient(j: &Matrix6x7<f64>, ch: &Ldl6) -> Joints {
    let w = ch.sqrt_det();
    let mut jv = [Vector3::zeros(); N_JOINTS];
    let mut z = [Vector3::zeros(); N_JOINTS];
    let mut pv = [Vector3::zeros(); N_JOINTS];
    let mut pw = [Vector3::zeros(); N_JOINTS];
    for c in 0..N_JOINTS {
        let b = &j.data.0[c];
        let pc = ch.solve(b);
        jv[c] = Vector3::new(b[0], b[1], b[2]);
        z[c] = Vector3::new(b[3], b[4], b[5]);
        pv[c] = Vector3::new(pc[0], pc[1], pc[2]);
        pw[c] = Vector3::new(pc[3], pc[4], pc[5]);
    }
    crate::kinematics::gradient_sums(w, &jv, &z, &pv, &pw)
}

/// [`crate::kinematics::pose_error`] with the small-angle case of the rotation logarithm by
/// series: for `sin θ < 0.01` (and `cos θ > 0`), `θ / sin θ = 1 + s²/6 + 3s⁴/40 + 5s⁶/112`
/// (truncation below 1e-17) instead of an `atan2`; larger errors take [`rot_log`].
#[inline]
pub(crate) fn pose_error(
    target_r: &Matrix3<f64>,
    target_p: &Vector3<f64>,
    r: &Matrix3<f64>,
    p: &Vector3<f64>,
) -> Vector6<f64> {
    let dp = target_p - p;
    let m = target_r * r.transpose();
    let v = Vector3::new(
        m[(2, 1)] - m[(1, 2)],
        m[(0, 2)] - m[(2, 0)],
        m[(1, 0)] - m[(0, 1)],
    ) * 0.5;
    let s2 = v.norm_squared();
    let w = if s2 < 1e-4 && m.trace() > 1.0 {
        v * (1.0 + s2 * (1.0 / 6.0 + s2 * (3.0 / 40.0 + s2 * (5.0 / 112.0))))
    } else {
        rot_log(&m)
    };
    Vector6::new(dp.x, dp.y, dp.z, w.x, w.y, w.z)
}

/// Per joint, an upper bound of the distance from joint `i`'s axis to any point of a
/// capsule segment on a body that joint moves (m): the chain of link offsets from frame `i`
/// to the capsule's frame plus the farther segment end (triangle inequality, so it holds in
/// every configuration).
///
/// For any two configurations `q`, `q'`, a capsule segment point on body `b` moves relative
/// to a capsule on body `a < b` by at most `Σ_{a < i ≤ b} R_i |q'_i − q_i|` (in frame `a`
/// only joints `a+1..=b` move it, each at speed `≤ R_i |q̇_i|` along the straight joint-space
/// path from `q` to `q'`), so no pair's clearance drops by more than
/// `Σ_i R_i |q'_i − q_i|`.
pub(crate) fn collision_reach(m: &ArmModel) -> [f64; N_JOINTS] {
    let mut reach = [0.0f64; N_JOINTS];
    let link_len: [f64; N_JOINTS] = std::array::from_fn(|i| m.dh[i].a.hypot(m.dh[i].d));
    for c in &m.capsules {
        let body = rigid_body(c.link);
        // the segment ends in the body's frame: the flange and tool frames are the link-7
        // frame moved along its z axis
        let offset = match c.link {
            FLANGE => m.flange,
            TOOL => m.flange + m.tool.length,
            _ => 0.0,
        };
        let end = |e: [f64; 3]| Vector3::new(e[0], e[1], e[2] + offset).norm();
        let tail = end(c.a).max(end(c.b));
        // joint i (1-based) moves frames i..; frame j's origin is |t_j| from frame j−1's
        for i in 1..=body {
            let chain: f64 = (i + 1..=body).map(|f| link_len[f - 1]).sum();
            reach[i - 1] = reach[i - 1].max(chain + tail);
        }
    }
    reach
}

/// The conservative skip of the self-collision monitor.
///
/// It remembers the configuration `q_c` of the last full capsule test and the clearance
/// `d_c` found there. At a new `q`, `Σ_i R_i |q_i − q_{c,i}|` ([`collision_reach`]) bounds how
/// much any checked pair's clearance can have shrunk since, so while
/// `Σ_i R_i |q_i − q_{c,i}| + ε ≤ d_c − margin` (`ε` = 1 nm against rounding) every pair is
/// still at least `margin` apart and the test cannot fire: it is skipped. Otherwise the full
/// test runs (and becomes the new `q_c`, `d_c`). So the monitor fires at exactly the same
/// control step, with the same pair and clearance, as a test at every step. The bound is
/// path-independent (a function of `q − q_c` only), so it stays valid across `track` calls,
/// aborts and `move_to` jumps.
#[derive(Debug, Clone, Copy)]
pub(crate) struct CollisionGuard {
    q: Joints,
    clearance: f64,
    /// Full capsule tests run.
    pub full_tests: u64,
}

impl CollisionGuard {
    /// Rounding allowance of the skip test (m).
    const EPS: f64 = 1e-9;

    /// No full test yet: the next check runs it.
    pub fn new() -> Self {
        Self {
            q: Joints::zeros(),
            clearance: f64::NAN,
            full_tests: 0,
        }
    }

    /// The self-collision monitor at `cfg` (`Some((distance, links))` when it fires).
    #[inline]
    pub fn check(
        &mut self,
        m: &ArmModel,
        reach: &[f64; N_JOINTS],
        cfg: &Config,
        margin: f64,
    ) -> Option<(f64, (usize, usize))> {
        let mut moved = 0.0;
        for i in 0..N_JOINTS {
            moved += reach[i] * (cfg.q[i] - self.q[i]).abs();
        }
        if moved + Self::EPS <= self.clearance - margin {
            return None;
        }
        let (d, links) = self_collision_of(m, &cfg.kin);
        self.q = cfg.q;
        self.clearance = d;
        self.full_tests += 1;
        (d.is_nan() || d < margin).then_some((d, links))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{panda_ready, TOOL};
    use crate::monitor::MonitorParams;

    /// A seeded generator in [0, 1).
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
        fn joints(&mut self, m: &ArmModel) -> Joints {
            Joints::from_fn(|i, _| {
                let (l, u) = (m.limits.lower[i], m.limits.upper[i]);
                l + self.next() * (u - l)
            })
        }
    }

    fn config(m: &ArmModel, q: Joints) -> Config {
        Config::new(m, &KinConsts::of(m), q, 0.01)
    }

    #[test]
    fn the_step_primitives_match_the_reference_ones() {
        let m = ArmModel::default();
        let mut rng = Lcg(3);
        for _ in 0..200 {
            let q = rng.joints(&m);
            // trig by angle addition
            let q2 = q + Joints::from_fn(|_, _| (rng.next() - 0.5) * 0.01);
            let t = Trig::of(&q).advance(&q, &q2);
            let exact = Trig::of(&q2);
            for i in 0..N_JOINTS {
                assert!((t.s[i] - exact.s[i]).abs() < 1e-15 && (t.c[i] - exact.c[i]).abs() < 1e-15);
            }
            // kinematics, manipulability, the factors' solves, Eq. 8
            let c = config(&m, q);
            let k = m.kin(&q);
            assert!((c.kin.j - k.j).amax() < 1e-14);
            let (w, w_ref) = (c.manipulability(), m.manipulability(&q));
            assert!((w - w_ref).abs() < 1e-12, "{w} {w_ref} at {q}");
            let a: nalgebra::Matrix6<f64> = k.j * k.j.transpose();
            let b = [0.1, -0.2, 0.3, 0.05, -0.4, 0.2];
            let x = c.damped.expect("damped factor").solve(&b);
            let ad = a + nalgebra::Matrix6::identity() * 1e-4;
            let r = ad * nalgebra::Vector6::from(x) - nalgebra::Vector6::from(b);
            assert!(r.amax() < 1e-10, "{r}");
            let cp = ControlParams::default();
            let v = nalgebra::Vector6::from(b);
            let grad = c.nullspace_gradient(&m, &cp);
            let qd = c.eq8(&v, Some(&grad), &cp);
            let qd_ref = m.eq8(&q, &k, &v, &cp);
            assert!(
                (qd - qd_ref).amax() < 1e-8 * (1.0 + qd_ref.amax()),
                "{qd} {qd_ref}"
            );
        }
        // singular J Jᵀ: no factor, manipulability 0, Eq. 8 still finite
        let q = Joints::from([0.0, 0.0, 0.0, -0.1, 0.0, 0.0, 0.0]);
        let c = config(&m, q);
        assert!(c.manipulability() < 1e-3);
        assert!(Ldl6::new(&[[0.0; 6]; 6], 0.0).is_none());
        assert!(Ldl6::new(&[[f64::NAN; 6]; 6], 1.0).is_none());
    }

    #[test]
    fn the_reach_bound_holds_between_any_two_configurations() {
        let m = ArmModel::default();
        let reach = collision_reach(&m);
        // the tool reaches farthest: joint 1's bound spans the whole arm
        assert!(reach[0] > 1.0 && reach[0] < 1.4, "{reach:?}");
        assert!(reach.windows(2).all(|w| w[0] >= w[1]), "{reach:?}");
        let mut rng = Lcg(7);
        for _ in 0..2000 {
            let q = rng.joints(&m);
            // small and large moves
            let scale = [1e-3, 1e-2, 0.1, 1.0][(rng.next() * 4.0) as usize];
            let q2 = q + Joints::from_fn(|_, _| (rng.next() - 0.5) * scale);
            let (d, _) = m.self_collision_distance(&q);
            let (d2, _) = m.self_collision_distance(&q2);
            let bound: f64 = (0..N_JOINTS).map(|i| reach[i] * (q2[i] - q[i]).abs()).sum();
            assert!(
                d - d2 <= bound + 1e-12,
                "{q} → {q2}: {d} → {d2}, bound {bound}"
            );
        }
    }

    /// A self-collision found: clearance and capsule frames.
    type Hit = (f64, (usize, usize));

    /// Follows `path` (straight joint-space segments) in steps of at most `step` rad per
    /// joint, checking the guard and the every-step capsule test at each configuration;
    /// returns (steps, full tests, first step where the monitor fires and its result).
    fn compare_along(
        m: &ArmModel,
        path: &[Joints],
        step: f64,
    ) -> (usize, u64, Option<(usize, Hit)>) {
        let margin = MonitorParams::default().self_collision_margin;
        let reach = collision_reach(m);
        let mut guard = CollisionGuard::new();
        let mut first = None;
        let mut steps = 0;
        for w in path.windows(2) {
            let n = ((w[1] - w[0]).amax() / step).ceil().max(1.0) as usize;
            for i in 1..=n {
                let q = w[0] + (w[1] - w[0]) * (i as f64 / n as f64);
                steps += 1;
                let every = m.self_collision_distance(&q);
                let every = (every.0 < margin).then_some(every);
                let fast = guard.check(m, &reach, &config(m, q), margin);
                assert_eq!(fast, every, "step {steps}, q = {q}");
                if first.is_none() {
                    first = fast.map(|f| (steps, f));
                }
            }
        }
        (steps, guard.full_tests, first)
    }

    #[test]
    fn a_folding_motion_is_caught_at_the_same_step_as_with_a_test_every_step() {
        let m = ArmModel::default();
        // from the ready pose, fold the elbow with the shoulder forward (towards the pose
        // where the hand lies on the base) at 2 mrad per joint and control step (2 rad/s at
        // 1 kHz): the tool reaches the base first
        let fold = Joints::from([0.0, 0.5, 0.0, -3.0, 0.0, 2.5, 0.785]);
        let (steps, full, first) = compare_along(&m, &[panda_ready(), fold], 2e-3);
        let (at, (d, links)) = first.expect("the fold collides");
        assert_eq!(links, (0, TOOL));
        assert!(d < 0.005);
        println!("fold: {steps} steps, caught at {at}, {full} full capsule tests");
        assert!(full < steps as u64 / 3, "{full} of {steps}");
        // with the wrist straight the tool comes onto link 1
        let fold = Joints::from([0.0, 0.0, 0.0, -3.0, 0.0, 1.5, 0.785]);
        let (_, _, first) = compare_along(&m, &[panda_ready(), fold], 2e-3);
        assert_eq!(first.expect("collides").1 .1, (1, TOOL));
    }

    #[test]
    fn the_guard_decides_as_the_every_step_test_on_random_motions() {
        // a random walk with occasional jumps (as after `move_to` or an abort), through
        // colliding and free configurations alike
        let m = ArmModel::default();
        let mut rng = Lcg(11);
        let mut path = vec![panda_ready()];
        for _ in 0..40 {
            path.push(rng.joints(&m));
        }
        let (steps, full, first) = compare_along(&m, &path, 5e-3);
        assert!(first.is_some());
        println!("random motion: {steps} steps, {full} full capsule tests");
        assert!(full < steps as u64);
    }
}
