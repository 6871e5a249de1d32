//! The contact reflex of Γ (regression for the inside-box runs of issue 6 that ended
//! "stuck"): the kinematic pusher used to drive an object squeezed against a bin's 1 cm wall
//! into and through it (1–2 cm deep), after which no plan could start from the observed
//! arrangement. Now the pusher stops and backs off once an object is pressed more than
//! `jam_depth` into an obstacle; with `squeeze_depth` set, also once two objects are
//! pressed more than that into each other (inside-box-3: the fence drove the object it
//! pushed 12–18 mm into a neighbour that the wall held), and such squeezes are counted
//! either way. With `force_limit` set, the reflex also stops a motion once the pusher pushes
//! harder than that, as a force-limited arm would; every run records its strongest push.

use corral_core::math::Pose2;
use corral_core::task::{Task, TaskSpec};
use corral_sim::{ExecutionWorld, WorldParams, SQUEEZE_DEPTH};

/// A 9.5 × 6.5 cm cuboid 1 cm in front of a 1 cm wall (its inner face at y = −0.165, as the
/// inside-box bin's), turned 90° so that its long side points at the wall.
fn wall_task() -> Task {
    TaskSpec::from_toml(&wall_task_toml(), "test/wall")
        .unwrap()
        .validate(Some(0))
        .unwrap()
}

/// The TOML table of one 9.5 × 6.5 cm cuboid, `pose` as `[x, y, θ]`.
fn cuboid_toml(id: usize, pose: &str) -> String {
    format!(
        "[[objects]]\nid = {id}\nclass = \"cuboid\"\npose = {pose}\nmass = 0.2\nfriction = 0.5\n\
         [objects.shape]\ntype = \"box\"\nsize = [0.095, 0.065]\n"
    )
}

/// The TOML of [`wall_task`].
fn wall_task_toml() -> String {
    r#"
name = "test/wall"
budget_s = 10.0
[workspace]
size = [0.59, 0.43]
[[classes]]
name = "cuboid"
[[obstacles]]
polygon = [[-0.255, -0.175], [0.255, -0.175], [0.255, -0.165], [-0.255, -0.165]]
OBJECTS[goal.slots]
poses = [[0.0, 0.1, 0.0]]
assign = "nearest"
[pusher]
type = "fence"
width = 0.12
thickness = 0.01
"#
    .replace("OBJECTS", &cuboid_toml(0, "[0.0, -0.1075, 1.5707963]"))
}

/// How deep the object lies inside the wall (m; negative: clear of it).
fn depth_into_wall(w: &ExecutionWorld) -> f64 {
    let p = w.true_state().poses[0];
    let (c, s) = (p.theta.cos().abs(), p.theta.sin().abs());
    let half_y = 0.0475 * s + 0.0325 * c;
    -0.165 - (p.y - half_y)
}

/// Pushes the object toward the wall from behind it (the fence 2 mm above its top face),
/// `distance` metres, under `params`.
fn push_into_wall(params: WorldParams, distance: f64) -> ExecutionWorld {
    let task = wall_task();
    let mut w = ExecutionWorld::new(&task, &task.initial, params, 3);
    let behind = Pose2::new(
        0.0,
        -0.1075 + 0.0475 + 0.005 + 0.002,
        -std::f64::consts::FRAC_PI_2,
    );
    w.transit_to(behind);
    w.lower().expect("the fence is lowered behind the object");
    w.push(-std::f64::consts::FRAC_PI_2, distance);
    w
}

/// A world whose object starts 4 mm deep in the wall, deeper than `jam_depth`.
fn sunk_world() -> ExecutionWorld {
    let task = wall_task();
    let mut start = task.initial.clone();
    start.poses[0] = Pose2::new(0.0, -0.165 + 0.0475 - 0.004, std::f64::consts::FRAC_PI_2);
    ExecutionWorld::new(&task, &start, WorldParams::default(), 3)
}

/// Lowers the fence 2 mm above the object's top face, to press it toward the wall.
fn lower_behind(w: &mut ExecutionWorld) {
    let y = w.true_state().poses[0].y;
    let behind = Pose2::new(
        0.0,
        y + 0.0475 + 0.005 + 0.002,
        -std::f64::consts::FRAC_PI_2,
    );
    w.transit_to(behind);
    w.lower().expect("the fence is lowered behind the object");
}

#[test]
fn a_push_into_a_wall_stops_at_the_wall_instead_of_driving_the_object_through_it() {
    // 6 cm of push for 1.2 cm of gap: without the reflex the object ends 10 mm deep in
    // the 10 mm wall
    let w = push_into_wall(WorldParams::default(), 0.06);
    let depth = depth_into_wall(&w);
    assert!(
        depth <= WorldParams::default().jam_depth + 0.001,
        "the object is {:.1} mm inside the wall",
        depth * 1e3
    );
    assert_eq!(w.totals().jams, 1, "the push ends with the contact reflex");
    assert_eq!(w.arm_stop(), None);
    assert!(!w.is_lifted(), "the pusher backs off and stays down");
    // it reached the wall (the push was not stopped early) and backed off
    assert!(
        depth > -0.002,
        "the object stopped {:.1} mm short",
        -depth * 1e3
    );
    assert!(w.totals().push_travel_m > 0.01 && w.totals().push_travel_m < 0.05);
}

#[test]
fn without_the_reflex_the_same_push_drives_the_object_into_the_wall() {
    // the check above can fail: with the limit out of reach, the kinematic fence wins
    let params = WorldParams {
        jam_depth: 1.0,
        ..WorldParams::default()
    };
    let w = push_into_wall(params, 0.06);
    let depth = depth_into_wall(&w);
    assert!(
        depth > 0.008,
        "the object is only {:.1} mm inside the wall",
        depth * 1e3
    );
    assert_eq!(w.arm_stop(), None);
    assert_eq!(w.totals().jams, 0);
}

#[test]
fn the_next_push_after_a_jam_starts_from_where_the_pusher_backed_off() {
    let mut w = push_into_wall(WorldParams::default(), 0.06);
    // pressing on is stopped again, and again: the object does not go in step by step
    for k in 0..5 {
        w.push(-std::f64::consts::FRAC_PI_2, 0.02);
        assert_eq!(w.totals().jams, 2 + k);
        assert!(depth_into_wall(&w) <= WorldParams::default().jam_depth + 0.001);
    }
    w.push(std::f64::consts::FRAC_PI_2, 0.03);
    let backed = w.pusher_pose();
    // a push away from the wall is not stopped
    w.push(std::f64::consts::FRAC_PI_2, 0.02);
    assert_eq!(w.totals().jams, 6);
    assert!(w.pusher_pose().y > backed.y + 0.01);
}

#[test]
fn an_object_already_in_a_wall_does_not_stop_every_motion() {
    // regression (`corral-plan` test `a_replan_from_a_fence_sunk_into_an_object_pressed_
    // against_a_wall_is_feasible`): a start with an object 4 mm in the wall, deeper than
    // `jam_depth`, made the reflex stop every motion, wherever the pusher was
    let mut w = sunk_world();
    assert!(depth_into_wall(&w) > WorldParams::default().jam_depth);
    // a push in the open, 15 cm from the object
    w.transit_to(Pose2::new(0.0, 0.1, 0.0));
    w.lower().unwrap();
    w.push(0.0, 0.05);
    assert_eq!(w.totals().jams, 0);
    assert!(w.totals().push_travel_m > 0.049);
    // pressing the object further in is still stopped
    lower_behind(&mut w);
    let before = depth_into_wall(&w);
    w.push(-std::f64::consts::FRAC_PI_2, 0.03);
    assert_eq!(w.totals().jams, 1);
    assert!(depth_into_wall(&w) <= before.max(0.003) + 0.002);
}

#[test]
fn presses_after_a_jam_do_not_take_an_object_deeper_into_the_wall_motion_by_motion() {
    // regression (`corral run --task nrs/inside-box-4 --planner nrs --seed 8334114369066232`
    // ended "stuck" with an object 16.6 mm deep in the bin's 10 mm wall after 18 jams): an
    // object deeper than `jam_depth` when a motion begins may go `JAM_DEEPER` further, and a
    // jam used to leave it where it stopped, so each of the policy's many short motions took
    // it 1 mm further in. After the retreat it is now set back out of the wall.
    let mut w = sunk_world();
    lower_behind(&mut w);
    for _ in 0..12 {
        w.push(-std::f64::consts::FRAC_PI_2, 0.01);
    }
    assert!(w.totals().jams >= 2, "{} jams", w.totals().jams);
    let depth = depth_into_wall(&w);
    assert!(
        depth <= WorldParams::default().jam_depth + corral_sim::JAM_DEEPER,
        "the object is {:.1} mm inside the wall after {} jams",
        depth * 1e3,
        w.totals().jams
    );
}

/// Two of the cuboids lying flat toward the wall: the front one 1 mm from it, the rear one
/// 1 cm behind it, 3.9 cm to the side and turned 0.107 rad (as inside-box-3's objects 2 and
/// 1 were).
fn row_task() -> Task {
    let toml = wall_task_toml()
        .replace(
            "pose = [0.0, -0.1075, 1.5707963]",
            "pose = [0.0, -0.1315, 0.0]",
        )
        .replace(
            "[goal.slots]",
            &(cuboid_toml(1, "[0.039, -0.053, 0.107]") + "[goal.slots]"),
        )
        .replace(
            "poses = [[0.0, 0.1, 0.0]]",
            "poses = [[0.0, 0.1, 0.0], [0.15, 0.1, 0.0]]",
        );
    TaskSpec::from_toml(&toml, "test/row")
        .unwrap()
        .validate(Some(0))
        .unwrap()
}

/// How deep the two objects of [`row_task`] lie in each other (m).
fn depth_between(task: &Task, w: &ExecutionWorld) -> f64 {
    let s = w.true_state();
    let a = task.objects[0].shape.world_parts(&s.poses[0]);
    let b = task.objects[1].shape.world_parts(&s.poses[1]);
    a.iter()
        .flat_map(|p| b.iter().map(move |q| p.penetration(q)))
        .fold(0.0, f64::max)
}

/// Pushes the rear object of [`row_task`] toward the wall (the fence 4 mm above its top
/// face), 6 cm, under `params`.
fn squeeze_row(task: &Task, params: WorldParams) -> ExecutionWorld {
    let mut w = ExecutionWorld::new(task, &task.initial, params, 3);
    let rear = w.true_state().poses[1];
    w.transit_to(Pose2::new(
        rear.x,
        rear.y + 0.0374 + 0.005 + 0.004,
        -std::f64::consts::FRAC_PI_2,
    ));
    w.lower()
        .expect("the fence is lowered behind the rear object");
    w.push(-std::f64::consts::FRAC_PI_2, 0.06);
    w
}

/// [`WorldParams`] with the squeeze limit on, at [`SQUEEZE_DEPTH`].
fn squeeze_limited() -> WorldParams {
    WorldParams {
        squeeze_depth: Some(SQUEEZE_DEPTH),
        ..WorldParams::default()
    }
}

#[test]
fn a_push_that_squeezes_an_object_against_another_is_counted() {
    // `corral run --task nrs/inside-box-3 --planner nrs --seed 2522542878097804` ended
    // "stuck" at 1 of 3, two objects resting up to 18 mm inside each other: the walls'
    // reflex stops this push only once the object in front is 3 mm in the wall, the pushed
    // one by then 12 mm inside it. By default that stays so, and the motion is counted.
    let task = row_task();
    let w = squeeze_row(&task, WorldParams::default());
    assert!(depth_between(&task, &w) > 0.01);
    assert_eq!(w.totals().squeezes, 1);
    // a planning model turns the count off, and then runs as before
    let quiet = WorldParams {
        count_squeezes: false,
        ..WorldParams::default()
    };
    let q = squeeze_row(&task, quiet);
    assert_eq!(q.totals().squeezes, 0);
    assert_eq!(q.true_state(), w.true_state());
    // a push across the open table squeezes nothing
    let mut w = ExecutionWorld::new(&task, &task.initial, WorldParams::default(), 3);
    w.transit_to(Pose2::new(0.0, 0.1, 0.0));
    w.lower().unwrap();
    w.push(0.0, 0.05);
    assert_eq!(w.totals().squeezes, 0);
}

#[test]
fn with_the_squeeze_limit_a_push_stops_instead_of_driving_one_object_into_the_other() {
    let task = row_task();
    let w = squeeze_row(&task, squeeze_limited());
    let depth = depth_between(&task, &w);
    assert!(
        depth <= SQUEEZE_DEPTH + 0.001,
        "the objects are {:.1} mm inside each other",
        depth * 1e3
    );
    assert_eq!(w.totals().jams, 1, "the push ends with the contact reflex");
    assert!(!w.is_lifted(), "the pusher backs off and stays down");
}

#[test]
fn without_the_reflex_the_same_squeeze_drives_one_object_into_the_other() {
    // the checks above can fail: with the walls' limit out of reach too the fence drives
    // the pushed object 19 mm into the one in front
    let params = WorldParams {
        jam_depth: 1.0,
        ..WorldParams::default()
    };
    let task = row_task();
    let w = squeeze_row(&task, params);
    let depth = depth_between(&task, &w);
    assert!(
        depth > 0.015,
        "the objects are only {:.1} mm inside each other",
        depth * 1e3
    );
    assert_eq!(w.totals().jams, 0);
}

#[test]
fn presses_after_a_squeeze_do_not_take_an_object_deeper_into_another_motion_by_motion() {
    // as for the walls: a pair deeper than `squeeze_depth` when a motion begins may go
    // `JAM_DEEPER` further, but the two separate again after each retreat
    let task = row_task();
    let mut w = squeeze_row(&task, squeeze_limited());
    for _ in 0..12 {
        w.push(-std::f64::consts::FRAC_PI_2, 0.01);
    }
    assert!(w.totals().jams >= 2, "{} jams", w.totals().jams);
    let depth = depth_between(&task, &w);
    assert!(
        depth <= SQUEEZE_DEPTH + corral_sim::JAM_DEEPER,
        "the objects are {:.1} mm inside each other after {} jams",
        depth * 1e3,
        w.totals().jams
    );
}

/// [`WorldParams`] with the pusher's force limit at 20 N (about the collision thresholds of
/// libfranka's examples for the Panda).
fn force_limited() -> WorldParams {
    WorldParams {
        force_limit: Some(20.0),
        ..WorldParams::default()
    }
}

#[test]
fn a_push_in_the_open_takes_about_a_newton_and_a_press_into_a_wall_a_hundred() {
    // the object slid 5 cm along the wall, 1 cm clear of it: table friction only
    let task = wall_task();
    let mut w = ExecutionWorld::new(&task, &task.initial, WorldParams::default(), 3);
    w.transit_to(Pose2::new(-0.0325 - 0.005 - 0.002, -0.0775, 0.0));
    w.lower().expect("the fence is lowered beside the object");
    w.push(0.0, 0.05);
    assert!(
        w.true_state().poses[0].x > 0.04,
        "the object was pushed along"
    );
    let open = w.totals().peak_force_n;
    assert!(open > 0.1 && open < 2.0, "{open:.2} N in the open");
    // pressed into the wall until the depth reflex stops it at 3 mm
    let wall = push_into_wall(WorldParams::default(), 0.06)
        .totals()
        .peak_force_n;
    assert!(wall > 50.0, "{wall:.1} N against the wall");
}

#[test]
fn with_a_force_limit_a_push_into_a_wall_stops_where_the_object_meets_it() {
    let unlimited = push_into_wall(WorldParams::default(), 0.06);
    let w = push_into_wall(force_limited(), 0.06);
    assert_eq!(w.totals().jams, 1, "the push ends with the contact reflex");
    assert!(!w.is_lifted(), "the pusher backs off and stays down");
    // it stopped at the step the force first passed the limit, not 3 mm into the wall
    let peak = w.totals().peak_force_n;
    assert!(peak > 20.0 && peak < 30.0, "{peak:.1} N");
    assert!(unlimited.totals().peak_force_n > 2.0 * peak);
    assert!(depth_into_wall(&w) < 0.001);
    assert!(depth_into_wall(&w) > -0.002, "it reached the wall");
    assert!(w.totals().push_travel_m < unlimited.totals().push_travel_m);
}

#[test]
fn with_a_force_limit_a_push_stops_before_it_squeezes_one_object_into_another() {
    // the scene of `a_push_that_squeezes_an_object_against_another_is_counted`: without a
    // limit the pushed object ends 12 mm inside the one that the wall holds, at about 60 N
    let task = row_task();
    let unlimited = squeeze_row(&task, WorldParams::default());
    assert!(depth_between(&task, &unlimited) > 0.01);
    assert!(unlimited.totals().peak_force_n > 40.0);
    let w = squeeze_row(&task, force_limited());
    let depth = depth_between(&task, &w);
    assert!(depth < 0.003, "{:.1} mm inside each other", depth * 1e3);
    assert_eq!(w.totals().squeezes, 0);
    assert_eq!(w.totals().jams, 1);
}
