//! Benchmarks of issue 2 (run with `cargo bench -p corral-plan --bench ocp`):
//!
//! 1. physics rollouts per second: one cube moved 10 cm through the 24-cube scene of
//!    `ocp/sort-goals-24` (seed 0), each rollout from a fresh world;
//! 2. OCP run in Π (Alg. 1 with Π as the world) on `ocp/sort-goals-24`, 20 seeds, 30 s budget:
//!    success, planning time and motions.
//!
//! Optional arguments: `rollouts` or `ocp` to run one part; `--seeds N`; `--task NAME`.

use corral_core::math::Pose2;
use corral_core::planner::Budget;
use corral_core::task::Task;
use corral_plan::{plan_in_model, OcpParams, OcpPlanner};
use corral_sim::{ObjectCentricModel, PhysicsParams, RapierObjectModel};
use std::time::Instant;

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        return f64::NAN;
    }
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

fn rollouts() {
    let task = Task::load("ocp/sort-goals-24", Some(0)).expect("catalog task");
    let model = RapierObjectModel::new(&task, PhysicsParams::default());
    // Move each cube in turn 10 cm toward the centre, so rollouts include contacts.
    let n = 2000;
    let mut steps = 0u64;
    let mut contacts = 0u64;
    let t = Instant::now();
    for k in 0..n {
        let i = k % task.objects.len();
        let p = task.initial.position(i);
        let dir = (-p).normalized();
        let end = p + dir * 0.10;
        let r = model.simulate(
            &task.initial,
            i,
            &[Pose2::from_parts(end, task.initial.poses[i].theta)],
            None,
        );
        steps += r.steps as u64;
        if r.state.max_displacement(&task.initial) > 0.1 + 1e-6
            || r.state
                .poses
                .iter()
                .zip(&task.initial.poses)
                .enumerate()
                .any(|(j, (a, b))| j != i && (a.x - b.x).abs() + (a.y - b.y).abs() > 1e-6)
        {
            contacts += 1;
        }
    }
    let dt = t.elapsed().as_secs_f64();
    println!("rollouts: {n} rollouts of one cube moved 10 cm in the 24-cube scene");
    println!("  {:.0} rollouts/s, {:.1} µs per rollout, {:.0} physics steps/s, {:.1} steps per rollout, {:.0} % of rollouts moved another cube",
        n as f64 / dt, dt / n as f64 * 1e6, steps as f64 / dt, steps as f64 / n as f64, contacts as f64 / n as f64 * 100.0);
}

fn ocp(task_name: &str, seeds: u64, budget_s: f64) {
    let mut times = Vec::new();
    let mut motions = Vec::new();
    let mut solved = 0;
    let mut nodes = Vec::new();
    println!("ocp in Π: {task_name}, {seeds} seeds, budget {budget_s} s");
    for seed in 0..seeds {
        let task = Task::load(task_name, Some(seed)).expect("catalog task");
        let mut planner = OcpPlanner::new(&task, OcpParams::default());
        let run = plan_in_model(
            &mut planner,
            &task,
            &task.initial,
            seed,
            &Budget::seconds(budget_s),
            &mut (),
        );
        println!(
            "  seed {seed:>3}: {:<8} goal {} motions {:>4} time {:>7.3} s cycles {:>3} nodes {:>6} rollouts {:>6}",
            run.status.as_str(), run.goal_reached, run.plan.motions(), run.planning_time_s, run.cycles, run.counters.nodes, run.counters.rollouts
        );
        if run.goal_reached {
            solved += 1;
        }
        times.push(run.planning_time_s);
        motions.push(run.plan.motions() as f64);
        nodes.push(run.counters.nodes as f64);
    }
    let mt = mean(&times);
    let mm = mean(&motions);
    println!(
        "  solved {solved}/{seeds}; planning time median {:.3} s, mean {mt:.3} s, max {:.3} s; motions median {:.1}, mean {mm:.1}; nodes mean {:.0}",
        median(&mut times.clone()),
        times.iter().cloned().fold(0.0, f64::max),
        median(&mut motions.clone()),
        mean(&nodes)
    );
}

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    let get = |flag: &str| {
        args.iter()
            .position(|a| a == flag)
            .and_then(|k| args.get(k + 1))
            .cloned()
    };
    let seeds: u64 = get("--seeds").and_then(|s| s.parse().ok()).unwrap_or(20);
    let task = get("--task").unwrap_or_else(|| "ocp/sort-goals-24".to_string());
    let which = args
        .iter()
        .find(|a| *a == "rollouts" || *a == "ocp")
        .cloned();
    if which.as_deref() != Some("ocp") {
        rollouts();
    }
    if which.as_deref() != Some("rollouts") {
        let budget = Task::load(&task, Some(0))
            .ok()
            .and_then(|t| t.budget_s)
            .unwrap_or(30.0);
        ocp(&task, seeds, budget);
    }
}
