//! Turning plans into pictures: re-simulates each motion in Π (deterministic, so the frames
//! show exactly what was planned) and writes SVG, PNG or GIF by the file extension.

use anyhow::{bail, Context, Result};
use corral_core::plan::{Plan, PlanStep};
use corral_core::scene::State;
use corral_core::task::Task;
use corral_sim::{
    ObjectCentricModel, PhysicsParams, RapierObjectModel, RapierPushModel, Recording,
    RobotCentricModel,
};
use corral_viz::{Frame, RenderOptions};
use std::path::Path;

/// Frames of a plan: the start, intermediate states of every motion, and the end.
pub fn plan_frames(
    task: &Task,
    start: &State,
    plan: &Plan,
    physics: &PhysicsParams,
    max_frames: usize,
) -> Vec<Frame> {
    let model = RapierObjectModel::new(task, physics.clone());
    let push_model = RapierPushModel::new(task, physics.clone());
    let motions = (plan.motions() + plan.pushes()).max(1);
    // about `max_frames` in total, at least 2 per motion
    let per_motion = (max_frames / motions).clamp(2, 12) as u32;
    let mut frames = vec![Frame::new(start.clone()).with_caption(format!("{}  start", task.name))];
    let mut state = start.clone();
    let mut k = 0;
    let mut pushes = 0;
    for step in &plan.steps {
        // a robot push (the robot-centric planners): the pusher's path and the scene's
        // response in the robot-in-the-loop model
        if let PlanStep::Push(u) = &step.step {
            pushes += 1;
            let mut rec = Recording {
                every: 4,
                frames: Vec::new(),
            };
            let r = push_model.simulate_push(&state, u, Some(&mut rec));
            let path: Vec<_> = std::iter::once(u.start.position())
                .chain(u.path.iter().map(|w| w.position()))
                .collect();
            let active = u.object.and_then(|id| task.index_of(id));
            let stride = rec.frames.len().div_ceil(per_motion as usize).max(1);
            for s in rec.frames.into_iter().step_by(stride) {
                let mut f = Frame::new(s).with_caption(format!("push {pushes}/{}", plan.pushes()));
                f.active = active;
                f.path = path.clone();
                frames.push(f);
            }
            state = step.predicted.clone().unwrap_or(r.state);
            continue;
        }
        // a policy push (NRS): its end-effector path in the planner's model and the
        // arrangement it predicts
        if let PlanStep::PolicyPush(p) = &step.step {
            pushes += 1;
            let mut f = Frame::new(step.predicted.clone().unwrap_or_else(|| state.clone()))
                .with_caption(format!(
                    "push {pushes}/{}  chain {:?}",
                    plan.pushes(),
                    p.chain.iter().map(|o| o.0).collect::<Vec<_>>()
                ));
            f.active = p.chain.last().and_then(|id| task.index_of(*id));
            f.path = p
                .transit
                .iter()
                .chain(&p.ee_path)
                .map(|w| w.position())
                .collect();
            frames.push(f);
            if let Some(s) = &step.predicted {
                state = s.clone();
            }
            continue;
        }
        let PlanStep::Motion(m) = &step.step else {
            continue;
        };
        let Some(i) = task.index_of(m.object) else {
            continue;
        };
        k += 1;
        // a rough step count for the motion, to spread frames evenly over it
        let mut len = 0.0;
        let mut prev = state.poses[i].position();
        for w in &m.waypoints {
            len += prev.dist(w.position());
            prev = w.position();
        }
        let est_steps = ((len / physics.drive_speed) / physics.dt).ceil() as u32 + 4;
        let mut rec = Recording {
            every: (est_steps / per_motion).max(1),
            frames: Vec::new(),
        };
        let r = model.simulate(&state, i, &m.waypoints, Some(&mut rec));
        let path: Vec<_> = std::iter::once(state.poses[i].position())
            .chain(m.waypoints.iter().map(|w| w.position()))
            .collect();
        for s in rec.frames {
            let mut f = Frame::new(s).with_caption(format!(
                "motion {k}/{}  object {}  {:?}",
                plan.motions(),
                m.object,
                m.mode
            ));
            f.active = Some(i);
            f.path = path.clone();
            frames.push(f);
        }
        state = step.predicted.clone().unwrap_or(r.state);
    }
    let report = task.goal.report(task, &state);
    let actions = if plan.pushes() > 0 {
        format!("{} pushes", plan.pushes())
    } else {
        format!("{} motions", plan.motions())
    };
    frames.push(Frame::new(state).with_caption(format!(
        "end  {actions}  {}/{} at goal{}",
        report.objects_at_goal(),
        task.len(),
        if report.satisfied {
            "  goal reached"
        } else {
            ""
        }
    )));
    frames
}

/// Writes a picture by extension: `.gif` animates the frames, `.svg`/`.png` show the last.
pub fn write_picture(path: &Path, task: &Task, frames: &[Frame]) -> Result<()> {
    // an arm's base stands off the table: the view takes in every point an arm reaches
    let include = frames
        .iter()
        .filter_map(|f| f.arm.as_ref())
        .flat_map(|a| a.points.iter().copied())
        .collect();
    let opts = RenderOptions {
        title: Some(task.name.clone()),
        include,
        ..RenderOptions::default()
    };
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let Some(last) = frames.last() else {
        bail!("nothing to render")
    };
    match ext.as_str() {
        "gif" => corral_viz::write_gif_file(path, task, frames, &opts, 8),
        "svg" => corral_viz::write_svg_file(path, task, last, &opts),
        "png" => corral_viz::write_png_file(path, task, last, &opts),
        _ => bail!(
            "{}: unknown picture format `.{ext}`; use .svg, .png or .gif",
            path.display()
        ),
    }
    .with_context(|| format!("rendering {}", path.display()))
}

/// A 30-character progress bar of `done` out of `total`, e.g. `[#######-----…]`.
pub fn progress_bar(done: usize, total: usize) -> String {
    let filled = (done * 30 / total.max(1)).min(30);
    format!("[{}{}]", "#".repeat(filled), "-".repeat(30 - filled))
}
