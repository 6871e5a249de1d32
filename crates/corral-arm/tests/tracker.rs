//! The tracker the executor drives: moves, pushes, refusals and returns.
use corral_arm::*;
use corral_core::math::{wrap_angle, Pose2};

fn tracker() -> ArmTracker {
    ArmTracker::new(ArmParams {
        base: default_base_for(0.45, 0.42),
        ..ArmParams::default()
    })
}

fn lower_at(arm: &mut ArmTracker, p: &Pose2) {
    let (transit, push) = (arm.params().transit_height, arm.params().push_height);
    arm.move_to(p, transit).expect("transit reachable");
    arm.move_to(p, push).expect("push start reachable");
    arm.begin_push();
}

/// Follows `from → to` at `speed` m/s with one `track` call per `dt`; returns the largest
/// position and yaw errors between each target and the pose reached.
fn follow(arm: &mut ArmTracker, from: Pose2, to: Pose2, speed: f64, dt: f64) -> (f64, f64) {
    let len = from.position().dist(to.position());
    let n = (len / (speed * dt)).round().max(1.0) as usize;
    let (mut ep, mut ey) = (0.0f64, 0.0f64);
    for i in 1..=n {
        let s = i as f64 / n as f64;
        let target = Pose2::new(
            from.x + (to.x - from.x) * s,
            from.y + (to.y - from.y) * s,
            from.theta + wrap_angle(to.theta - from.theta) * s,
        );
        let got = arm
            .track(&target, dt)
            .unwrap_or_else(|e| panic!("step {i}: {e}"));
        ep = ep.max(got.position().dist(target.position()));
        ey = ey.max(wrap_angle(got.theta - target.theta).abs());
    }
    (ep, ey)
}

#[test]
fn track_follows_a_straight_10_cm_push_within_a_millimetre() {
    let mut arm = tracker();
    let (a, b) = (Pose2::new(-0.05, 0.05, 0.3), Pose2::new(0.05, 0.05, 0.3));
    lower_at(&mut arm, &a);
    let steps0 = arm.stats().control_steps;
    let (ep, ey) = follow(&mut arm, a, b, 0.1, 0.01);
    assert!(ep < 1e-3, "position error {ep}");
    assert!(ey < 1e-2, "yaw error {ey}");
    // 1 s at 1 kHz
    assert_eq!(arm.stats().control_steps - steps0, 1000);
    assert_eq!(arm.stats().events.total(), 0);
    // the tip stayed at push height
    let tip = arm.model().fk(&arm.q()).translation.vector;
    assert!((tip.z - arm.params().push_height).abs() < 1e-3);
    println!(
        "10 cm push at 0.1 m/s: max error {:.2e} m, {:.2e} rad",
        ep, ey
    );
}

#[test]
fn track_follows_at_one_call_per_tick_and_turns_a_fence() {
    let mut arm = tracker();
    let a = Pose2::new(0.0, -0.1, 0.0);
    lower_at(&mut arm, &a);
    // diagonal, one call per control tick
    let b = Pose2::new(0.07, -0.03, 0.0);
    let (ep, _) = follow(&mut arm, a, b, 0.1, 0.001);
    assert!(ep < 1e-3, "{ep}");
    // turning in place by 90° at 0.5 rad/s (a fence pusher re-orienting)
    let c = Pose2::new(0.07, -0.03, std::f64::consts::FRAC_PI_2);
    let n = (std::f64::consts::FRAC_PI_2 / 0.005).round() as usize;
    let mut ey = 0.0f64;
    for i in 1..=n {
        let t = Pose2::new(c.x, c.y, c.theta * i as f64 / n as f64);
        let got = arm.track(&t, 0.01).expect("turn");
        ey = ey.max(wrap_angle(got.theta - t.theta).abs());
        assert!(got.position().dist(c.position()) < 1e-3);
    }
    assert!(ey < 1e-2, "{ey}");
}

#[test]
fn a_long_push_loop_raises_no_event_and_stays_accurate() {
    // a 20 cm square at 0.1 m/s (8 s, 8000 control steps), yaw 0
    let mut arm = tracker();
    let corners = [
        Pose2::new(-0.1, -0.1, 0.0),
        Pose2::new(0.1, -0.1, 0.0),
        Pose2::new(0.1, 0.1, 0.0),
        Pose2::new(-0.1, 0.1, 0.0),
        Pose2::new(-0.1, -0.1, 0.0),
    ];
    lower_at(&mut arm, &corners[0]);
    let mut worst = 0.0f64;
    for w in corners.windows(2) {
        let (ep, _) = follow(&mut arm, w[0], w[1], 0.1, 0.01);
        worst = worst.max(ep);
    }
    assert!(worst < 1e-3, "{worst}");
    assert_eq!(arm.stats().events.total(), 0);
    assert!(arm.stats().joint_path_rad > 0.5);
    let m = arm.model().manipulability(&arm.q());
    assert!(m > arm.params().monitor.manipulability_min);
}

#[test]
fn move_to_beyond_reach_is_refused_without_moving() {
    let mut arm = tracker();
    let q = arm.q();
    let far = Pose2::new(arm.params().base.x + 1.5, 0.0, 0.0);
    assert!(!arm.can_reach(&far, 0.1));
    assert_eq!(arm.move_to(&far, 0.1), Err(MonitorEvent::Unreachable));
    assert_eq!(arm.q(), q);
    assert_eq!(arm.stats().events.unreachable, 1);
    assert_eq!(arm.stats().joint_path_rad, 0.0);
    assert!(matches!(
        arm.last_ik_error(),
        Some(ArmError::Unreachable { .. })
    ));
    // reachable afterwards, and the error is cleared
    let centre = Pose2::new(0.0, 0.0, 0.0);
    assert!(arm.can_reach(&centre, 0.1));
    arm.move_to(&centre, 0.1).expect("reachable");
    assert!(arm.last_ik_error().is_none());
    assert!(arm.stats().joint_path_rad > 0.0);
    assert!(arm.stats().control_time_s > 0.0);
}

#[test]
fn a_push_past_the_edge_of_reach_returns_to_the_push_start() {
    let mut arm = tracker();
    let base_x = arm.params().base.x;
    // start 0.72 m in front of the base, then push straight away from it
    let start = Pose2::new(base_x + 0.72, 0.0, 0.0);
    lower_at(&mut arm, &start);
    // a few centimetres fine, the start configuration is what we return to
    let mid = Pose2::new(base_x + 0.75, 0.0, 0.0);
    let q_start = arm.q();
    let (ep, _) = follow(&mut arm, start, mid, 0.1, 0.01);
    assert!(ep < 1e-3);
    assert_ne!(arm.q(), q_start);
    // then on to 0.95 m: some monitor must stop it
    let mut result = Ok(mid);
    let mut x = mid.x;
    while x < base_x + 0.95 {
        x += 0.001;
        result = arm.track(&Pose2::new(x, 0.0, 0.0), 0.01);
        if result.is_err() {
            break;
        }
    }
    let event = result.expect_err("the arm cannot reach 0.95 m");
    assert_ne!(
        event,
        MonitorEvent::Unreachable,
        "a monitor should fire before the error grows"
    );
    assert_eq!(arm.q(), q_start, "back at the push start");
    assert!(arm.q().iter().all(|v| v.is_finite()));
    assert_eq!(arm.stats().events.total(), 1);
    println!(
        "edge of reach: {event} at x = {:.3} m from the base",
        x - base_x
    );
    // the pusher pose is the start's again, and a new push from there works
    let p = arm.pusher_pose();
    assert!(p.position().dist(start.position()) < 1e-3);
    let back = Pose2::new(base_x + 0.70, 0.0, 0.0);
    let (ep, _) = follow(&mut arm, start, back, 0.1, 0.01);
    assert!(ep < 1e-3);
}

#[test]
fn move_to_at_the_edge_of_reach_is_refused_cleanly() {
    let mut arm = tracker();
    let base_x = arm.params().base.x;
    let q = arm.q();
    let r = arm.move_to(&Pose2::new(base_x + 0.83, 0.0, 0.0), 0.01);
    assert_eq!(r, Err(MonitorEvent::Unreachable));
    assert_eq!(arm.q(), q);
    assert_eq!(arm.stats().events.unreachable, 1);
    // and too close to the base
    let r = arm.move_to(&Pose2::new(base_x + 0.15, 0.0, 0.0), 0.01);
    assert_eq!(r, Err(MonitorEvent::Unreachable));
    assert_eq!(arm.q(), q);
    assert_eq!(arm.stats().events.unreachable, 2);
}

#[test]
fn invalid_requests_are_refused_without_panicking() {
    let mut arm = tracker();
    lower_at(&mut arm, &Pose2::new(0.0, 0.0, 0.0));
    let q = arm.q();
    let before = arm.pusher_pose();
    assert_eq!(
        arm.track(&Pose2::new(f64::NAN, 0.0, 0.0), 0.01),
        Err(MonitorEvent::Unreachable)
    );
    assert_eq!(arm.track(&before, -1.0), Err(MonitorEvent::Unreachable));
    assert_eq!(
        arm.track(&before, f64::INFINITY),
        Err(MonitorEvent::Unreachable)
    );
    assert_eq!(
        arm.move_to(&Pose2::new(0.0, f64::INFINITY, 0.0), 0.1),
        Err(MonitorEvent::Unreachable)
    );
    assert!(!arm.can_reach(&Pose2::new(0.0, 0.0, f64::NAN), 0.1));
    assert_eq!(arm.q(), q);
    assert_eq!(arm.stats().events.unreachable, 4);
    // dt = 0: nothing happens
    assert_eq!(arm.track(&before, 0.0), Ok(before));
    // a jump the arm cannot follow in one tick is reported, not followed blindly
    let jump = Pose2::new(before.x + 0.1, before.y, 0.0);
    assert_eq!(arm.track(&jump, 0.001), Err(MonitorEvent::Unreachable));
    assert_eq!(arm.q(), q);
}

#[test]
fn track_runs_ceil_dt_times_rate_steps() {
    let mut arm = tracker();
    let p = Pose2::new(0.0, 0.0, 0.0);
    lower_at(&mut arm, &p);
    arm.track(&p, 0.0105).expect("still");
    assert_eq!(arm.stats().control_steps, 11);
    arm.track(&p, 0.001).expect("still");
    assert_eq!(arm.stats().control_steps, 12);
}

#[test]
fn stats_and_params_serialise() {
    let arm = tracker();
    let s = serde_json::to_string(arm.stats()).expect("stats");
    assert!(s.contains("joint_path_rad"));
    let p = serde_json::to_string(arm.params()).expect("params");
    let back: ArmParams = serde_json::from_str(&p).expect("params back");
    assert_eq!(&back, arm.params());
}

#[test]
fn a_rotated_base_behind_another_edge_works_the_same() {
    // the robot behind the −y edge of a 0.42 m table, facing +y
    let b = default_base_for(0.42, 0.42);
    let base = BasePose {
        x: 0.0,
        y: b.x,
        z: 0.0,
        yaw: std::f64::consts::FRAC_PI_2,
    };
    let mut arm = ArmTracker::new(ArmParams {
        base,
        ..ArmParams::default()
    });
    let (a, c) = (Pose2::new(0.05, -0.05, 1.0), Pose2::new(0.05, 0.05, 1.0));
    lower_at(&mut arm, &a);
    let (ep, ey) = follow(&mut arm, a, c, 0.1, 0.01);
    assert!(ep < 1e-3 && ey < 1e-2, "{ep} {ey}");
    let pts = arm.model().joint_points_xy(&arm.q());
    assert_eq!(pts[0], [0.0, b.x]);
}
