//! Forward kinematics, Jacobian, gradients and pusher conventions.
mod common;

use common::{pose_distance, Lcg};
use corral_arm::*;
use corral_core::math::Pose2;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3, Vector6};
use std::f64::consts::{FRAC_PI_2, FRAC_PI_3, PI};

fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol)
}

#[test]
fn fk_at_zero_has_the_flange_at_0_926_pointing_down() {
    let m = ArmModel::default();
    let f = m.frames(&Joints::zeros());
    let flange = f[FLANGE].translation.vector;
    assert!(
        close(flange.as_slice(), &[0.088, 0.0, 0.926], 1e-12),
        "{flange}"
    );
    let z = f[FLANGE].rotation * Vector3::z();
    assert!(close(z.as_slice(), &[0.0, 0.0, -1.0], 1e-12), "{z}");
    // the tool tip is `tool.length` further down
    let tip = m.fk(&Joints::zeros()).translation.vector;
    assert!(close(tip.as_slice(), &[0.088, 0.0, 0.926 - 0.2], 1e-12));
    // joint frames: shoulder at d1, everything on the base z axis up to the wrist
    assert!(close(
        f[1].translation.vector.as_slice(),
        &[0.0, 0.0, 0.333],
        1e-12
    ));
    assert!(close(
        f[3].translation.vector.as_slice(),
        &[0.0, 0.0, 0.649],
        1e-12
    ));
    assert!(close(
        f[5].translation.vector.as_slice(),
        &[0.0, 0.0, 1.033],
        1e-12
    ));
    // at q = 0 the tool x axis is the base x axis: pusher yaw 0
    assert!(m.pusher_pose(&Joints::zeros()).theta.abs() < 1e-12);
}

#[test]
fn fk_at_ready_matches_the_published_flange_pose() {
    // Franka's "ready" pose: flange at (0.3069, 0, 0.5903) m pointing down, the hand
    // (mounted −π/4 on the flange) aligned with the base axes
    let m = ArmModel::default();
    let q = panda_ready();
    let f = m.frames(&q);
    let flange = f[FLANGE].translation.vector;
    assert!(
        close(flange.as_slice(), &[0.30689, 0.0, 0.59028], 1e-5),
        "{flange}"
    );
    let z = f[FLANGE].rotation * Vector3::z();
    assert!(close(z.as_slice(), &[0.0, 0.0, -1.0], 1e-12));
    let yaw = m.pusher_pose(&q).theta;
    assert!((yaw + PI / 4.0).abs() < 1e-12, "{yaw}");
    // hand x axis = flange x rotated by −π/4 about the flange z axis = base x
    let hand = f[FLANGE].rotation * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -PI / 4.0);
    let hx = hand * Vector3::x();
    assert!(close(hx.as_slice(), &[1.0, 0.0, 0.0], 1e-12), "{hx}");
}

#[test]
fn the_base_pose_moves_every_frame() {
    let base = BasePose {
        x: 0.1,
        y: -0.2,
        z: 0.05,
        yaw: FRAC_PI_3,
    };
    let moved = ArmModel::panda(base);
    let origin = ArmModel::default();
    let b = Isometry3::from_parts(
        Translation3::new(0.1, -0.2, 0.05),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), FRAC_PI_3),
    );
    let mut rng = Lcg(7);
    for _ in 0..5 {
        let q = rng.joints(&origin, 0.0);
        let fa = moved.frames(&q);
        let fb = origin.frames(&q);
        for i in 0..N_FRAMES {
            let (dp, dr) = pose_distance(&fa[i], &(b * fb[i]));
            assert!(dp < 1e-12 && dr < 1e-9, "frame {i}: {dp} {dr}");
        }
        // the pusher yaw turns with the base
        let ya = moved.pusher_pose(&q).theta;
        let yb = origin.pusher_pose(&q).theta;
        let d = corral_core::math::wrap_angle(ya - yb - FRAC_PI_3);
        assert!(d.abs() < 1e-9);
        // manipulability is frame-invariant (rotation only changes J by a rotation)
        assert!((moved.manipulability(&q) - origin.manipulability(&q)).abs() < 1e-12);
    }
    assert_eq!(moved.joint_points_xy(&Joints::zeros())[0], [0.1, -0.2]);
}

#[test]
fn jacobian_matches_finite_differences_of_fk() {
    let m = ArmModel::panda(BasePose {
        x: -0.5,
        y: 0.1,
        z: 0.0,
        yaw: 0.3,
    });
    let mut rng = Lcg(42);
    let h = 1e-6;
    for _ in 0..10 {
        let q = rng.joints(&m, 0.0);
        let j = m.jacobian(&q);
        for i in 0..7 {
            let mut qp = q;
            let mut qm = q;
            qp[i] += h;
            qm[i] -= h;
            let (fp, fm) = (m.fk(&qp), m.fk(&qm));
            let v = (fp.translation.vector - fm.translation.vector) / (2.0 * h);
            let w = common::rotation_difference(&fp, &fm) / (2.0 * h);
            let fd = Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z);
            let col = j.column(i).into_owned();
            assert!(
                (fd - col).amax() < 1e-6,
                "q {q:?} joint {i}: fd {fd} analytic {col}"
            );
        }
    }
}

#[test]
fn manipulability_is_sqrt_det_and_its_gradient_matches_finite_differences() {
    let m = ArmModel::default();
    let mut rng = Lcg(3);
    let h = 1e-6;
    for _ in 0..10 {
        let q = rng.joints(&m, 0.05);
        let j = m.jacobian(&q);
        let w = m.manipulability(&q);
        assert!((w - (j * j.transpose()).determinant().max(0.0).sqrt()).abs() < 1e-10);
        let g = m.manipulability_gradient(&q);
        for i in 0..7 {
            let mut qp = q;
            let mut qm = q;
            qp[i] += h;
            qm[i] -= h;
            let fd = (m.manipulability(&qp) - m.manipulability(&qm)) / (2.0 * h);
            assert!(
                (fd - g[i]).abs() < 1e-6 * (1.0 + fd.abs()),
                "joint {i}: fd {fd} analytic {}",
                g[i]
            );
        }
    }
}

#[test]
fn joint_limit_cost_is_one_mid_range_and_its_gradient_matches() {
    let m = ArmModel::default();
    let mid = (m.lower() + m.upper()) / 2.0;
    assert!((m.joint_limit_cost(&mid) - 1.0).abs() < 1e-12);
    assert!(m.joint_limit_gradient(&mid).amax() < 1e-12);
    let mut rng = Lcg(9);
    let h = 1e-7;
    for _ in 0..10 {
        let q = rng.joints(&m, 0.1);
        let g = m.joint_limit_gradient(&q);
        for i in 0..7 {
            let mut qp = q;
            let mut qm = q;
            qp[i] += h;
            qm[i] -= h;
            let fd = (m.joint_limit_cost(&qp) - m.joint_limit_cost(&qm)) / (2.0 * h);
            assert!(
                (fd - g[i]).abs() < 1e-5 * (1.0 + fd.abs()),
                "joint {i}: {fd} vs {}",
                g[i]
            );
        }
    }
    // at and beyond a limit: infinite cost, finite gradient pointing back inside
    let mut q = mid;
    q[3] = m.limits.upper[3] + 0.1;
    assert!(m.joint_limit_cost(&q).is_infinite());
    let g = m.joint_limit_gradient(&q);
    assert!(g.iter().all(|x| x.is_finite()) && g[3] > 0.0);
}

#[test]
fn pusher_target_and_pusher_pose_are_inverse() {
    let m = ArmModel::panda(BasePose {
        x: -0.5,
        ..BasePose::default()
    });
    for theta in [0.0, 0.4, FRAC_PI_2, -2.0, PI] {
        let t = m.pusher_target(&Pose2::new(0.1, -0.05, theta), 0.02);
        let z = t.rotation * Vector3::z();
        let x = t.rotation * Vector3::x();
        assert!(close(z.as_slice(), &[0.0, 0.0, -1.0], 1e-12));
        assert!(close(x.as_slice(), &[theta.cos(), theta.sin(), 0.0], 1e-12));
        assert!(close(
            t.translation.vector.as_slice(),
            &[0.1, -0.05, 0.02],
            1e-15
        ));
        let q = m
            .ik(&t, &panda_ready(), &IkParams::default())
            .expect("reachable");
        let p = m.pusher_pose(&q);
        assert!((p.x - 0.1).abs() < 2e-4 && (p.y + 0.05).abs() < 2e-4);
        let d = corral_core::math::wrap_angle(p.theta - theta);
        assert!(d.abs() < 2e-3, "theta {theta}: got {}", p.theta);
    }
}

#[test]
fn joint_points_go_from_the_base_to_the_tool_tip() {
    let m = ArmModel::panda(BasePose {
        x: -0.4,
        y: 0.1,
        ..BasePose::default()
    });
    let q = panda_ready();
    let pts = m.joint_points_xy(&q);
    assert_eq!(pts.len(), N_FRAMES);
    assert_eq!(pts[0], [-0.4, 0.1]);
    let tip = m.fk(&q).translation.vector;
    assert_eq!(pts[N_FRAMES - 1], [tip.x, tip.y]);
}

#[test]
fn null_space_motion_leaves_the_pusher_still() {
    let m = ArmModel::panda(default_base_for(0.45, 0.42));
    // a valid but poorly conditioned configuration (elbow turned, wrist bent), so the
    // null-space objective has somewhere to go
    let q0 = Joints::from([0.3, -0.3, -0.9, -2.2, 0.6, 1.9, 0.2]);
    assert_eq!(m.check(&q0, &MonitorParams::default()), None);
    let p = ControlParams {
        damping: 1e-3,
        nullspace_gain: 2.0,
        ..ControlParams::default()
    };
    let start = m.fk(&q0);
    let mut q = q0;
    let h = 0.005;
    for _ in 0..400 {
        let qd = m.joint_velocity(&q, &Vector6::zeros(), &p);
        q += qd * h;
    }
    let moved = (q - q0).norm();
    let (dp, dr) = pose_distance(&m.fk(&q), &start);
    assert!(moved > 0.05, "null-space motion too small: {moved}");
    println!("null-space: q moved {moved:.4} rad, pusher {dp:.2e} m / {dr:.2e} rad");
    assert!(
        dp < 1e-4 && dr < 1e-4,
        "pusher moved: {dp} m, {dr} rad (q moved {moved})"
    );
    // and it improved the objective
    let w = |q: &Joints| m.manipulability(q) - 0.05 * m.joint_limit_cost(q);
    assert!(w(&q) > w(&q0));
}

#[test]
fn joint_velocity_tracks_a_twist_and_respects_velocity_limits() {
    let m = ArmModel::default();
    let q = panda_ready();
    let p = ControlParams {
        nullspace_gain: 0.0,
        ..ControlParams::default()
    };
    let twist = Vector6::new(0.05, -0.02, 0.01, 0.0, 0.0, 0.1);
    let qd = m.joint_velocity(&q, &twist, &p);
    let achieved = m.jacobian(&q) * qd;
    assert!(
        (achieved - twist).amax() < 1e-3 * twist.amax(),
        "{achieved}"
    );
    // a huge twist is scaled down as a whole, keeping its direction
    let big = twist * 1000.0;
    let qd_big = m.joint_velocity(&q, &big, &p);
    let ratio: Vec<f64> = (0..7)
        .map(|i| qd_big[i].abs() / PANDA_LIMITS.max_velocity[i])
        .collect();
    let worst = ratio.iter().cloned().fold(0.0, f64::max);
    assert!((worst - 1.0).abs() < 1e-9, "{ratio:?}");
    let dir = m.jacobian(&q) * qd_big;
    let cos = dir.dot(&big) / (dir.norm() * big.norm());
    assert!(cos > 0.999);
    // non-finite input gives zero, not NaN
    let nan = Vector6::new(f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0);
    assert_eq!(m.joint_velocity(&q, &nan, &p), Joints::zeros());
}

#[test]
fn the_dh_table_and_limits_are_franka_s() {
    let a: Vec<f64> = PANDA_DH.iter().map(|r| r.a).collect();
    let d: Vec<f64> = PANDA_DH.iter().map(|r| r.d).collect();
    let al: Vec<f64> = PANDA_DH.iter().map(|r| r.alpha).collect();
    assert_eq!(a, [0.0, 0.0, 0.0, 0.0825, -0.0825, 0.0, 0.088]);
    assert_eq!(d, [0.333, 0.0, 0.316, 0.0, 0.384, 0.0, 0.0]);
    let h = FRAC_PI_2;
    assert_eq!(al, [0.0, -h, h, h, -h, h, h]);
    assert_eq!(PANDA_FLANGE, 0.107);
    assert_eq!(PANDA_LIMITS.upper[3], -0.0698);
    assert_eq!(PANDA_LIMITS.lower[5], -0.0175);
    assert_eq!(PANDA_LIMITS.upper[5], 3.7525);
    // the ready pose is inside the limits
    let q = panda_ready();
    assert!((0..7).all(|i| q[i] > PANDA_LIMITS.lower[i] && q[i] < PANDA_LIMITS.upper[i]));
}
