//! Benchmarks of the robot-centric baselines (issue 5; run with
//! `cargo bench -p corral-plan --bench baselines`):
//!
//! 1. `pushes`: robot push rollouts per second in the robot-in-the-loop model — the pusher
//!    lowered behind each cube of `ocp/sort-goals-24` (seed 0) in turn and driven 10 cm
//!    past first contact toward the centre, a fresh world per rollout;
//! 2. `planners`: ILS, kdRRF and MCTS run in their model (Alg. 1 with the model as the
//!    world) on `ocp/sort-goals-24` and `ocp/sort-nogoal-L2-N20`, seeds 0..N, the tasks'
//!    budgets: success, planning time, pushes and planning time per push.
//!
//! Optional arguments: `pushes` or `planners` to run one part; `--seeds N` (default 10).

use corral_core::planner::Budget;
use corral_core::task::Task;
use corral_plan::robot_actions::push_behind;
use corral_plan::{plan_in_model, registry};
use corral_sim::{PhysicsParams, RapierPushModel, RobotCentricModel};
use std::time::Instant;

fn pushes() {
    let task = Task::load("ocp/sort-goals-24", Some(0)).expect("catalog task");
    let model = RapierPushModel::new(&task, PhysicsParams::default());
    let n = 2000;
    let (mut steps, mut touched, mut valid) = (0u64, 0u64, 0u64);
    let t = Instant::now();
    for k in 0..n {
        let i = k % task.len();
        let p = task.initial.position(i);
        let u = push_behind(&task, &task.initial, i, (-p).angle(), 0.0, 0.10, 0.004);
        let r = model.simulate_push(&task.initial, &u, None);
        steps += r.steps as u64;
        touched += r.moved.iter().filter(|m| **m).count() as u64;
        valid += r.valid() as u64;
    }
    let dt = t.elapsed().as_secs_f64();
    println!("pushes: {n} robot pushes of 10 cm past contact in the 24-cube scene");
    println!(
        "  {:.0} pushes/s, {:.1} µs per push, {:.1} physics steps per push, {:.2} objects moved per push, {:.0} % valid",
        n as f64 / dt,
        dt / n as f64 * 1e6,
        steps as f64 / n as f64,
        touched as f64 / n as f64,
        100.0 * valid as f64 / n as f64
    );
}

fn planners(seeds: u64) {
    for task_name in ["ocp/sort-goals-24", "ocp/sort-nogoal-L2-N20"] {
        for planner in ["ils", "kdrrf", "mcts"] {
            let (mut solved, mut time, mut pushes, mut runs) = (0, 0.0, 0u64, 0);
            for seed in 0..seeds {
                let task = Task::load(task_name, Some(seed)).expect("catalog task");
                let budget = task.budget_s.unwrap_or(30.0);
                let mut p = registry::create(planner, &task, &[]).expect("registered");
                let run = plan_in_model(
                    p.as_mut(),
                    &task,
                    &task.initial,
                    seed,
                    &Budget::seconds(budget),
                    &mut (),
                );
                if run.status.as_str() == "unsupported-task" {
                    break;
                }
                runs += 1;
                solved += run.goal_reached as u32;
                time += run.planning_time_s;
                pushes += run.plan.pushes() as u64;
            }
            if runs == 0 {
                println!("{task_name:<24} {planner:<6} unsupported");
                continue;
            }
            println!(
                "{task_name:<24} {planner:<6} solved {solved:>2}/{runs}  planning {:>7.3} s  pushes {:>6.1}  {:>6.2} ms per push",
                time / runs as f64,
                pushes as f64 / runs as f64,
                1e3 * time / pushes.max(1) as f64
            );
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    let seeds = args
        .iter()
        .position(|a| a == "--seeds")
        .and_then(|k| args.get(k + 1))
        .and_then(|s| s.parse().ok())
        .unwrap_or(10);
    let only = args
        .iter()
        .find(|a| !a.starts_with("--") && a.parse::<u64>().is_err());
    if only.is_none_or(|o| o == "pushes") {
        pushes();
    }
    if only.is_none_or(|o| o == "planners") {
        planners(seeds);
    }
}
