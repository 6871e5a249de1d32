//! Cost of one control step of `ArmTracker::track` (Eq. 8 + integration + the three
//! monitors) and of the pieces: `cargo bench -p corral-arm`. Prints µs per step.
use corral_arm::{
    default_base_for, ArmModel, ArmParams, ArmTracker, ControlParams, Joints, MonitorParams,
    PANDA_READY,
};
use corral_core::math::Pose2;
use nalgebra::Vector6;
use std::hint::black_box;
use std::time::Instant;

fn per_call(label: &str, n: u64, mut f: impl FnMut(u64)) {
    // warm up, then time
    for i in 0..n / 10 {
        f(i);
    }
    let t0 = Instant::now();
    for i in 0..n {
        f(i);
    }
    let us = t0.elapsed().as_secs_f64() * 1e6 / n as f64;
    println!("{label:<42} {us:8.3} µs");
}

fn main() {
    let params = ArmParams {
        base: default_base_for(0.45, 0.42),
        ..ArmParams::default()
    };
    let model = ArmModel::panda_with_tool(params.base, params.tool);
    let q = Joints::from(PANDA_READY);
    let twist = Vector6::new(0.1, 0.0, 0.0, 0.0, 0.0, 0.0);
    let cp = ControlParams::default();
    let mp = MonitorParams::default();
    per_call("fk", 200_000, |_| {
        black_box(model.fk(black_box(&q)));
    });
    per_call("jacobian", 200_000, |_| {
        black_box(model.jacobian(black_box(&q)));
    });
    per_call("manipulability_gradient", 200_000, |_| {
        black_box(model.manipulability_gradient(black_box(&q)));
    });
    per_call("self_collision_distance", 200_000, |_| {
        black_box(model.self_collision_distance(black_box(&q)));
    });
    per_call("joint_velocity (Eq. 8)", 200_000, |_| {
        black_box(model.joint_velocity(black_box(&q), &twist, &cp));
    });
    per_call("check (all monitors)", 200_000, |_| {
        black_box(model.check(black_box(&q), &mp));
    });

    // the tracker: back and forth along a 20 cm line at 0.1 m/s, one call per 10 ms
    let mut arm = ArmTracker::new(params);
    let start = Pose2::new(-0.1, 0.0, 0.0);
    if arm.move_to(&start, params.push_height).is_err() {
        eprintln!("start unreachable");
        return;
    }
    arm.begin_push();
    let calls: u64 = 20_000;
    let t0 = Instant::now();
    let steps0 = arm.stats().control_steps;
    for i in 0..calls {
        let s = (i % 400) as f64;
        let x = if s < 200.0 {
            -0.1 + 0.001 * s
        } else {
            0.1 - 0.001 * (s - 200.0)
        };
        if let Err(e) = arm.track(&Pose2::new(x, 0.0, 0.0), 0.01) {
            eprintln!("event {e}");
            return;
        }
    }
    let steps = arm.stats().control_steps - steps0;
    let us = t0.elapsed().as_secs_f64() * 1e6 / steps as f64;
    println!(
        "{:<42} {us:8.3} µs  ({steps} steps, control_time_s {:.3})",
        "track: one control step",
        arm.stats().control_time_s
    );
}
