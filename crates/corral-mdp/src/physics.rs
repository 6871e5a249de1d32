//! Rollouts in a small execution world holding only the chain and the fence.

use crate::actions::{execute_action, EeAction};
use crate::{MdpError, TrainSetup};
use corral_core::math::Pose2;
use corral_core::scene::State;
use corral_core::task::{Task, TaskSpec};
use corral_sim::{ExecutionWorld, Span, WorldParams};

/// A task with `m` copies of the setup's object on an empty 2 m table and the setup's pusher.
pub(crate) fn chain_task(setup: &TrainSetup, m: usize) -> Result<Task, MdpError> {
    let mut toml = String::from(
        "name = \"mdp/chain\"\n[workspace]\nsize = [2.0, 2.0]\n[[classes]]\nname = \"o\"\n",
    );
    for k in 0..m {
        toml.push_str(&format!(
            "[[objects]]\nid = {k}\nclass = \"o\"\nshape = {{ type = \"box\", size = [0.01, 0.01] }}\npose = [{}, 0.0, 0.0]\n",
            k as f64 * 0.1
        ));
    }
    toml.push_str(
        "[[goal.regions]]\nclass = \"o\"\ncircles = [{ center = [0.0, 0.0], radius = 0.9 }]\n",
    );
    let spec = TaskSpec::from_toml(&toml, "mdp").map_err(|e| MdpError::InvalidSetup {
        field: "task".into(),
        message: e.to_string(),
    })?;
    let mut task = spec.validate(None).map_err(|e| MdpError::InvalidSetup {
        field: "task".into(),
        message: e.to_string(),
    })?;
    for o in &mut task.objects {
        o.shape = corral_core::scene::Shape::new(setup.object.parts.clone(), setup.object.symmetry);
        o.mass = setup.mass;
        o.friction = setup.friction;
    }
    task.pusher = setup.pusher;
    Ok(task)
}

/// Material values of a training model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Material {
    pub(crate) table_friction: f64,
    pub(crate) contact_friction_scale: f64,
    pub(crate) mass_scale: f64,
}

/// World parameters with the spans at `m` ± `noise` (relative) and exact observations.
pub(crate) fn model_params(base: &WorldParams, m: &Material, noise: f64) -> WorldParams {
    let span = |v: f64| Span::new(v * (1.0 - noise), v * (1.0 + noise));
    WorldParams {
        table_friction: span(m.table_friction),
        contact_friction_scale: span(m.contact_friction_scale),
        mass_scale: span(m.mass_scale),
        observation_sigma_position: 0.0,
        observation_sigma_angle: 0.0,
        count_squeezes: false,
        ..base.clone()
    }
}

/// The outcome of a rollout: the chain and the end-effector at the end, in the start frame
/// of the end-effector (the world frame here: the fence starts at the origin).
pub(crate) struct Outcome {
    pub(crate) chain: Vec<Pose2>,
    pub(crate) ee: Pose2,
}

/// Runs `actions` from `chain` (in the fence's start frame, fence at the origin) in a fresh
/// world; `observe` reads noisy observations instead of the true poses. `None` when the
/// fence cannot be lowered.
pub(crate) fn rollout(
    task: &Task,
    params: &WorldParams,
    seed: u64,
    chain: &[Pose2],
    actions: &[EeAction],
    observe: bool,
) -> Option<Outcome> {
    let mut w = ExecutionWorld::new(task, &State::new(chain.to_vec()), params.clone(), seed);
    w.transit_to(Pose2::default());
    w.lower().ok()?;
    for a in actions {
        execute_action(&mut w, a);
    }
    let s = if observe { w.observe() } else { w.true_state() };
    Some(Outcome {
        chain: s.poses,
        ee: w.pusher_pose(),
    })
}
