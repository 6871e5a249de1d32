//! Subcommands. Thin: parse, call the libraries, print.

use crate::render::{plan_frames, write_picture};
use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use corral_core::goal::{GoalTerm, RegionMode};
use corral_core::plan::{Plan, PlanStep};
use corral_core::planner::{Budget, PlanObserver, PlanOutcome};
use corral_core::scene::State;
use corral_core::task::Task;
use corral_plan::registry;
use corral_plan::OcpParams;
use serde_json::json;
use std::io::IsTerminal;
use std::path::PathBuf;

/// `corral tasks …`
#[derive(Debug, Subcommand)]
pub enum TasksCommand {
    /// List the catalog.
    List {
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Describe a task (file or catalog name).
    Show {
        /// Task file or catalog name.
        task: String,
        /// Seed for generated objects.
        #[arg(long)]
        seed: Option<u64>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        /// Also draw the initial arrangement (.svg or .png).
        #[arg(long)]
        render: Option<PathBuf>,
    },
    /// Write a concrete instance (all objects placed) of a task or generator.
    Generate {
        /// Task file or catalog name.
        task: String,
        /// Seed for generated objects (default: the file's `seed`, else 0).
        #[arg(long)]
        seed: Option<u64>,
        /// Output file (default: standard output).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

/// `corral plan …`
#[derive(Debug, Args)]
pub struct PlanArgs {
    /// Task file or catalog name (e.g. ocp/sort-goals-24).
    #[arg(long)]
    task: String,
    /// Planner name (see `corral planners`).
    #[arg(long, default_value = "ocp")]
    planner: String,
    /// Seed: fixes the task's generated objects and every planner choice (default: the task
    /// file's `seed`, else 0).
    #[arg(long)]
    seed: Option<u64>,
    /// Planning budget in seconds (default: the task's paper budget, else 30).
    #[arg(long, allow_negative_numbers = true)]
    budget: Option<f64>,
    /// Planner parameter override, repeatable: --param s_max=200.
    #[arg(long = "param", value_name = "NAME=VALUE")]
    params: Vec<String>,
    /// Write the plan as JSON.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Draw the plan: .gif animates it, .svg/.png show the final arrangement.
    #[arg(long)]
    render: Option<PathBuf>,
    /// Print one JSON object instead of the human summary.
    #[arg(long)]
    json: bool,
}

/// `corral render …`
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// Task file or catalog name.
    #[arg(long)]
    task: String,
    /// Seed for generated objects (default: the file's `seed`, else 0).
    #[arg(long)]
    seed: Option<u64>,
    /// A plan written by `corral plan --out` to animate (default: draw the initial state).
    #[arg(long)]
    plan: Option<PathBuf>,
    /// Output picture (.svg, .png or .gif).
    #[arg(long)]
    out: PathBuf,
}

/// `corral planners`
#[derive(Debug, Args)]
pub struct PlannersArgs {
    /// Print JSON.
    #[arg(long)]
    json: bool,
    /// Print the parameter tables as Markdown (docs/parameters.md).
    #[arg(long)]
    markdown: bool,
}

fn load_task(name: &str, seed: Option<u64>) -> Result<Task> {
    Ok(Task::load(name, seed)?)
}

fn goal_summary(task: &Task) -> Vec<String> {
    task.goal
        .terms
        .iter()
        .map(|t| match t {
            GoalTerm::Regions(g) => {
                let class = &task.classes[task.objects[g.objects[0]].class.0 as usize].name;
                let mode = match g.mode {
                    RegionMode::Any => "any of",
                    RegionMode::Assign => "assigned to",
                };
                format!(
                    "{} object(s) of class {class}: {mode} {} region(s)",
                    g.objects.len(),
                    g.regions.len()
                )
            }
            GoalTerm::Poses { targets } => format!("{} goal pose(s)", targets.len()),
            GoalTerm::Clusters(c) => format!(
                "class clusters, hulls farther apart than ε_d = {} m",
                c.epsilon
            ),
        })
        .collect()
}

pub fn tasks(cmd: TasksCommand) -> Result<()> {
    match cmd {
        TasksCommand::List { json } => {
            let mut rows = Vec::new();
            for name in corral_core::catalog::names() {
                let t = load_task(&name, None)?;
                rows.push((name, t));
            }
            if json {
                let v: Vec<_> = rows
                    .iter()
                    .map(|(n, t)| json!({"name": n, "description": t.description, "objects": t.len(), "classes": t.classes.len(), "budget_s": t.budget_s}))
                    .collect();
                println!("{}", serde_json::to_string_pretty(&v)?);
            } else {
                for (n, t) in rows {
                    println!("{n:<24} {:>3} objects  {}", t.len(), t.description);
                }
            }
        }
        TasksCommand::Show {
            task,
            seed,
            json,
            render,
        } => {
            let t = load_task(&task, seed)?;
            let report = t.goal.report(&t, &t.initial);
            if json {
                let objects: Vec<_> = t
                    .objects
                    .iter()
                    .zip(&t.initial.poses)
                    .map(|(o, p)| json!({"id": o.id.0, "class": t.classes[o.class.0 as usize].name, "pose": [p.x, p.y, p.theta], "mass": o.mass, "friction": o.friction}))
                    .collect();
                let v = json!({
                    "name": t.name, "description": t.description, "seed": t.seed,
                    "workspace": {"min": [t.workspace.min.x, t.workspace.min.y], "max": [t.workspace.max.x, t.workspace.max.y], "out_of_bounds": t.workspace.band},
                    "classes": t.classes.iter().map(|c| &c.name).collect::<Vec<_>>(),
                    "objects": objects, "goal": goal_summary(&t), "budget_s": t.budget_s,
                    "packing_factor": t.packing_factor(), "heuristic": report.heuristic, "objects_at_goal": report.objects_at_goal(),
                });
                println!("{}", serde_json::to_string_pretty(&v)?);
            } else {
                println!("{}  (seed {})", t.name, t.seed);
                if !t.description.is_empty() {
                    println!("  {}", t.description);
                }
                let (lo, hi) = t.workspace.inner();
                println!(
                    "  workspace  {:.3} × {:.3} m, out-of-bounds band {:.3} m (objects stay in [{:.3}, {:.3}] × [{:.3}, {:.3}])",
                    t.workspace.max.x - t.workspace.min.x,
                    t.workspace.max.y - t.workspace.min.y,
                    t.workspace.band,
                    lo.x,
                    hi.x,
                    lo.y,
                    hi.y
                );
                let counts: Vec<String> = t
                    .classes
                    .iter()
                    .enumerate()
                    .map(|(k, c)| {
                        format!(
                            "{} × {}",
                            t.objects.iter().filter(|o| o.class.0 as usize == k).count(),
                            c.name
                        )
                    })
                    .collect();
                println!(
                    "  objects    {} ({}), packing factor {:.3}",
                    t.len(),
                    counts.join(", "),
                    t.packing_factor()
                );
                for g in goal_summary(&t) {
                    println!("  goal       {g}");
                }
                println!(
                    "  start      h = {:.3}, {}/{} objects at goal",
                    report.heuristic,
                    report.objects_at_goal(),
                    t.len()
                );
                if let Some(b) = t.budget_s {
                    println!("  budget     {b} s (from the task file)");
                }
            }
            if let Some(path) = render {
                write_picture(&path, &t, &[corral_viz::Frame::new(t.initial.clone())])?;
                eprintln!("wrote {}", path.display());
            }
        }
        TasksCommand::Generate { task, seed, out } => {
            let t = load_task(&task, seed)?;
            let seed = t.seed;
            let mut spec = t.instance_spec();
            spec.description = format!("{} (instance: seed {seed})", spec.description);
            let text = format!(
                "# Generated by `corral tasks generate {task} --seed {seed}`.\n{}",
                spec.to_toml()
            );
            match out {
                Some(p) => {
                    std::fs::write(&p, text).with_context(|| format!("writing {}", p.display()))?;
                    eprintln!("wrote {}", p.display());
                }
                None => print!("{text}"),
            }
        }
    }
    Ok(())
}

/// Progress on stderr (only when it is a terminal).
struct Progress<'a> {
    task: &'a Task,
    enabled: bool,
    motions: usize,
    state: State,
}

impl PlanObserver for Progress<'_> {
    fn cycle_finished(&mut self, cycle: u64, out: &PlanOutcome) {
        self.motions += out.plan.motions();
        if let Some(s) = out.plan.final_prediction() {
            self.state = s.clone();
        }
        if self.enabled {
            let at = self
                .task
                .goal
                .report(self.task, &self.state)
                .objects_at_goal();
            let n = self.task.len();
            eprint!(
                "\r{} {at}/{n} at goal  cycle {}  motions {}  h {:.3}   ",
                crate::render::progress_bar(at, n),
                cycle + 1,
                self.motions,
                out.heuristic
            );
        }
    }
}

/// The policy pushes of a plan as JSON (see [`corral_plan::model_loop::policy_pushes_json`]).
pub fn policy_pushes_json(plan: &Plan) -> Vec<serde_json::Value> {
    corral_plan::model_loop::policy_pushes_json(plan)
}

pub fn plan(a: PlanArgs) -> Result<()> {
    let mut task = load_task(&a.task, a.seed)?;
    let planner_params = task.apply_options(&a.params)?;
    let seed = task.seed;
    let budget_s = a.budget.or(task.budget_s).unwrap_or(30.0);
    if !(budget_s.is_finite() && budget_s > 0.0) {
        bail!("--budget must be a positive number of seconds, got {budget_s}");
    }
    let mut planner = registry::create(&a.planner, &task, &planner_params)?;
    let params = registry::resolved_params(&a.planner, &planner_params)?;
    let mut progress = Progress {
        task: &task,
        enabled: !a.json && std::io::stderr().is_terminal(),
        motions: 0,
        state: task.initial.clone(),
    };
    let run = corral_plan::plan_in_model(
        planner.as_mut(),
        &task,
        &task.initial,
        seed,
        &Budget::seconds(budget_s),
        &mut progress,
    );
    if progress.enabled {
        eprintln!();
    }
    let report = task.goal.report(&task, &run.final_state);
    if let Some(p) = &a.out {
        let v = corral_plan::model_loop::plan_file_json(
            &task,
            &a.planner,
            seed,
            &params,
            &task.initial,
            &run,
        );
        std::fs::write(p, serde_json::to_string_pretty(&v)?)
            .with_context(|| format!("writing {}", p.display()))?;
    }
    if let Some(p) = &a.render {
        // animate with the planner's own Π, so the frames show what was planned
        let physics = registry::physics(&a.planner, &planner_params)?;
        let frames = plan_frames(&task, &task.initial, &run.plan, &physics, 240);
        write_picture(p, &task, &frames)?;
    }
    if a.json {
        let v = corral_plan::model_loop::plan_summary_json(&task, &a.planner, seed, budget_s, &run);
        println!("{v}");
    } else {
        println!(
            "{} with {} (seed {}), budget {budget_s} s",
            task.name, a.planner, seed
        );
        println!(
            "  {}: {}  {}  {}/{} objects at goal  h {:.3}",
            run.status.as_str(),
            if run.goal_reached {
                "goal reached"
            } else {
                "goal not reached"
            },
            if run.plan.pushes() > 0 {
                format!("{} robot pushes", run.plan.pushes())
            } else {
                format!("{} motions", run.plan.motions())
            },
            report.objects_at_goal(),
            task.len(),
            run.heuristic
        );
        println!(
            "  planning {:.3} s in {} cycles, {} nodes, {} rollouts ({} Mode I, {} Mode II)",
            run.planning_time_s,
            run.cycles,
            run.counters.nodes,
            run.counters.rollouts,
            run.counters.mode1,
            run.counters.mode2
        );
        if run.plan.pushes() > 0 {
            println!(
                "  end-effector travel {:.2} m in the model (pushes and transits)",
                run.plan.travel()
            );
        }
        if run.counters.reused_rollouts > 0 {
            println!(
                "  {} more rollouts reused from the memo of identical pushes",
                run.counters.reused_rollouts
            );
        }
        if run.counters.restarts > 0 {
            println!(
                "  the search started over {} times with fresh draws",
                run.counters.restarts
            );
        }
        if let Some(m) = &run.message {
            println!("  note: {m}");
        }
        if let Some(p) = &a.out {
            println!("  plan written to {}", p.display());
        }
        if let Some(p) = &a.render {
            println!("  picture written to {}", p.display());
        }
    }
    Ok(())
}

pub fn render(a: RenderArgs) -> Result<()> {
    let task = load_task(&a.task, a.seed)?;
    let frames = match &a.plan {
        None => vec![corral_viz::Frame::new(task.initial.clone())],
        Some(p) => {
            let text =
                std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
            let plan = parse_plan_file(&task, &text).with_context(|| {
                format!("{}: not a plan written by `corral plan --out`", p.display())
            })?;
            plan_frames(
                &task,
                &task.initial,
                &plan,
                &OcpParams::default().physics,
                240,
            )
        }
    };
    write_picture(&a.out, &task, &frames)?;
    eprintln!("wrote {}", a.out.display());
    Ok(())
}

fn parse_plan_file(task: &Task, text: &str) -> Result<Plan> {
    use corral_core::math::Pose2;
    use corral_core::plan::{MotionMode, ObjectMotion, PlannedStep};
    use corral_core::scene::ObjectId;
    let v: serde_json::Value = serde_json::from_str(text)?;
    let Some(ms) = v.get("motions").and_then(|m| m.as_array()) else {
        bail!("field `motions` is missing")
    };
    let mut steps = Vec::new();
    for (k, m) in ms.iter().enumerate() {
        let id = m
            .get("object")
            .and_then(|o| o.as_u64())
            .with_context(|| format!("motions[{k}].object missing"))?;
        if task.index_of(ObjectId(id as u32)).is_none() {
            bail!("motions[{k}].object: no object {id} in task {}", task.name);
        }
        let wps: Vec<[f64; 3]> =
            serde_json::from_value(m.get("waypoints").cloned().unwrap_or_default())
                .with_context(|| format!("motions[{k}].waypoints: expected [[x, y, theta], …]"))?;
        if let Some(w) = wps.iter().find(|w| {
            !w.iter().all(|v| v.is_finite())
                || !task
                    .workspace
                    .contains_outer(corral_core::Vec2::new(w[0], w[1]))
        }) {
            bail!(
                "motions[{k}].waypoints: {w:?} is off the table of task {}",
                task.name
            );
        }
        let mode: MotionMode = m
            .get("mode")
            .cloned()
            .and_then(|x| serde_json::from_value(x).ok())
            .unwrap_or(MotionMode::Other);
        steps.push(PlannedStep {
            step: PlanStep::Motion(ObjectMotion {
                object: ObjectId(id as u32),
                waypoints: wps.into_iter().map(Pose2::from).collect(),
                mode,
            }),
            predicted: None,
        });
    }
    Ok(Plan { steps })
}

pub fn planners(a: PlannersArgs) -> Result<()> {
    let list = registry::planners();
    if a.json {
        let v: Vec<_> = list
            .iter()
            .map(|p| json!({"name": p.name, "description": p.description, "paper": p.paper, "params": (p.params)()}))
            .collect();
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else if a.markdown {
        for p in &list {
            println!("## `{}` — {}\n\n{}\n", p.name, p.paper, p.description);
            println!("| name | default | unit | range | meaning | source |\n| --- | --- | --- | --- | --- | --- |");
            for i in (p.params)() {
                println!(
                    "| `{}` | {} | {} | {} | {} | {} |",
                    i.name, i.default, i.unit, i.range, i.doc, i.source
                );
            }
            println!();
        }
    } else {
        for p in &list {
            println!("{:<10} {}  [{}]", p.name, p.description, p.paper);
            for i in (p.params)() {
                println!(
                    "    {:<28} {:>10} {:<14} {}",
                    i.name, i.default, i.unit, i.doc
                );
            }
        }
    }
    Ok(())
}
