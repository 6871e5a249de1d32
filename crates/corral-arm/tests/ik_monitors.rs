//! Inverse kinematics and the monitors.
mod common;

use common::pose_distance;
use corral_arm::*;
use corral_core::math::Pose2;
use std::f64::consts::{FRAC_PI_2, PI};

#[test]
fn ik_round_trips_over_the_reachable_table() {
    // a 0.45 m x 0.42 m table (corral's ocp tasks) with the default base
    let (w, d) = (0.45, 0.42);
    let m = ArmModel::panda(default_base_for(w, d));
    let p = IkParams::default();
    let mon = MonitorParams::default();
    let mut n = 0;
    for &h in &[0.01, 0.10] {
        for &yaw in &[0.0, FRAC_PI_2, -2.5] {
            for ix in 0..=6 {
                for iy in 0..=6 {
                    let x = -w / 2.0 + w * ix as f64 / 6.0;
                    let y = -d / 2.0 + d * iy as f64 / 6.0;
                    let target = m.pusher_target(&Pose2::new(x, y, yaw), h);
                    let q = m
                        .ik(&target, &panda_ready(), &p)
                        .unwrap_or_else(|e| panic!("({x}, {y}, {h}, {yaw}): {e}"));
                    let (dp, dr) = pose_distance(&m.fk(&q), &target);
                    assert!(dp <= p.tolerance_m && dr <= p.tolerance_rad, "{dp} {dr}");
                    assert_eq!(m.check(&q, &mon), None);
                    for i in 0..7 {
                        assert!(q[i] >= m.limits.lower[i] + p.limit_margin - 1e-12);
                        assert!(q[i] <= m.limits.upper[i] - p.limit_margin + 1e-12);
                    }
                    n += 1;
                }
            }
        }
    }
    assert_eq!(n, 294);
}

#[test]
fn ik_is_deterministic_and_prefers_the_seed_s_branch() {
    let m = ArmModel::panda(default_base_for(0.45, 0.42));
    let t1 = m.pusher_target(&Pose2::new(0.0, 0.0, 0.0), 0.01);
    let t2 = m.pusher_target(&Pose2::new(0.01, 0.0, 0.0), 0.01);
    let p = IkParams::default();
    let a = m.ik(&t1, &panda_ready(), &p).expect("reachable");
    let b = m.ik(&t1, &panda_ready(), &p).expect("reachable");
    assert_eq!(a, b);
    // a 1 cm step from a solution stays close in joint space
    let c = m.ik(&t2, &a, &p).expect("reachable");
    assert!((c - a).norm() < 0.1, "{}", (c - a).norm());
}

#[test]
fn ik_beyond_reach_is_a_clean_error() {
    let m = ArmModel::panda(default_base_for(0.45, 0.42));
    let base = m.base;
    // 1.5 m in front of the base
    let target = m.pusher_target(&Pose2::new(base.x + 1.5, 0.0, 0.0), 0.01);
    match m.ik(&target, &panda_ready(), &IkParams::default()) {
        Err(ArmError::Unreachable {
            target: t,
            position_error,
            attempts,
            ..
        }) => {
            assert!((t[0] - (base.x + 1.5)).abs() < 1e-12 && t[2] == 0.01);
            // the arm reaches about 0.8 m: the best error is the rest
            assert!(
                position_error > 0.6 && position_error < 0.8,
                "{position_error}"
            );
            assert_eq!(attempts, 1 + IkParams::default().restarts);
        }
        other => panic!("expected Unreachable, got {other:?}"),
    }
    let e = m
        .ik(&target, &panda_ready(), &IkParams::default())
        .unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("unreachable") && msg.contains("default_base_for"),
        "{msg}"
    );
    // non-finite input
    let nan = m.pusher_target(&Pose2::new(f64::NAN, 0.0, 0.0), 0.01);
    assert!(matches!(
        m.ik(&nan, &panda_ready(), &IkParams::default()),
        Err(ArmError::NonFinite { .. })
    ));
    let mut seed = panda_ready();
    seed[2] = f64::INFINITY;
    let ok_target = m.pusher_target(&Pose2::new(0.0, 0.0, 0.0), 0.01);
    assert!(matches!(
        m.ik(&ok_target, &seed, &IkParams::default()),
        Err(ArmError::NonFinite { .. })
    ));
}

#[test]
fn restart_seeds_are_fixed_and_inside_the_limits() {
    let m = ArmModel::panda(default_base_for(0.45, 0.42));
    let t = m.pusher_target(&Pose2::new(0.1, 0.2, PI), 0.01);
    let a = m.restart_seeds(&t, 8);
    assert_eq!(a, m.restart_seeds(&t, 8));
    assert_eq!(a.len(), 8);
    for q in &a {
        for i in 0..7 {
            assert!(q[i] >= m.limits.lower[i] && q[i] <= m.limits.upper[i]);
        }
    }
}

#[test]
fn the_ready_pose_passes_every_monitor() {
    let m = ArmModel::default();
    assert_eq!(m.check(&panda_ready(), &MonitorParams::default()), None);
    let (d, _) = m.self_collision_distance(&panda_ready());
    assert!(d > 0.02, "{d}");
}

#[test]
fn a_joint_at_its_limit_triggers_joint_limit() {
    let m = ArmModel::default();
    let mut q = panda_ready();
    q[3] = m.limits.upper[3];
    assert_eq!(
        m.check(&q, &MonitorParams::default()),
        Some(MonitorEvent::JointLimit {
            joint: 3,
            value: q[3]
        })
    );
    let mut q = panda_ready();
    q[0] = m.limits.lower[0] + 0.01; // inside the limit but within the 0.02 rad margin
    assert!(matches!(
        m.check(&q, &MonitorParams::default()),
        Some(MonitorEvent::JointLimit { joint: 0, .. })
    ));
    let mut q = panda_ready();
    q[6] = f64::NAN;
    assert!(matches!(
        m.check(&q, &MonitorParams::default()),
        Some(MonitorEvent::JointLimit { joint: 6, .. })
    ));
}

#[test]
fn a_stretched_out_arm_triggers_singularity() {
    let m = ArmModel::default();
    // straight up, elbow as open as it goes: joints 1, 3, 5 almost aligned
    let q = Joints::from([0.0, 0.0, 0.0, -0.1, 0.0, 1.5, 0.0]);
    match m.check(&q, &MonitorParams::default()) {
        Some(MonitorEvent::Singularity { manipulability }) => {
            assert!(manipulability < 0.005, "{manipulability}")
        }
        other => panic!("expected Singularity, got {other:?}"),
    }
    // the exact singularity: manipulability 0 and a finite gradient
    let q = Joints::from([0.0, 0.0, 0.0, -0.1, 0.0, 0.0, 0.0]);
    assert!(m.manipulability(&q) < 1e-3);
    assert!(m.manipulability_gradient(&q).iter().all(|g| g.is_finite()));
}

#[test]
fn a_folded_arm_triggers_self_collision() {
    let m = ArmModel::default();
    // elbow folded with the shoulder forward: the hand comes down onto the base
    let q = Joints::from([0.0, 0.5, 0.0, -3.0, 0.0, 2.5, 0.785]);
    match m.check(&q, &MonitorParams::default()) {
        Some(MonitorEvent::SelfCollision { links, distance }) => {
            assert_eq!(links, (0, FLANGE), "{links:?}");
            assert!(distance < 0.0);
        }
        other => panic!("expected SelfCollision, got {other:?}"),
    }
    // the same with the wrist straight: the tool hits link 1
    let q = Joints::from([0.0, 0.0, 0.0, -3.0, 0.0, 1.5, 0.785]);
    assert!(matches!(
        m.check(&q, &MonitorParams::default()),
        Some(MonitorEvent::SelfCollision {
            links: (1, TOOL),
            ..
        })
    ));
}

#[test]
fn capsule_pairs_skip_neighbours_and_the_rigid_hand() {
    assert!(!checked_link_pair(3, 4));
    assert!(!checked_link_pair(7, FLANGE));
    assert!(!checked_link_pair(6, TOOL)); // tool is on link 7, neighbour of 6
    assert!(!checked_link_pair(5, 7));
    assert!(checked_link_pair(5, FLANGE));
    assert!(checked_link_pair(0, TOOL));
    assert!(checked_link_pair(1, 3));
    // the tool capsule follows the tool
    let mut m = ArmModel::default();
    m.set_tool(Tool {
        length: 0.3,
        radius: 0.02,
    });
    let tool_caps: Vec<_> = m.capsules.iter().filter(|c| c.link == TOOL).collect();
    assert_eq!(tool_caps.len(), 1);
    assert_eq!(tool_caps[0].a, [0.0, 0.0, -0.3]);
    assert_eq!(tool_caps[0].radius, 0.02);
}

#[test]
fn monitor_events_serialise() {
    let e = MonitorEvent::SelfCollision {
        links: (1, 9),
        distance: -0.01,
    };
    let s = serde_json::to_string(&e).expect("serialise");
    let back: MonitorEvent = serde_json::from_str(&s).expect("deserialise");
    assert_eq!(back, e);
    assert!(e.to_string().contains("self-collision"));
}

#[test]
fn absurd_ik_parameters_do_not_panic() {
    let m = ArmModel::panda(default_base_for(0.45, 0.42));
    let t = m.pusher_target(&Pose2::new(0.0, 0.0, 0.0), 0.01);
    for margin in [2.0, -1.0, f64::NAN] {
        let p = IkParams {
            limit_margin: margin,
            ..IkParams::default()
        };
        let _ = m.ik(&t, &panda_ready(), &p);
    }
    let p = IkParams {
        max_iterations: 0,
        restarts: 100,
        ..IkParams::default()
    };
    let _ = m.ik(&t, &panda_ready(), &p);
    // inverted limits in the model data
    let mut bad = m.clone();
    bad.limits.lower[3] = 1.0;
    bad.limits.upper[3] = -1.0;
    let _ = bad.ik(&t, &panda_ready(), &IkParams::default());
    let _ = bad.joint_limit_gradient(&panda_ready());
}
