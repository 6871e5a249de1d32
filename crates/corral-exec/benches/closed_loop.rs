//! Closed-loop benchmark of issue 3 (`cargo bench -p corral-exec --bench closed_loop`):
//! OCP plans in Π, a pusher executes in the execution world Γ, replanning until the goal holds
//! or the paper's planning budget ends. Prints per-task success, motions, pushes, planning
//! time (mean per task and per motion), robot time, travel and the model gap.
//!
//! Arguments: `--seeds N` (default 50), `--tasks a,b,c` (default the three Fig. 11 tasks),
//! `--param name=value` (repeatable; `--param robot.kind=panda` executes with the Panda arm
//! and adds its joint path, monitor events and control-time share).

use corral_core::task::Task;
use corral_exec::{run_closed_loop, RunParams};
use std::time::Instant;

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}
fn std(v: &[f64]) -> f64 {
    let m = mean(v);
    (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (v.len().max(2) - 1) as f64).sqrt()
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
    let seeds: u64 = get("--seeds").and_then(|s| s.parse().ok()).unwrap_or(50);
    let tasks = get("--tasks")
        .unwrap_or_else(|| "ocp/sort-goals-24,ocp/singulate-33,ocp/separate-25".into());
    let all: Vec<String> = args
        .windows(2)
        .filter(|w| w[0] == "--param")
        .map(|w| w[1].clone())
        .collect();
    let (run_over, params): (Vec<String>, Vec<String>) = all.into_iter().partition(|o| {
        o.split_once('=')
            .is_some_and(|(k, _)| RunParams::is_run_param(k))
    });
    let mut run_params = RunParams::default();
    for o in &run_over {
        let (k, v) = o.split_once('=').expect("name=value");
        run_params.set(k, v).expect("run parameter");
    }
    println!(
        "closed loop, {seeds} seeds per task, planner params {params:?}, run params {run_over:?}"
    );
    println!("| task | success | motions (mean ± sd, successes) | of which boundary guard | pushes | planning s/task (mean ± sd) | planning ms/motion | robot time s | travel m | model gap mm | wall s |");
    println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    for name in tasks.split(',') {
        let t0 = Instant::now();
        let mut guard = vec![];
        let (mut ok, mut motions, mut pushes, mut plan, mut per, mut exec, mut travel, mut gap) =
            (0, vec![], vec![], vec![], vec![], vec![], vec![], vec![]);
        let mut failures = Vec::new();
        // with `--param robot.kind=panda`: joint path, monitor events, arm control time
        let (mut joint, mut events, mut stopped, mut arm_s, mut run_s, mut steps) = (
            vec![],
            corral_arm::EventCounts::default(),
            0u64,
            0.0f64,
            0.0f64,
            0u64,
        );
        for seed in 0..seeds {
            let task = Task::load(name, Some(seed)).expect("task");
            let budget = task.budget_s.unwrap_or(30.0);
            let mut planner =
                corral_plan::registry::create("ocp", &task, &params).expect("planner");
            let run = run_closed_loop(planner.as_mut(), &task, seed, budget, &run_params, &mut ());
            let r = &run.report;
            if let Some(a) = &r.arm {
                joint.push(a.joint_path_rad);
                events.joint_limit += a.monitor_events.joint_limit;
                events.singularity += a.monitor_events.singularity;
                events.self_collision += a.monitor_events.self_collision;
                events.unreachable += a.monitor_events.unreachable;
                steps += a.control_steps;
                stopped += a.stopped;
                arm_s += a.control_time_s;
                run_s += a.run_wall_time_s;
            }
            plan.push(r.planning_time_s);
            gap.push(r.model_gap_m * 1e3);
            if r.success {
                ok += 1;
                motions.push(r.motions as f64);
                guard.push(r.guard_motions as f64);
                pushes.push(r.pushes as f64);
                per.push(r.planning_time_per_motion_s * 1e3);
                exec.push(r.execution_time_s);
                travel.push(r.travel_m);
            } else {
                failures.push(format!(
                    "seed {seed}: {:?}, {}/{} at goal",
                    r.stop, r.objects_at_goal, r.objects
                ));
            }
        }
        println!(
            "| {name} | {:.0} % ({ok}/{seeds}) | {:.1} ± {:.1} | {:.1} | {:.1} ± {:.1} | {:.3} ± {:.3} | {:.1} | {:.0} | {:.1} | {:.1} | {:.0} |",
            100.0 * ok as f64 / seeds as f64,
            mean(&motions),
            std(&motions),
            mean(&guard),
            mean(&pushes),
            std(&pushes),
            mean(&plan),
            std(&plan),
            mean(&per),
            mean(&exec),
            mean(&travel),
            mean(&gap),
            t0.elapsed().as_secs_f64()
        );
        if !joint.is_empty() {
            println!(
                "    arm: joint path {:.1} ± {:.1} rad per run, {} monitor events (joint limit {}, singularity {}, self-collision {}, unreachable {}), {stopped} motions stopped, {steps} control steps ({:.2} µs each), control {arm_s:.2} s of {run_s:.2} s run wall time ({:.1} %)",
                mean(&joint),
                std(&joint),
                events.total(),
                events.joint_limit,
                events.singularity,
                events.self_collision,
                events.unreachable,
                1e6 * arm_s / steps.max(1) as f64,
                100.0 * arm_s / run_s.max(1e-9)
            );
        }
        for f in failures {
            println!("    failed {f}");
        }
    }
}
