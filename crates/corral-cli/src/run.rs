//! `corral run` and `corral demo`: the closed loop in the execution world.

use crate::render::write_picture;
use anyhow::{bail, Context, Result};
use clap::Args;
use corral_core::planner::PlanOutcome;
use corral_core::scene::Pusher;
use corral_core::task::Task;
use corral_exec::{run_closed_loop_recorded, MotionRecord, Run, RunObserver, RunSetup};
use corral_plan::registry;
use corral_sim::WorldFrame;
use corral_viz::{ArmDraw, Frame, PusherDraw, PusherShape};
use serde_json::json;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// `corral run …`
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Task file or catalog name.
    #[arg(long)]
    pub task: String,
    /// Planner name.
    #[arg(long, default_value = "ocp")]
    pub planner: String,
    /// Seed: the task instance, the planner, and the execution world's friction, mass and
    /// noise (default: the task file's `seed`, else 0).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Total planning budget in seconds (default: the task's paper budget, else 30).
    #[arg(long, allow_negative_numbers = true)]
    pub budget: Option<f64>,
    /// Parameter override, repeatable: planner parameters (--param s_max=200) and run
    /// parameters (--param exec.guard_margin=0.2, world.push_speed=0.08, strategy.horizon=1).
    #[arg(long = "param", value_name = "NAME=VALUE")]
    pub params: Vec<String>,
    /// Write an animation of the execution (.gif) or the final arrangement (.svg/.png).
    #[arg(long)]
    pub render: Option<PathBuf>,
    /// Write the run trace (every cycle, motion and push) as JSON.
    #[arg(long)]
    pub trace: Option<PathBuf>,
    /// Print one JSON object instead of the human summary.
    #[arg(long)]
    pub json: bool,
    /// The robot that executes the pushes: `floating` (the planners' floating pusher) or
    /// `panda` (a 7-DoF Franka Emika Panda with null-space control and constraint monitors,
    /// its base behind the table's −x edge; `--param robot.*` for the rest).
    #[arg(long, value_parser = ["floating", "panda"])]
    pub robot: Option<String>,
}

/// `corral demo`
#[derive(Debug, Args)]
pub struct DemoArgs {
    /// Task to run.
    #[arg(long, default_value = "ocp/sort-goals-24")]
    pub task: String,
    /// Seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Where to write the animation.
    #[arg(long, default_value = "corral-demo.gif")]
    pub out: PathBuf,
}

struct Progress {
    enabled: bool,
    motions: u64,
}

impl RunObserver for Progress {
    fn cycle_planned(&mut self, _cycle: u64, _o: &PlanOutcome) {}
    fn motion_executed(&mut self, r: &MotionRecord, task: &Task) {
        self.motions += 1;
        if self.enabled {
            let n = task.len();
            eprint!(
                "\r{} {}/{n} at goal  motions {}  cycle {}  robot time {:.0} s   ",
                crate::render::progress_bar(r.objects_at_goal, n),
                r.objects_at_goal,
                self.motions,
                r.cycle + 1,
                r.time_s
            );
        }
    }
}

fn to_frames(task: &Task, frames: &[WorldFrame], max: usize) -> Vec<Frame> {
    let shape = match task.pusher {
        Pusher::Disk { radius } => PusherShape::Disk { radius },
        Pusher::Fence { width, thickness } => PusherShape::Fence { width, thickness },
        Pusher::ThreeFinger { radius, spacing } => PusherShape::ThreeFinger { radius, spacing },
    };
    let stride = frames.len().div_ceil(max.max(1)).max(1);
    let mut out: Vec<Frame> = frames
        .iter()
        .enumerate()
        .filter(|(k, _)| k % stride == 0 || *k + 1 == frames.len())
        .map(|(_, w)| {
            let mut f = Frame::new(w.state.clone());
            f.pusher = Some(PusherDraw {
                pose: w.pusher,
                shape,
                lifted: w.lifted,
            });
            f.arm = w.arm.as_ref().map(|points| ArmDraw {
                points: points.clone(),
            });
            let at = task.goal.report(task, &w.state).objects_at_goal();
            f.caption = format!("{}  {at}/{} at goal", task.name, task.len());
            f
        })
        .collect();
    if let Some(last) = out.last_mut() {
        if task.goal.satisfied(task, &last.state) {
            last.caption.push_str("  goal reached");
        }
    }
    out
}

/// Runs the closed loop and writes the requested outputs.
pub fn execute(a: &RunArgs, quiet_progress: bool) -> Result<(Task, Run, f64)> {
    let mut task = Task::load(&a.task, a.seed)?;
    // `task.*` options (e.g. task.pusher=three-finger) change the task itself
    task.apply_options(&a.params)?;
    let seed = task.seed;
    let budget_s = a.budget.or(task.budget_s).unwrap_or(30.0);
    if !(budget_s.is_finite() && budget_s > 0.0) {
        bail!("--budget must be a positive number of seconds, got {budget_s}");
    }
    // `world.*`, `strategy.*`, `push.*`, `exec.*`, `model.*`, `robot.*` configure the run;
    // the rest the planner
    let mut overrides = a.params.clone();
    if let Some(r) = &a.robot {
        overrides.push(format!("robot.kind={r}"));
    }
    let RunSetup {
        mut planner,
        params,
        planner_overrides,
    } = RunSetup::new(&a.planner, &task, &overrides)?;
    let mut progress = Progress {
        enabled: !quiet_progress && std::io::stderr().is_terminal(),
        motions: 0,
    };
    let record = if a
        .render
        .as_ref()
        .is_some_and(|p| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("gif")))
    {
        4
    } else if a.render.is_some() {
        // a picture of the end: the first and the last frame only
        u32::MAX
    } else {
        0
    };
    let run = run_closed_loop_recorded(
        planner.as_mut(),
        &task,
        seed,
        budget_s,
        &params,
        &mut progress,
        record,
    );
    if progress.enabled {
        eprintln!();
    }
    if let Some(p) = &a.trace {
        let v = json!({
            "task": task.name, "planner": a.planner, "seed": seed, "budget_s": budget_s,
            "params": registry::resolved_params(&a.planner, &planner_overrides)?.into_iter().collect::<std::collections::BTreeMap<_, _>>(),
            "run_params": params,
            "object_ids": task.objects.iter().map(|o| o.id.0).collect::<Vec<_>>(),
            "summary": run.report, "cycles": run.cycles, "motions": run.motions, "robot_pushes": run.robot_pushes,
        });
        std::fs::write(p, serde_json::to_string_pretty(&v)?)
            .with_context(|| format!("writing {}", p.display()))?;
    }
    if let Some(p) = &a.render {
        let frames = if run.frames.is_empty() {
            let mut f = Frame::new(
                run.motions
                    .last()
                    .map(|m| m.actual.clone())
                    .unwrap_or_else(|| task.initial.clone()),
            );
            f.caption = format!(
                "{}  {}/{} at goal",
                task.name,
                run.report.objects_at_goal,
                task.len()
            );
            vec![f]
        } else {
            to_frames(&task, &run.frames, 360)
        };
        write_picture(p, &task, &frames)?;
    }
    Ok((task, run, budget_s))
}

pub fn summary_json(a: &RunArgs, task: &Task, run: &Run, budget_s: f64) -> serde_json::Value {
    corral_exec::run_summary_json(task, &a.planner, task.seed, budget_s, &run.report)
}

pub fn print_summary(
    task: &Task,
    planner: &str,
    seed: u64,
    run: &Run,
    budget_s: f64,
    render: Option<&Path>,
    trace: Option<&Path>,
) {
    let r = &run.report;
    println!("{} with {planner} (seed {seed}), closed loop in the execution world, planning budget {budget_s} s", task.name);
    println!(
        "  {}  {}/{} objects at goal  (stopped: {:?})",
        if r.success { "SUCCESS" } else { "FAILED" },
        r.objects_at_goal,
        r.objects,
        r.stop
    );
    println!(
        "  {} motions ({} by the boundary guard, {} skipped as occluded), {} pushes, {} planning cycles",
        r.motions, r.guard_motions, r.skipped_motions, r.pushes, r.cycles
    );
    println!(
        "  planning {:.3} s ({:.1} ms per motion); robot time {:.1} s; pusher travel {:.2} m ({:.2} m pushing, {:.2} m transit)",
        r.planning_time_s,
        r.planning_time_per_motion_s * 1e3,
        r.execution_time_s,
        r.travel_m,
        r.push_travel_m,
        r.transit_m
    );
    println!(
        "  model gap (Π vs Γ, mean end-position error of moved objects per motion): {:.1} mm",
        r.model_gap_m * 1e3
    );
    if let Some(arm) = &r.arm {
        let e = &arm.monitor_events;
        println!(
            "  arm ({}): joint path {:.2} rad; monitor events {} (joint limit {}, singularity {}, self-collision {}, unreachable {}), {} motions/pushes stopped; control {:.3} s ({:.1} % of the run's {:.1} s)",
            arm.robot,
            arm.joint_path_rad,
            e.total(),
            e.joint_limit,
            e.singularity,
            e.self_collision,
            e.unreachable,
            arm.stopped,
            arm.control_time_s,
            100.0 * arm.control_time_s / arm.run_wall_time_s.max(1e-9),
            arm.run_wall_time_s
        );
    }
    if let Some(p) = render {
        println!("  animation written to {}", p.display());
    }
    if let Some(p) = trace {
        println!("  trace written to {}", p.display());
    }
}

pub fn run(a: RunArgs) -> Result<()> {
    let (task, run, budget_s) = execute(&a, a.json)?;
    if a.json {
        println!("{}", summary_json(&a, &task, &run, budget_s));
    } else {
        print_summary(
            &task,
            &a.planner,
            task.seed,
            &run,
            budget_s,
            a.render.as_deref(),
            a.trace.as_deref(),
        );
    }
    Ok(())
}

pub fn demo(d: DemoArgs) -> Result<()> {
    let a = RunArgs {
        task: d.task,
        planner: "ocp".into(),
        seed: Some(d.seed),
        budget: None,
        params: vec![],
        render: Some(d.out.clone()),
        trace: None,
        json: false,
        robot: None,
    };
    eprintln!("corral demo: OCP plans object motions in the physics model, a pusher executes them in a world with different friction and noisy sensing, and it replans until the goal holds.");
    let (task, run, budget_s) = execute(&a, false)?;
    print_summary(&task, "ocp", task.seed, &run, budget_s, None, None);
    let shown = std::fs::canonicalize(&d.out).unwrap_or(d.out);
    println!("  animation: {}", shown.display());
    Ok(())
}
