//! Γ with a Panda arm moving the pusher (issue 8): a push the arm cannot start is refused
//! cleanly, a push that leaves the arm's reach is stopped by a monitor and the arm goes back
//! to where the push began, and a reachable push is executed as the floating pusher does.

use corral_arm::{ArmParams, ArmTracker, BasePose, MonitorEvent};
use corral_core::math::Pose2;
use corral_core::task::Task;
use corral_sim::{ArmActuator, ExecutionWorld, LowerError, WorldParams};

/// test/sort-4 (a 0.4 m table, 4 cm cubes) with the arm's base `base_x` behind the table.
fn world_with_arm(base_x: f64) -> (Task, ExecutionWorld) {
    let task = Task::load("test/sort-4", Some(0)).unwrap();
    let mut w = ExecutionWorld::new(&task, &task.initial, WorldParams::default(), 0);
    let arm = ArmTracker::new(ArmParams {
        base: BasePose {
            x: base_x,
            y: 0.0,
            z: 0.0,
            yaw: 0.0,
        },
        ..ArmParams::default()
    });
    w.set_actuator(Box::new(ArmActuator::new(arm, true)));
    (task, w)
}

/// A pose on the table at the given x, clear of every object of the instance.
fn free_pose(task: &Task, x: f64) -> Pose2 {
    (0..40)
        .map(|k| Pose2::new(x, -0.19 + 0.01 * k as f64, 0.0))
        .find(|p| {
            task.initial
                .poses
                .iter()
                .all(|o| o.position().dist(p.position()) > 0.06)
        })
        .unwrap()
}

#[test]
fn a_push_out_of_reach_is_refused_and_nothing_moves() {
    // the base 1.2 m behind the table's middle: no pose on the 0.4 m table is in reach
    let (task, mut w) = world_with_arm(-1.2);
    let start = free_pose(&task, 0.0);
    let before = w.true_state();
    let parked = w.pusher_pose();
    assert_eq!(w.transit_to(start), 0.0);
    assert_eq!(w.arm_stop(), Some(MonitorEvent::Unreachable));
    assert_eq!(w.pusher_pose(), parked, "the pusher stays where it was");
    assert!(matches!(
        w.lower(),
        Err(LowerError::Arm(MonitorEvent::Unreachable))
    ));
    assert!(w.is_lifted());
    assert_eq!(w.push(0.0, 0.05), 0.0, "a lifted pusher does not push");
    assert_eq!(w.true_state(), before);
    let stats = w.arm_stats().unwrap();
    assert!(stats.events.unreachable >= 1);
    assert!(stats.joint_path_rad.is_finite());
}

#[test]
fn a_push_that_leaves_the_reach_is_stopped_and_the_arm_returns_to_its_start() {
    // reach ends about 0.78 m from the base axis: with the base at x = -0.95, near
    // x = -0.17 on the table
    let (task, mut w) = world_with_arm(-0.95);
    let start = free_pose(&task, -0.19);
    w.transit_to(start);
    assert_eq!(w.arm_stop(), None);
    w.lower().expect("the start is in reach");
    let travelled = w.push(0.0, 0.15);
    let stop = w.arm_stop().expect("a monitor stops the push");
    assert!(
        matches!(
            stop,
            MonitorEvent::Singularity { .. } | MonitorEvent::Unreachable
        ),
        "{stop:?}"
    );
    assert!(travelled > 0.0 && travelled < 0.15, "{travelled}");
    assert!(w.is_lifted(), "the pusher is taken up on a stop");
    assert!(
        w.pusher_pose().position().dist(start.position()) < 2e-3,
        "back at the push's start: {:?} vs {start:?}",
        w.pusher_pose()
    );
    // refused until the next transit
    assert!(matches!(w.lower(), Err(LowerError::Arm(_))));
    w.transit_to(free_pose(&task, -0.19));
    assert_eq!(w.arm_stop(), None);
    assert!(w.lower().is_ok());
}

#[test]
fn a_reachable_push_follows_the_command_like_the_floating_pusher() {
    let task = Task::load("test/sort-4", Some(0)).unwrap();
    let start = free_pose(&task, -0.1);
    let run = |arm: bool| {
        let mut w = ExecutionWorld::new(&task, &task.initial, WorldParams::default(), 0);
        if arm {
            let params = ArmParams {
                base: corral_arm::default_base_for(0.4, 0.4),
                ..ArmParams::default()
            };
            w.set_actuator(Box::new(ArmActuator::new(ArmTracker::new(params), true)));
        }
        w.transit_to(start);
        w.lower().unwrap();
        let d = w.push(0.0, 0.1);
        (d, w.pusher_pose(), w.arm_stop())
    };
    let (d_free, end_free, _) = run(false);
    let (d_arm, end_arm, stop) = run(true);
    assert_eq!(stop, None);
    assert!((d_free - d_arm).abs() < 1e-9);
    assert!(
        end_free.position().dist(end_arm.position()) < 1e-3,
        "{end_free:?} {end_arm:?}"
    );
}
