//! Where a Π rollout's time goes in the 24-cube scene: world construction versus stepping.
//! Run: `cargo run --release -p corral-sim --example rollout_cost`.
use corral_core::math::Pose2;
use corral_core::task::Task;
use corral_sim::{ObjectCentricModel, PhysicsParams, RapierObjectModel, Recording};
use std::time::Instant;
fn main() {
    let task = Task::load("ocp/sort-goals-24", Some(0)).unwrap();
    let m = RapierObjectModel::new(&task, PhysicsParams::default());
    let n = 3000;
    // a 1 mm motion: one step, so the time is almost all construction (recording disables the
    // contact-free shortcut)
    let t = Instant::now();
    for k in 0..n {
        let i = k % task.len();
        let p = task.initial.poses[i];
        let mut rec = Recording {
            every: 1_000_000,
            frames: Vec::new(),
        };
        let _ = m.simulate(
            &task.initial,
            i,
            &[Pose2::new(p.x + 0.001, p.y, p.theta)],
            Some(&mut rec),
        );
    }
    let build = t.elapsed().as_secs_f64() / n as f64;
    let t = Instant::now();
    let mut steps = 0u64;
    for k in 0..n {
        let i = k % task.len();
        let p = task.initial.position(i);
        let end = p + (-p).normalized() * 0.10;
        let mut rec = Recording {
            every: 1_000_000,
            frames: Vec::new(),
        };
        steps += m
            .simulate(
                &task.initial,
                i,
                &[Pose2::from_parts(end, task.initial.poses[i].theta)],
                Some(&mut rec),
            )
            .steps as u64;
    }
    let full = t.elapsed().as_secs_f64() / n as f64;
    println!(
        "build + 1 step: {:.1} µs; 10 cm rollout: {:.1} µs with {:.1} steps; ≈ {:.1} µs per step",
        build * 1e6,
        full * 1e6,
        steps as f64 / n as f64,
        (full - build) / (steps as f64 / n as f64 - 1.0) * 1e6
    );
}
