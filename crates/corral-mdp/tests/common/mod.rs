//! Scenarios shared by the integration tests: cuboids on an empty table, the fence docked
//! behind the rear one.
#![allow(dead_code)]

use corral_core::math::{symmetric_angle_diff, Pose2, Vec2};
use corral_core::scene::Shape;
use corral_core::task::{Task, TaskSpec};
use corral_mdp::{follow_path, FollowOutcome, FollowParams, Policy};
use corral_sim::{ExecutionWorld, WorldParams};

/// A task with 9.5 × 6.5 cm cuboids (0.2 kg, friction 0.5) at `poses` and the 12 cm fence.
pub fn cuboid_task(poses: &[Pose2]) -> Task {
    let mut t = String::from(
        "name = \"mdp-test\"\npusher = { type = \"fence\", width = 0.12, thickness = 0.01 }\n\
         [workspace]\nsize = [1.0, 1.0]\n[[classes]]\nname = \"o\"\n",
    );
    for (k, p) in poses.iter().enumerate() {
        t.push_str(&format!(
            "[[objects]]\nid = {k}\nclass = \"o\"\nshape = {{ type = \"box\", size = [0.095, 0.065] }}\n\
             pose = [{}, {}, {}]\nmass = 0.2\nfriction = 0.5\n",
            p.x, p.y, p.theta
        ));
    }
    t.push_str(
        "[[goal.regions]]\nclass = \"o\"\ncircles = [{ center = [0.0, 0.0], radius = 0.45 }]\n",
    );
    TaskSpec::from_toml(&t, "mdp-test")
        .unwrap()
        .validate(None)
        .unwrap()
}

/// Where an object at `rear` must be for a second one to sit just in front of it along
/// world direction `heading` (touching, 2 mm apart).
pub fn ahead_of(rear: &Pose2, heading: f64) -> Pose2 {
    let s = Shape::cuboid(0.095, 0.065);
    let dir = Vec2::from_angle(heading);
    let (mut a, mut b) = (0.0, 0.3);
    for _ in 0..50 {
        let mid = 0.5 * (a + b);
        let p = Pose2::from_parts(rear.position() + dir * mid, rear.theta);
        if s.overlaps(rear, &s, &p, 0.0) {
            a = mid;
        } else {
            b = mid;
        }
    }
    Pose2::from_parts(rear.position() + dir * (b + 0.002), rear.theta)
}

/// Result of one push: the follow outcome and the front object's true errors at the end.
pub struct Trial {
    pub outcome: FollowOutcome,
    pub position_error_m: f64,
    pub angle_error_rad: f64,
}

impl Trial {
    /// Within 1 cm and 10° of the final pose (true state).
    pub fn placed(&self) -> bool {
        self.position_error_m <= 0.01 && self.angle_error_rad <= 10f64.to_radians()
    }
}

/// Docks behind `chain_poses[0]` toward `heading`, follows `path` with the policy in a world
/// with `params` (seeded by `seed`), and measures the front object's true final error.
pub fn push_chain(
    policy: &Policy,
    chain_poses: &[Pose2],
    heading: f64,
    path: &[Pose2],
    params: WorldParams,
    seed: u64,
) -> Trial {
    push_chain_with(
        policy,
        chain_poses,
        heading,
        path,
        params,
        seed,
        &FollowParams::default(),
    )
}

/// [`push_chain`] with the given follow parameters.
pub fn push_chain_with(
    policy: &Policy,
    chain_poses: &[Pose2],
    heading: f64,
    path: &[Pose2],
    params: WorldParams,
    seed: u64,
    follow: &FollowParams,
) -> Trial {
    let task = cuboid_task(chain_poses);
    let mut w = ExecutionWorld::new(&task, &task.initial, params, seed);
    w.transit_to(policy.dock_pose(&chain_poses[0], heading));
    w.lower().expect("the docking pose is free");
    let chain: Vec<usize> = (0..chain_poses.len()).collect();
    let outcome = follow_path(&mut w, policy, &chain, path, follow);
    let front = w.true_state().poses[chain_poses.len() - 1];
    let goal = path.last().unwrap();
    Trial {
        outcome,
        position_error_m: front.position().dist(goal.position()),
        angle_error_rad: symmetric_angle_diff(front.theta, goal.theta, 2).abs(),
    }
}

/// A path of 2.5 cm horizons from `p` along `heading`, `len` long, bending at `curvature`
/// (1/m) with the object's heading turning with it.
pub fn bending(p: &Pose2, heading: f64, len: f64, curvature: f64) -> Vec<Pose2> {
    let n = (len / 0.025).ceil() as usize;
    let (mut pos, mut h) = (p.position(), heading);
    (0..n)
        .map(|_| {
            h += curvature * 0.025;
            pos += Vec2::from_angle(h) * 0.025;
            Pose2::from_parts(pos, p.theta + (h - heading))
        })
        .collect()
}
