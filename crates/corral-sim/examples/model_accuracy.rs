//! How far Π's outcome moves with the integration step and drive speed: pushes each cube of
//! `ocp/sort-goals-24` 10 cm toward the centre and compares where the pushed cubes land with a
//! fine reference (dt = 1/120 s at 5 cm/s). Run: `cargo run --release -p corral-sim --example model_accuracy`.
use corral_core::math::Pose2;
use corral_core::task::Task;
use corral_sim::{ObjectCentricModel, PhysicsParams, RapierObjectModel};
use std::time::Instant;
fn main() {
    let task = Task::load("ocp/sort-goals-24", Some(0)).unwrap();
    let reference = PhysicsParams {
        dt: 1.0 / 120.0,
        drive_speed: 0.05,
        ..PhysicsParams::default()
    };
    let refm = RapierObjectModel::new(&task, reference);
    for (dt, v, it) in [
        (1.0 / 60.0, 0.15, 4),
        (1.0 / 40.0, 0.2, 4),
        (1.0 / 30.0, 0.25, 4),
        (1.0 / 30.0, 0.25, 2),
        (1.0 / 40.0, 0.2, 2),
    ] {
        let m = RapierObjectModel::new(
            &task,
            PhysicsParams {
                dt,
                drive_speed: v,
                solver_iterations: it,
                ..PhysicsParams::default()
            },
        );
        let mut err = 0.0;
        let mut n = 0;
        let t = Instant::now();
        for i in 0..24 {
            let p = task.initial.position(i);
            let end = p + (-p).normalized() * 0.10;
            let w = [Pose2::from_parts(end, task.initial.poses[i].theta + 0.5)];
            let a = refm.simulate(&task.initial, i, &w, None);
            let b = m.simulate(&task.initial, i, &w, None);
            for j in 0..24 {
                let da = a.state.position(j).dist(task.initial.position(j));
                if j != i && da > 1e-4 {
                    err += a.state.position(j).dist(b.state.position(j));
                    n += 1;
                }
            }
        }
        println!("dt {dt:.4} v {v} it {it}: mean error of pushed objects vs reference {:.1} mm over {n} ({:?})", err / n as f64 * 1000.0, t.elapsed());
    }
}
