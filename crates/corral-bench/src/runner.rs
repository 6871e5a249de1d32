//! Runs trials: one closed-loop run per trial, in parallel on a rayon pool (every worker
//! builds its own worlds), each under a wall-clock limit, a panic recorded as a crash, every
//! result written to the database the moment it arrives so an interrupted bench resumes.

use crate::db::{Experiment, ResultsDb, TrialRecord};
use crate::suite::{Arrangement, Suite, TrialSpec, TrialWorld};
use crate::BenchError;
use corral_core::task::Task;
use corral_exec::{run_closed_loop, MotionRecord, RunObserver, RunSetup};
use std::cell::RefCell;
use std::collections::BTreeMap;
use std::panic::{self, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, OnceLock};
use std::time::{Duration, Instant};

/// Progress hooks of a bench (no-op defaults; `()` observes nothing).
pub trait BenchObserver {
    /// Work is known: `total` trials to run now, `skipped` already in the database.
    fn started(&mut self, _total: usize, _skipped: usize) {}
    /// A trial finished (`done` of `total` so far in this invocation).
    fn finished(&mut self, _record: &TrialRecord, _done: usize, _total: usize) {}
}

impl BenchObserver for () {}

/// What a bench invocation did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct BenchSummary {
    /// Trials run now.
    pub ran: usize,
    /// Trials skipped because the database had them.
    pub skipped: usize,
    /// Successful trials among those run.
    pub successes: usize,
    /// Trials that panicked.
    pub crashes: usize,
    /// Trials stopped by their wall-clock limit.
    pub timeouts: usize,
}

thread_local! {
    /// Set while a trial runs on this thread: the panic hook records the message here
    /// instead of printing it.
    static TRIAL_PANIC: RefCell<Option<Option<String>>> = const { RefCell::new(None) };
}

/// Installs (once) a panic hook that captures panics of trials with their location and
/// hands every other panic to the previous hook.
fn install_panic_hook() {
    static ONCE: OnceLock<()> = OnceLock::new();
    ONCE.get_or_init(|| {
        let previous = panic::take_hook();
        panic::set_hook(Box::new(move |info| {
            let captured = TRIAL_PANIC.with(|slot| {
                let mut slot = slot.borrow_mut();
                match slot.as_mut() {
                    Some(msg) => {
                        *msg = Some(info.to_string());
                        true
                    }
                    None => false,
                }
            });
            if !captured {
                previous(info);
            }
        }));
    });
}

/// Runs `f` and turns a panic into `Err(message)`.
pub fn catch_trial<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    install_panic_hook();
    TRIAL_PANIC.with(|s| *s.borrow_mut() = Some(None));
    let out = panic::catch_unwind(AssertUnwindSafe(f));
    let captured = TRIAL_PANIC.with(|s| s.borrow_mut().take()).flatten();
    out.map_err(|payload| {
        captured.unwrap_or_else(|| {
            payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "panic with a non-string payload".into())
        })
    })
}

/// A trial's identity and budgets, every metric unset, status `status`.
fn blank_record(spec: &TrialSpec, status: &str, wall: f64) -> TrialRecord {
    TrialRecord {
        suite: spec.suite.clone(),
        task: spec.task.task.clone(),
        config: spec.config.name.clone(),
        planner: spec.config.planner.clone(),
        trial: spec.trial,
        seed: spec.seed,
        arrangement: spec.task.arrangement.as_str().into(),
        success: false,
        status: status.into(),
        planning_budget_s: spec.task.planning_budget_s,
        execution_budget_s: spec.task.execution_budget_s,
        planning_time_s: None,
        planning_time_per_action_s: None,
        execution_time_s: None,
        actions: None,
        pushes: None,
        travel_m: None,
        objects_at_goal: None,
        objects: None,
        cycles: None,
        model_gap_m: None,
        final_heuristic: None,
        wall_time_s: wall,
        crash_message: None,
        at_goal_series: Vec::new(),
        model_success: None,
        goal_pose_objects: None,
        placed_position_2cm: None,
        placed_rotation_15deg: None,
        placed_1cm_10deg: None,
        push_travel_m: None,
        transit_m: None,
        jams: None,
        squeezes: None,
        transit_bumps: None,
        peak_force_n: None,
    }
}

/// How many `[position error m, rotation error rad]` pairs are within both `position_m` and
/// `rotation_rad` (a bound of infinity ignores that error).
pub fn placed_within(errors: &[[f64; 2]], position_m: f64, rotation_rad: f64) -> u64 {
    errors
        .iter()
        .filter(|[p, r]| p.abs() <= position_m && r.abs() <= rotation_rad)
        .count() as u64
}

/// Paper 000's placement counts of a run's goal-pose errors: (objects with a goal pose,
/// within 2 cm, within 15°, within 1 cm and 10°); all `None` when no object has a goal pose.
pub fn placement_counts(
    errors: &[[f64; 2]],
) -> (Option<u64>, Option<u64>, Option<u64>, Option<u64>) {
    use crate::paper::nrs::*;
    if errors.is_empty() {
        return (None, None, None, None);
    }
    (
        Some(errors.len() as u64),
        Some(placed_within(errors, TABLE1_POSITION_M, f64::INFINITY)),
        Some(placed_within(errors, f64::INFINITY, TABLE1_ROTATION_RAD)),
        Some(placed_within(errors, SIM_POSITION_M, SIM_ROTATION_RAD)),
    )
}

/// A record for a trial that produced no run (a crash or a setup error).
pub fn failed_record(spec: &TrialSpec, status: &str, message: String, wall: f64) -> TrialRecord {
    TrialRecord {
        crash_message: Some(message),
        ..blank_record(spec, status, wall)
    }
}

/// Loads a trial's task: a fresh arrangement from the trial seed, or the file's own.
pub fn load_task(spec: &TrialSpec) -> Result<Task, String> {
    let seed = match spec.task.arrangement {
        Arrangement::PerTrial | Arrangement::PerScene => Some(spec.seed),
        Arrangement::Fixed => None,
    };
    let mut task = Task::load(&spec.task.task, seed).map_err(|e| e.to_string())?;
    task.apply_options(&spec.config.overrides)
        .map_err(|e| e.to_string())?;
    Ok(task)
}

struct Deadline(Instant);

impl RunObserver for Deadline {
    fn motion_executed(&mut self, _record: &MotionRecord, _task: &Task) {}
    fn deadline(&self) -> Option<Instant> {
        Some(self.0)
    }
}

/// Runs one trial closed loop in Γ (no panic catching; see [`run_trial`]).
pub fn run_trial_uncaught(spec: &TrialSpec) -> TrialRecord {
    let t0 = Instant::now();
    let task = match load_task(spec) {
        Ok(t) => t,
        Err(e) => return failed_record(spec, "error", e, t0.elapsed().as_secs_f64()),
    };
    let mut setup = match RunSetup::new(&spec.config.planner, &task, &spec.config.overrides) {
        Ok(s) => s,
        Err(e) => return failed_record(spec, "error", e.to_string(), t0.elapsed().as_secs_f64()),
    };
    if let Some(e) = spec.task.execution_budget_s {
        setup.params.exec.max_execution_s = e;
    }
    let budget = spec
        .task
        .planning_budget_s
        .or(task.budget_s)
        .unwrap_or(30.0);
    let deadline = t0 + Duration::from_secs_f64(spec.timeout_s.clamp(0.0, 1e7));
    if spec.config.world == TrialWorld::Model {
        return run_in_model(spec, &task, setup.planner.as_mut(), budget, t0);
    }
    let run = run_closed_loop(
        setup.planner.as_mut(),
        &task,
        spec.seed,
        budget,
        &setup.params,
        &mut Deadline(deadline),
    );
    let r = &run.report;
    let n = task.len().max(1) as f64;
    let start_share = task.goal.report(&task, &task.initial).objects_at_goal() as f64 / n;
    let mut series = vec![(0.0, start_share)];
    series.extend(r.at_goal_over_time.iter().copied());
    let status = serde_json::to_value(r.stop)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_else(|| format!("{:?}", r.stop));
    let (goal_poses, within_2cm, within_15deg, within_1cm_10deg) =
        placement_counts(&r.goal_pose_errors);
    TrialRecord {
        success: r.success && r.stop == corral_exec::StopReason::Goal,
        planning_budget_s: Some(budget),
        execution_budget_s: Some(setup.params.exec.max_execution_s),
        planning_time_s: Some(r.planning_time_s),
        planning_time_per_action_s: Some(r.planning_time_per_action_s),
        execution_time_s: Some(r.execution_time_s),
        // a planner's actions: object-centric motions, or robot pushes it planned itself
        actions: Some(r.motions + r.robot_pushes),
        pushes: Some(r.pushes),
        travel_m: Some(r.travel_m),
        objects_at_goal: Some(r.objects_at_goal as u64),
        objects: Some(r.objects as u64),
        cycles: Some(r.cycles),
        model_gap_m: Some(r.model_gap_m),
        final_heuristic: Some(r.final_heuristic),
        at_goal_series: series,
        model_success: Some(r.model_success),
        goal_pose_objects: goal_poses,
        placed_position_2cm: within_2cm,
        placed_rotation_15deg: within_15deg,
        placed_1cm_10deg: within_1cm_10deg,
        push_travel_m: Some(r.push_travel_m),
        transit_m: Some(r.transit_m),
        jams: Some(r.jams),
        squeezes: Some(r.squeezes),
        transit_bumps: Some(r.transit_bumps),
        peak_force_n: Some(r.peak_force_n),
        ..blank_record(spec, &status, t0.elapsed().as_secs_f64())
    }
}

/// An open-loop trial: the planner's model stands in for the world (`corral plan`'s loop),
/// success is the goal in the model's final arrangement, actions are the plan's steps. The
/// closed-loop metrics (model success, placement counts, push / transit split) stay unset.
fn run_in_model(
    spec: &TrialSpec,
    task: &Task,
    planner: &mut dyn corral_core::planner::Planner,
    budget_s: f64,
    t0: Instant,
) -> TrialRecord {
    use corral_core::plan::PlanStep;
    let remaining = (spec.timeout_s - t0.elapsed().as_secs_f64()).max(0.0);
    let budget = corral_core::planner::Budget::seconds(budget_s.min(remaining));
    let run = corral_plan::plan_in_model(planner, task, &task.initial, spec.seed, &budget, &mut ());
    let pushes = run.plan.pushes() as u64;
    let travel = run.plan.travel();
    let actions = run
        .plan
        .steps
        .iter()
        .filter(|s| !matches!(s.step, PlanStep::Transit(_)))
        .count() as u64;
    let n = task.len().max(1) as f64;
    let share =
        |s: &corral_core::scene::State| task.goal.report(task, s).objects_at_goal() as f64 / n;
    let status = serde_json::to_value(run.status)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_else(|| format!("{:?}", run.status));
    let status = if run.goal_reached {
        "goal".to_string()
    } else {
        status
    };
    TrialRecord {
        success: run.goal_reached,
        planning_budget_s: Some(budget_s),
        execution_budget_s: None,
        planning_time_s: Some(run.planning_time_s),
        planning_time_per_action_s: Some(if actions > 0 {
            run.planning_time_s / actions as f64
        } else {
            run.planning_time_s
        }),
        actions: Some(actions),
        pushes: Some(pushes),
        travel_m: (pushes > 0).then_some(travel),
        objects_at_goal: Some(task.goal.report(task, &run.final_state).objects_at_goal() as u64),
        objects: Some(task.len() as u64),
        cycles: Some(run.cycles),
        final_heuristic: Some(run.heuristic),
        // no robot time in the model: the series is indexed by action instead (t = k)
        at_goal_series: std::iter::once((0.0, share(&task.initial)))
            .chain(
                run.plan
                    .steps
                    .iter()
                    .enumerate()
                    .filter_map(|(k, s)| s.predicted.as_ref().map(|p| ((k + 1) as f64, share(p)))),
            )
            .collect(),
        ..blank_record(spec, &status, t0.elapsed().as_secs_f64())
    }
}

/// Runs one trial; a panic becomes a `crash` record with the panic's message and location.
pub fn run_trial(spec: &TrialSpec) -> TrialRecord {
    let t0 = Instant::now();
    catch_trial(|| run_trial_uncaught(spec))
        .unwrap_or_else(|msg| failed_record(spec, "crash", msg, t0.elapsed().as_secs_f64()))
}

/// Runs `specs` on `jobs` worker threads with `trial` (normally [`run_trial`]), handing each
/// record to `sink` on the calling thread as soon as it is done. Panics inside `trial` are
/// caught and reported as crashes; the other trials go on.
pub fn execute<F, S>(
    specs: &[TrialSpec],
    jobs: usize,
    trial: F,
    mut sink: S,
) -> Result<(), BenchError>
where
    F: Fn(&TrialSpec) -> TrialRecord + Sync,
    S: FnMut(TrialRecord) -> Result<(), BenchError>,
{
    use rayon::prelude::*;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .thread_name(|k| format!("corral-bench-{k}"))
        .build()
        .map_err(|e| BenchError::Threads {
            message: format!("cannot start {jobs} worker threads: {e}"),
        })?;
    let (tx, rx) = mpsc::channel::<TrialRecord>();
    let stop = AtomicBool::new(false);
    std::thread::scope(|scope| {
        let trial = &trial;
        let stop = &stop;
        scope.spawn(move || {
            pool.install(|| {
                specs
                    .par_iter()
                    .with_max_len(1)
                    .for_each_with(tx, |tx, spec| {
                        if stop.load(Ordering::Relaxed) {
                            return;
                        }
                        let t0 = Instant::now();
                        let rec = catch_trial(|| trial(spec)).unwrap_or_else(|msg| {
                            failed_record(spec, "crash", msg, t0.elapsed().as_secs_f64())
                        });
                        // the receiver is gone only after a database error: start no more trials
                        if tx.send(rec).is_err() {
                            stop.store(true, Ordering::Relaxed);
                        }
                    });
            });
        });
        for rec in rx {
            // returning drops the receiver, which stops the workers after their current trial
            sink(rec)?;
        }
        Ok(())
    })
}

/// Refuses to resume into a database whose stored trials of the same cells ran under other
/// planning or execution budgets (e.g. an earlier `--budget`): their results would mix.
fn check_budgets(specs: &[TrialSpec], done: &crate::db::StoredBudgets) -> Result<(), BenchError> {
    let mut task_budget: BTreeMap<String, Option<f64>> = BTreeMap::new();
    for spec in specs {
        let Some(&(stored_plan, stored_exec)) = done.get(&spec.key()) else {
            continue;
        };
        let file_budget = *task_budget
            .entry(spec.task.task.clone())
            .or_insert_with(|| {
                Task::load(&spec.task.task, None)
                    .ok()
                    .and_then(|t| t.budget_s)
            });
        let want_plan = spec.task.planning_budget_s.or(file_budget).unwrap_or(30.0);
        let differs = |a: Option<f64>, b: Option<f64>| match (a, b) {
            (Some(a), Some(b)) => (a - b).abs() > 1e-9 * a.abs().max(1.0),
            _ => false,
        };
        let which = if differs(stored_plan, Some(want_plan)) {
            Some(("planning", stored_plan, Some(want_plan)))
        } else if differs(stored_exec, spec.task.execution_budget_s) {
            Some(("execution", stored_exec, spec.task.execution_budget_s))
        } else {
            None
        };
        if let Some((kind, stored, wanted)) = which {
            return Err(BenchError::Cell {
                task: spec.task.task.clone(),
                config: spec.config.name.clone(),
                message: format!(
                    "trial {} is already in the database with a {kind} budget of {} s, this run \
                     asks for {} s; results of different budgets would mix in one cell: use \
                     another --db, or the same budget",
                    spec.trial,
                    stored.unwrap_or_default(),
                    wanted.unwrap_or_default()
                ),
            });
        }
    }
    Ok(())
}

/// Runs a suite's `specs` into `db`: records the experiment, skips trials the database
/// already has (resume), runs the rest on `jobs` threads and stores each result at once.
/// `parameters` is the invocation's JSON for the experiments table.
pub fn run_bench(
    suite: &Suite,
    specs: Vec<TrialSpec>,
    jobs: usize,
    db: &ResultsDb,
    parameters: &str,
    observer: &mut dyn BenchObserver,
) -> Result<BenchSummary, BenchError> {
    let done = db.done_budgets(&suite.name)?;
    check_budgets(&specs, &done)?;
    let total_specs = specs.len();
    let todo: Vec<TrialSpec> = specs
        .into_iter()
        .filter(|s| !done.contains_key(&s.key()))
        .collect();
    let mut summary = BenchSummary {
        skipped: total_specs - todo.len(),
        ..Default::default()
    };
    // every configuration is checked (and its resolved parameters recorded) before any
    // trial runs, so a typo fails at once instead of as N error rows
    let mut config_ids = BTreeMap::new();
    for spec in &todo {
        if config_ids.contains_key(&spec.config.name) {
            continue;
        }
        let planner_overrides: Vec<String> = spec
            .config
            .overrides
            .iter()
            .filter(|o| {
                !o.split_once('=').is_some_and(|(k, _)| {
                    corral_exec::RunParams::is_run_param(k.trim())
                        || k.trim().starts_with(corral_core::task::TASK_OPTION_PREFIX)
                })
            })
            .cloned()
            .collect();
        let cell_err = |message: String| BenchError::Cell {
            task: spec.task.task.clone(),
            config: spec.config.name.clone(),
            message,
        };
        let task = load_task(spec).map_err(cell_err)?;
        RunSetup::new(&spec.config.planner, &task, &spec.config.overrides)
            .map_err(|e| cell_err(e.to_string()))?;
        let resolved =
            corral_plan::registry::resolved_params(&spec.config.planner, &planner_overrides)
                .map_err(|e| cell_err(e.to_string()))?
                .into_iter()
                .collect::<BTreeMap<_, _>>();
        let id = db.config_id(
            &spec.config.name,
            &spec.config.planner,
            &serde_json::to_string(&spec.config.overrides).unwrap_or_default(),
            &serde_json::to_string(&resolved).unwrap_or_default(),
        )?;
        config_ids.insert(spec.config.name.clone(), id);
    }
    observer.started(todo.len(), summary.skipped);
    if todo.is_empty() {
        return Ok(summary);
    }
    let experiment = Experiment {
        id: 0,
        suite: suite.name.clone(),
        version: env!("CARGO_PKG_VERSION").into(),
        git_commit: crate::meta::git_commit(),
        host: crate::meta::host(),
        cpu: crate::meta::cpu(),
        threads: jobs as u32,
        date: crate::meta::now_utc(),
        parameters: parameters.to_string(),
    };
    let exp_id = db.insert_experiment(&experiment)?;
    let total = todo.len();
    execute(&todo, jobs, run_trial, |rec| {
        let config_id = config_ids.get(&rec.config).copied().unwrap_or_default();
        db.insert_trial(exp_id, config_id, &rec)?;
        summary.ran += 1;
        summary.successes += rec.success as usize;
        summary.crashes += (rec.status == "crash") as usize;
        summary.timeouts += (rec.status == "deadline") as usize;
        observer.finished(&rec, summary.ran, total);
        Ok(())
    })?;
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::suite::{builtin, trial_specs};

    fn specs(n: u32) -> Vec<TrialSpec> {
        trial_specs(&builtin("smoke").unwrap(), n, None, None, None)
    }

    #[test]
    fn a_panicking_trial_is_recorded_as_a_crash_and_the_rest_go_on() {
        let specs = specs(4);
        let mut got = Vec::new();
        execute(
            &specs,
            2,
            |s| {
                if s.trial == 2 {
                    panic!("injected failure in trial {}", s.trial);
                }
                failed_record(s, "goal", "ok".into(), 0.0)
            },
            |r| {
                got.push(r);
                Ok(())
            },
        )
        .unwrap();
        assert_eq!(got.len(), specs.len());
        let crashes: Vec<&TrialRecord> = got.iter().filter(|r| r.status == "crash").collect();
        assert_eq!(crashes.len(), 2, "one per configuration");
        for c in crashes {
            assert_eq!(c.trial, 2);
            let msg = c.crash_message.as_deref().unwrap();
            assert!(msg.contains("injected failure in trial 2"), "{msg}");
            assert!(msg.contains("runner.rs"), "location kept: {msg}");
        }
    }

    #[test]
    fn a_sink_error_stops_the_sweep_instead_of_running_it_all() {
        let specs = specs(50);
        let ran = std::sync::atomic::AtomicUsize::new(0);
        let mut seen = 0;
        let out = execute(
            &specs,
            2,
            |s| {
                ran.fetch_add(1, Ordering::Relaxed);
                std::thread::sleep(std::time::Duration::from_millis(2));
                failed_record(s, "goal", String::new(), 0.0)
            },
            |_| {
                seen += 1;
                if seen == 3 {
                    Err(BenchError::Threads {
                        message: "disk full".into(),
                    })
                } else {
                    Ok(())
                }
            },
        );
        assert!(matches!(out, Err(BenchError::Threads { .. })));
        let ran = ran.load(Ordering::Relaxed);
        assert!(
            ran < specs.len() / 2,
            "{ran} of {} trials ran after the error",
            specs.len()
        );
    }

    #[test]
    fn panics_outside_trials_still_reach_the_previous_hook() {
        install_panic_hook();
        // outside catch_trial the slot is None, so the hook does not swallow the message
        TRIAL_PANIC.with(|s| assert!(s.borrow().is_none()));
        let r = catch_trial(|| 7);
        assert_eq!(r, Ok(7));
        TRIAL_PANIC.with(|s| assert!(s.borrow().is_none()));
    }

    #[test]
    fn a_trial_past_its_wall_clock_limit_stops_with_deadline() {
        let mut spec = specs(1).remove(0);
        spec.timeout_s = 0.0;
        let r = run_trial(&spec);
        assert_eq!(r.status, "deadline", "{r:?}");
        assert!(!r.success);
        assert!(r.wall_time_s < 5.0);
    }

    #[test]
    fn placements_count_objects_within_the_papers_thresholds() {
        let deg = std::f64::consts::PI / 180.0;
        let e = [
            [0.005, 5.0 * deg],  // within everything
            [0.015, 5.0 * deg],  // 2 cm and 15°, not 1 cm
            [0.019, 12.0 * deg], // 2 cm and 15°, neither 1 cm nor 10°
            [0.03, 1.0 * deg],   // rotation only
            [0.008, 20.0 * deg], // position only
        ];
        assert_eq!(placement_counts(&e), (Some(5), Some(4), Some(4), Some(1)));
        assert_eq!(placement_counts(&[]), (None, None, None, None));
        assert_eq!(placed_within(&e, 0.02, 10.0 * deg), 2);
    }

    #[test]
    fn a_bad_task_is_an_error_row_not_a_crash() {
        let mut spec = specs(1).remove(0);
        spec.task.task = "no/such-task".into();
        let r = run_trial(&spec);
        assert_eq!(r.status, "error");
        assert!(r.crash_message.unwrap().contains("no/such-task"));
    }
}
