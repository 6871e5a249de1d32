//! The bundled policy pushes cuboids to waypoints: in the noise-free model matching it and in
//! the execution world Γ (randomised friction and mass, noisy observations).

mod common;

use common::{ahead_of, bending, push_chain};
use corral_core::math::{Pose2, Vec2};
use corral_mdp::{bundled, model_world_params, FollowEnd};
use corral_sim::WorldParams;

/// A cuboid somewhere on the table turned by `phi` from the push direction `heading`.
fn start(seed: u64) -> (Pose2, f64) {
    let heading = -2.9 + 1.13 * seed as f64 % 5.8;
    let phi = [
        0.0,
        0.3,
        -0.6,
        std::f64::consts::FRAC_PI_2,
        1.2,
        -0.2,
        0.8,
        -1.4,
    ][seed as usize % 8];
    (
        Pose2::new(0.02 * seed as f64 % 0.1, -0.03, heading + phi),
        heading,
    )
}

fn ten_cm_ahead(p: &Pose2, heading: f64, turn: f64) -> Vec<Pose2> {
    vec![Pose2::from_parts(
        p.position() + Vec2::from_angle(heading) * 0.10,
        p.theta + turn,
    )]
}

fn curve(p: &Pose2, heading: f64, turn: f64) -> Vec<Pose2> {
    let mut pos = p.position();
    let mut h = heading;
    (1..=3)
        .map(|k| {
            h += turn / 3.0;
            pos += Vec2::from_angle(h) * 0.04;
            Pose2::from_parts(pos, p.theta + turn * k as f64 / 3.0)
        })
        .collect()
}

#[test]
fn one_cuboid_to_a_waypoint_ten_cm_ahead() {
    let policy = bundled().unwrap();
    let model = model_world_params(&policy, &WorldParams::default());
    let (mut in_model, mut in_gamma) = (0, 0);
    let n = 8;
    for seed in 0..n {
        let (p, heading) = start(seed);
        let turn = [0.0, 0.15, -0.2, 0.1][seed as usize % 4];
        let path = ten_cm_ahead(&p, heading, turn);
        let m = push_chain(&policy, &[p], heading, &path, model.clone(), seed);
        in_model += m.placed() as u32;
        let g = push_chain(&policy, &[p], heading, &path, WorldParams::default(), seed);
        in_gamma += g.placed() as u32;
        if g.placed() {
            assert!(g.outcome.actions >= 4, "10 cm takes several actions");
            assert!(g.outcome.push_travel_m > 0.05);
            assert_eq!(g.outcome.ee_path.len(), g.outcome.actions as usize);
        }
    }
    eprintln!("ten cm: model {in_model}/{n}, Γ {in_gamma}/{n}");
    // within 1 cm and 10° of the final pose (true state)
    assert!(in_model >= 7, "noise-free model: {in_model}/{n}");
    assert!(in_gamma >= 6, "Γ: {in_gamma}/{n}");
}

#[test]
fn one_cuboid_along_a_slightly_curved_path() {
    let policy = bundled().unwrap();
    let model = model_world_params(&policy, &WorldParams::default());
    let (mut in_model, mut in_gamma) = (0, 0);
    let n = 8;
    for seed in 0..n {
        let (p, heading) = start(seed + 3);
        let turn = [0.3, -0.3, 0.15, -0.45][seed as usize % 4];
        let path = curve(&p, heading, turn);
        in_model += push_chain(&policy, &[p], heading, &path, model.clone(), seed).placed() as u32;
        in_gamma +=
            push_chain(&policy, &[p], heading, &path, WorldParams::default(), seed).placed() as u32;
    }
    eprintln!("curve: model {in_model}/{n}, Γ {in_gamma}/{n}");
    assert!(in_model >= 6, "noise-free model: {in_model}/{n}");
    assert!(in_gamma >= 6, "Γ: {in_gamma}/{n}");
}

#[test]
fn a_chain_of_two_to_a_waypoint() {
    let policy = bundled().unwrap();
    assert_eq!(policy.max_chain(), 2);
    let mut ok = 0;
    let n = 8;
    for seed in 0..n {
        let heading = -2.5 + 0.7 * seed as f64;
        // objects of a chain share their orientation, flush with the fence or turned 90°
        let theta = heading
            + if seed % 2 == 0 {
                0.0
            } else {
                std::f64::consts::FRAC_PI_2
            }
            + 0.05 * (seed % 3) as f64;
        let rear = Pose2::new(-0.05, 0.02, theta);
        let front = ahead_of(&rear, heading);
        let path = ten_cm_ahead(&front, heading, 0.0);
        let t = push_chain(
            &policy,
            &[rear, front],
            heading,
            &path,
            WorldParams::default(),
            seed,
        );
        ok += t.placed() as u32;
    }
    eprintln!("chain of two: Γ {ok}/{n}");
    assert!(ok >= 5, "Γ: {ok}/{n}");
}

#[test]
fn a_lifted_pusher_is_reported() {
    let policy = bundled().unwrap();
    let p = Pose2::new(0.0, 0.0, 0.0);
    let task = common::cuboid_task(&[p]);
    let mut w = corral_sim::ExecutionWorld::new(&task, &task.initial, WorldParams::default(), 0);
    let out = corral_mdp::follow_path(
        &mut w,
        &policy,
        &[0],
        &ten_cm_ahead(&p, 0.0, 0.0),
        &Default::default(),
    );
    assert_eq!(out.end, FollowEnd::NotLowered);
    assert_eq!(out.actions, 0);
}

#[test]
fn an_object_beside_the_fence_is_lost() {
    // the "chain" is 20 cm to the side of the fence: off the grid at once
    let policy = bundled().unwrap();
    let p = Pose2::new(0.0, 0.0, 0.0);
    let task = common::cuboid_task(&[p]);
    let mut w = corral_sim::ExecutionWorld::new(&task, &task.initial, WorldParams::default(), 0);
    w.transit_to(Pose2::new(-0.06, 0.2, 0.0));
    w.lower().unwrap();
    let out = corral_mdp::follow_path(
        &mut w,
        &policy,
        &[0],
        &ten_cm_ahead(&p, 0.0, 0.0),
        &Default::default(),
    );
    assert_eq!(out.end, FollowEnd::Lost { waypoint: 0 });
}

#[test]
fn a_guard_stops_the_policy_before_a_forbidden_pose() {
    // the guard forbids the end-effector 3 cm past where it docks: the push of 10 cm stops
    // there, before the action that would cross the line, with nothing executed past it
    let policy = bundled().unwrap();
    let p = Pose2::new(0.0, 0.0, 0.0);
    let task = common::cuboid_task(&[p]);
    let mut w = corral_sim::ExecutionWorld::new(&task, &task.initial, WorldParams::default(), 0);
    let dock = policy.dock_pose(&p, 0.0);
    w.transit_to(dock);
    w.lower().unwrap();
    let wall = dock.x + 0.03;
    let out = corral_mdp::follow_path_guarded(
        &mut w,
        &policy,
        &[0],
        &ten_cm_ahead(&p, 0.0, 0.0),
        &Default::default(),
        &|ee: &Pose2| ee.x < wall,
    );
    assert_eq!(out.end, FollowEnd::Blocked { waypoint: 0 });
    assert!(out.actions >= 1, "it pushed up to the line first");
    assert!(out.ee_path.iter().all(|e| e.x < wall), "{:?}", out.ee_path);
    // unguarded, the same push gets there
    let mut w = corral_sim::ExecutionWorld::new(&task, &task.initial, WorldParams::default(), 0);
    w.transit_to(dock);
    w.lower().unwrap();
    let out = corral_mdp::follow_path(
        &mut w,
        &policy,
        &[0],
        &ten_cm_ahead(&p, 0.0, 0.0),
        &Default::default(),
    );
    assert_eq!(out.end, FollowEnd::Reached);
}

#[test]
fn an_arm_stop_ends_the_follow_at_once() {
    // a Panda 0.8 m behind the cuboid: the dock is in reach, 10 cm further is not, so a
    // monitor stops the push on the way and following ends there (the pusher is lifted)
    let policy = bundled().unwrap();
    let p = Pose2::new(0.0, 0.0, 0.0);
    let task = common::cuboid_task(&[p]);
    let mut w = corral_sim::ExecutionWorld::new(&task, &task.initial, WorldParams::default(), 0);
    let arm = corral_arm::ArmTracker::new(corral_arm::ArmParams {
        base: corral_arm::BasePose {
            x: -0.8,
            y: 0.0,
            z: 0.0,
            yaw: 0.0,
        },
        ..corral_arm::ArmParams::default()
    });
    w.set_actuator(Box::new(corral_sim::ArmActuator::new(arm, true)));
    let dock = policy.dock_pose(&p, 0.0);
    w.transit_to(dock);
    w.lower().expect("the dock is in reach");
    let far = vec![Pose2::new(0.2, 0.0, 0.0)];
    let out = corral_mdp::follow_path(&mut w, &policy, &[0], &far, &Default::default());
    assert!(w.arm_stop().is_some(), "{:?}", out.end);
    assert_eq!(out.end, FollowEnd::Stopped { waypoint: 0 });
    assert!(w.is_lifted());
}

/// Chains of two lined up along `heading`, their objects turned by `rot` from it, pushed in
/// the noise-free model along `bending` paths; how many end `Reached`.
fn chains_reached(rot: f64, len: f64, curvature: f64, seeds: u64) -> u64 {
    let policy = bundled().unwrap();
    let model = model_world_params(&policy, &WorldParams::default());
    (0..seeds)
        .filter(|&seed| {
            let heading = -2.5 + 0.43 * seed as f64;
            let rear = Pose2::new(-0.05, 0.02, heading + rot + 0.03 * (seed % 3) as f64);
            let front = ahead_of(&rear, heading);
            let path = bending(&front, heading, len, curvature);
            let t = push_chain(&policy, &[rear, front], heading, &path, model.clone(), seed);
            t.outcome.end == FollowEnd::Reached
        })
        .count() as u64
}

#[test]
fn a_chain_pushed_straight_to_a_pose_ahead_does_not_overshoot_it() {
    // regression: a 2 cm step toward a final pose 1 cm ahead carried the chain's front past
    // it; the policy then turned back and forth and wrecked the chain (7 cm off in the end).
    // Seeds 2, 5, 8 and 11 failed that way on this 30 cm push.
    let n = chains_reached(0.0, 0.3, 0.0, 12);
    assert_eq!(n, 12, "{n}/12 chains reached the final pose");
}

#[test]
fn a_long_chain_push_keeps_the_rear_object_on_the_fence() {
    // regression: on a 1 m push the policy, aiming each horizon at its own waypoint, let
    // the rear object creep along the fence until it slipped off the grid (`Lost` near the
    // end, 4 of 12 with the long faces against the fence on a gentle curve); the fence now
    // recentres under it
    let n = chains_reached(std::f64::consts::FRAC_PI_2, 1.0, 0.2, 12);
    assert!(n >= 11, "{n}/12 chains reached the final pose");
    // and along a gentle curve (0.5 /m) the chain turns with
    let n = chains_reached(0.0, 0.4, 0.5, 12);
    assert!(
        n >= 11,
        "{n}/12 chains reached the final pose along the curve"
    );
}

#[test]
fn a_watch_that_sees_a_placed_neighbour_moved_stops_the_follow_before_it_is_shoved_on() {
    // a cuboid pushed 25 cm along +x into a second one standing 15 cm ahead on its way
    let policy = bundled().unwrap();
    let p = Pose2::new(-0.1, 0.0, 0.0);
    let placed = Pose2::new(0.07, 0.0, 0.0);
    let task = common::cuboid_task(&[p, placed]);
    let path = vec![Pose2::new(0.15, 0.0, 0.0)];
    let dock = policy.dock_pose(&p, 0.0);
    let world = || {
        let mut w =
            corral_sim::ExecutionWorld::new(&task, &task.initial, WorldParams::default(), 3);
        w.transit_to(dock);
        w.lower().unwrap();
        w
    };
    let shift =
        |w: &corral_sim::ExecutionWorld| w.true_state().poses[1].position().dist(placed.position());
    // unwatched, the chain shoves the second cuboid far along
    let mut w = world();
    let free = corral_mdp::follow_path(&mut w, &policy, &[0], &path, &Default::default());
    let shoved = shift(&w);
    assert!(shoved > 0.05, "shoved {shoved} m ({:?})", free.end);
    let watched_follow = |watch: &dyn Fn(&corral_core::State) -> Option<usize>| {
        let mut w = world();
        let out = corral_mdp::follow_path_watched(
            &mut w,
            &policy,
            &[0],
            &path,
            &Default::default(),
            &|_| true,
            watch,
        );
        (out, shift(&w))
    };
    // a watch that names nothing leaves the follow as it was, action for action
    let (same, _) = watched_follow(&|_| None);
    assert_eq!(same, free);
    // watched, it stops once the second cuboid is seen 8 mm from where it stood
    let (watched, stopped) =
        watched_follow(&|s| (s.poses[1].position().dist(placed.position()) > 0.008).then_some(1));
    assert!(
        matches!(watched.end, FollowEnd::Disturbed { object: 1, .. }),
        "{:?}",
        watched.end
    );
    assert!(
        stopped > 0.005 && stopped < 0.025,
        "stopped with the cuboid {stopped} m off (unwatched {shoved} m)"
    );
    assert!(watched.actions < free.actions);
}
