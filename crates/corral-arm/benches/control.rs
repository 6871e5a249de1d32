//! Cost of one control step of `ArmTracker::track` (Eq. 8 + integration + the three
//! monitors) and of the pieces: `cargo bench -p corral-arm`. Prints µs per step.
//!
//! Two tracker cases: a 20 cm line back and forth at 0.1 m/s with one call per 10 ms, and a
//! realistic table session (`track: table pushes`): 12 pushes of 10–20 cm in several
//! directions across a 0.4 m table at 0.05 m/s with one `track` call per physics step of
//! 1/60 s (17 control steps each), base from `default_base_for(0.56, 0.56)`, round pusher
//! (the yaw is held); only the `track` calls are timed.
use corral_arm::{
    default_base_for, ArmModel, ArmParams, ArmTracker, ControlParams, Joints, MonitorParams,
    PANDA_READY,
};
use corral_core::math::Pose2;
use nalgebra::Vector6;
use std::f64::consts::PI;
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
    // `cargo bench -p corral-arm -- table`: only the realistic case (for profiling)
    if std::env::args().skip(1).any(|a| a == "table") {
        table_pushes();
        return;
    }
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
    table_pushes();
}

/// The pushes of the realistic case: (start x, start y, direction, length).
const PUSHES: [(f64, f64, f64, f64); 12] = [
    (-0.15, -0.10, 0.0, 0.20),
    (0.10, 0.12, PI, 0.18),
    (-0.05, -0.15, 0.5 * PI, 0.15),
    (0.05, 0.15, -0.5 * PI, 0.20),
    (-0.12, 0.12, -0.25 * PI, 0.15),
    (0.12, -0.12, 0.75 * PI, 0.16),
    (-0.10, 0.00, 0.1, 0.12),
    (0.15, 0.05, 0.9 * PI, 0.10),
    (0.00, -0.18, 0.4 * PI, 0.18),
    (-0.18, 0.18, -0.15 * PI, 0.14),
    (0.18, 0.18, -0.7 * PI, 0.20),
    (0.08, -0.05, 0.6 * PI, 0.10),
];

/// Runs [`PUSHES`] `rounds` times; returns (control steps, seconds inside `track`, events,
/// seconds inside `move_to`, `move_to` calls).
fn table_session(rounds: usize, nullspace_period: u32) -> (u64, f64, u32, f64, u32) {
    let mut params = ArmParams {
        base: default_base_for(0.56, 0.56),
        ..ArmParams::default()
    };
    params.control.nullspace_period = nullspace_period;
    let mut arm = ArmTracker::new(params);
    let (speed, dt) = (0.05, 1.0 / 60.0);
    let mut secs = 0.0;
    let mut steps = 0;
    let (mut move_secs, mut moves) = (0.0, 0);
    for _ in 0..rounds {
        for &(x, y, dir, len) in &PUSHES {
            let yaw = arm.pusher_pose().theta;
            let start = Pose2::new(x, y, yaw);
            let t0 = Instant::now();
            let ok = arm.move_to(&start, params.transit_height).is_ok()
                && arm.move_to(&start, params.push_height).is_ok();
            move_secs += t0.elapsed().as_secs_f64();
            moves += 2;
            if !ok {
                eprintln!("push start ({x}, {y}) unreachable");
                continue;
            }
            arm.begin_push();
            let n = (len / (speed * dt)).round() as usize;
            let (c, s) = (dir.cos(), dir.sin());
            let s0 = arm.stats().control_steps;
            let t0 = Instant::now();
            for i in 1..=n {
                let d = len * i as f64 / n as f64;
                let target = Pose2::new(x + c * d, y + s * d, yaw);
                if let Err(e) = arm.track(black_box(&target), dt) {
                    eprintln!("push from ({x}, {y}): {e}");
                    break;
                }
            }
            secs += t0.elapsed().as_secs_f64();
            steps += arm.stats().control_steps - s0;
        }
    }
    (steps, secs, arm.stats().events.total(), move_secs, moves)
}

fn table_pushes() {
    let default = ControlParams::default().nullspace_period;
    for period in [default, 1] {
        // the machine is shared: the best of several sessions
        table_session(1, period); // warm up
        let mut best = f64::INFINITY;
        let mut best_move = f64::INFINITY;
        let (mut steps, mut events) = (0, 0);
        for _ in 0..7 {
            let (n, secs, e, move_secs, moves) = table_session(1, period);
            best = best.min(secs * 1e6 / n as f64);
            best_move = best_move.min(move_secs * 1e6 / moves as f64);
            (steps, events) = (n, e);
        }
        let label = format!("track: table pushes, nullspace_period {period}");
        println!("{label:<42} {best:8.3} µs  ({steps} steps, {events} events, best of 7)");
        if period == default {
            let label = "move_to (IK) in the table pushes";
            println!("{label:<42} {best_move:8.3} µs  per call");
        }
    }
}
