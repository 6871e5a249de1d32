//! Following a path of small horizons with the policy (Alg. 6 lines 9–16).

use crate::actions::{execute_action, EeAction};
use crate::policy::Policy;
use corral_core::math::{symmetric_angle_diff, Pose2};
use corral_sim::{ExecutionWorld, Span, WorldParams};
use serde::{Deserialize, Serialize};

/// Parameters of [`follow_path`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FollowParams {
    /// Policy actions per waypoint (Alg. 6 "horizon"); a waypoint farther than the policy's
    /// grid gets one more action per centimetre of its distance.
    pub steps_per_horizon: u32,
    /// Alg. 6 ε: after a waypoint's actions the front object must be within this distance of
    /// it (m).
    pub epsilon: f64,
    /// The front object must end within this distance of the final pose (m).
    pub final_position_tolerance: f64,
    /// … and within this angle of it, modulo the shape's symmetry (rad).
    pub final_angle_tolerance: f64,
    /// Further actions at the last waypoint until the final tolerances hold.
    pub max_final_steps: u32,
    /// Before heading for a waypoint, a rear object whose centre has slid farther than this
    /// from the fence's centre line is recentred: the fence backs off 1 cm, slides under it
    /// and closes again (m; 0 turns this off). The policy aims each horizon at its own
    /// waypoint and does not keep the chain centred for the next ones: on a long path the
    /// rear object creeps along the fence until it slips off the grid.
    pub recentre_offset: f64,
    /// At the last waypoint, shorten a step that would carry the front object more than
    /// 3 mm past the final pose, and stop once it is more than 5 mm past it (a push cannot
    /// pull back); `false` acts as the policy says to the end.
    pub shorten_final_step: bool,
}

impl Default for FollowParams {
    /// 8 actions per waypoint, ε = 3 cm, final 1 cm and 10°, up to 30 final actions,
    /// recentring beyond 2 cm, the final step shortened.
    fn default() -> Self {
        Self {
            steps_per_horizon: 8,
            epsilon: 0.03,
            final_position_tolerance: 0.01,
            final_angle_tolerance: 10f64.to_radians(),
            max_final_steps: 30,
            recentre_offset: 0.02,
            shorten_final_step: true,
        }
    }
}

/// How following ended.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum FollowEnd {
    /// The front object is within the final tolerances of the last waypoint (as observed).
    Reached,
    /// After its actions the front object was farther than ε from `waypoint` (or, at the last
    /// waypoint, outside the final tolerances after `max_final_steps`).
    Diverged {
        /// Index into the path.
        waypoint: usize,
        /// Observed distance from the waypoint (m).
        error_m: f64,
    },
    /// The chain left the policy's grid (an object slipped off the fence or out of the
    /// chain) while heading for `waypoint`.
    Lost {
        /// Index into the path.
        waypoint: usize,
    },
    /// The policy's next action would have taken the end-effector where the guard of
    /// [`follow_path_guarded`] forbids (into a wall); it stopped before it, heading for
    /// `waypoint`.
    Blocked {
        /// Index into the path.
        waypoint: usize,
    },
    /// The pusher was not lowered.
    NotLowered,
    /// An arm's monitor stopped the pusher heading for `waypoint`
    /// ([`corral_sim::ExecutionWorld::arm_stop`]): the pusher is lifted, so following
    /// ends.
    Stopped {
        /// Index into the path.
        waypoint: usize,
    },
    /// The watch of [`follow_path_watched`] saw an object it guards moved (a placed object
    /// the chain ran into); following stopped before the next action, heading for
    /// `waypoint`.
    Disturbed {
        /// Index into the path.
        waypoint: usize,
        /// The object seen moved (its index in the state).
        object: usize,
    },
}

/// The outcome of [`follow_path`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FollowOutcome {
    /// How it ended.
    pub end: FollowEnd,
    /// End-effector poses after each action.
    pub ee_path: Vec<Pose2>,
    /// End-effector path length while pushing (m).
    pub push_travel_m: f64,
    /// Policy actions executed.
    pub actions: u32,
    /// Observed distance of the front object from the last waypoint it headed for (m).
    pub final_position_error_m: f64,
    /// Observed angle error (modulo symmetry) from that waypoint (rad).
    pub final_angle_error_rad: f64,
}

/// Frames averaged for the acceptance checks and for decisions near the final pose (a short
/// perception filter).
const CHECK_FRAMES: usize = 3;
/// Within this multiple of the final position tolerance, decisions use filtered observations.
const NEAR_FACTOR: f64 = 2.0;
/// How far the fence backs off to recentre under the rear object (cm).
const RECENTRE_BACK_CM: f64 = 1.0;
/// A waypoint's action budget grows by one action per this distance (m).
const STEP_ALLOWANCE_M: f64 = 0.01;

/// At the last waypoint, a front object farther than this past the final pose along the
/// pushing direction has overshot it (m).
const OVERSHOOT_M: f64 = 0.005;

/// The policy's action `a`, with `shorten` (at the last waypoint) its translation shortened
/// so that it does not carry the front object past the final pose: the policy's grid sees
/// the target only to 5 mm, and a 2 cm step toward a pose 1 cm ahead overshoots it (a chain
/// slides on, and a push cannot pull back). Turns are kept.
fn final_approach(a: EeAction, shorten: bool, ahead: f64) -> EeAction {
    if !shorten || a.forward <= 0.0 {
        return a;
    }
    let reach = ahead.max(0.0) + FINAL_SLACK_M;
    if a.forward <= reach {
        return a;
    }
    let s = reach / a.forward;
    EeAction {
        forward: a.forward * s,
        lateral: a.lateral * s,
        rotation: a.rotation,
    }
}

/// How far a shortened final step may reach beyond the final pose (m): the fence must
/// still close the chain's small gaps.
const FINAL_SLACK_M: f64 = 0.003;

fn errors(front: &Pose2, w: &Pose2, symmetry: u32) -> (f64, f64) {
    (
        front.position().dist(w.position()),
        symmetric_angle_diff(front.theta, w.theta, symmetry).abs(),
    )
}

/// The target the policy sees for waypoint `w`: `w` itself when it lies within the grid's
/// reach of the front object (in the end-effector frame), else the point that far toward it,
/// with the heading turned by the same fraction.
fn carrot(policy: &Policy, ee: &Pose2, front: &Pose2, w: &Pose2) -> Pose2 {
    let g = policy.grid();
    let reach = ((g.target_cells / 2) as f64 - 1.0).max(0.5) * g.target_step;
    let d = (w.position() - front.position()).rotated(-ee.theta);
    let m = d.x.abs().max(d.y.abs());
    if m <= reach {
        return *w;
    }
    let s = reach / m;
    let dth = symmetric_angle_diff(front.theta, w.theta, g.symmetry);
    Pose2::from_parts(
        front.position() + (w.position() - front.position()) * s,
        front.theta + s * dth,
    )
}

/// Alg. 6 lines 9–16 in any execution world (the noise-free planning model or Γ): the pusher
/// is already lowered at the docking pose behind `chain[0]`; for each waypoint of `path` (the
/// front object's poses π(t + 1/H), the last one its final pose) up to `steps_per_horizon`
/// policy actions from `world.observe()` — moving on as soon as the front object is within
/// the final position tolerance and twice the angle tolerance of an intermediate waypoint,
/// or has passed it (a push cannot pull back) — then fail if the front object is
/// farther than ε from the waypoint; at the last waypoint keep acting (up to
/// `max_final_steps`) until within the final tolerances.
///
/// `chain` holds object indices of the world's task (rear first, front last). Near the final
/// pose (within twice the final position tolerance) decisions and the acceptance check use a
/// short filtered observation (the mean of 3 frames). With the environment variable
/// `CORRAL_MDP_TRACE` set, every action is printed to stderr with its state cell.
pub fn follow_path(
    world: &mut ExecutionWorld,
    policy: &Policy,
    chain: &[usize],
    path: &[Pose2],
    params: &FollowParams,
) -> FollowOutcome {
    follow_path_guarded(world, policy, chain, path, params, &|_| true)
}

/// Poses checked along each action by the guard of [`follow_path_guarded`] (its end and
/// points between).
const GUARD_SAMPLES: u32 = 4;

/// Whether `allowed` holds at the guard's samples along action `a` from `ee`.
fn guard_allows(allowed: &dyn Fn(&Pose2) -> bool, a: &EeAction, ee: &Pose2) -> bool {
    (1..=GUARD_SAMPLES).all(|k| allowed(&a.pose_along(ee, f64::from(k) / f64::from(GUARD_SAMPLES))))
}

/// Executes `a` and records it in `out` (travel, action count, end-effector path).
fn act(world: &mut ExecutionWorld, out: &mut FollowOutcome, a: &EeAction) {
    out.push_travel_m += execute_action(world, a);
    out.actions += 1;
    out.ee_path.push(world.pusher_pose());
}

/// [`follow_path`] with a guard on the end-effector: before each action the poses along it
/// are checked, and following stops with [`FollowEnd::Blocked`] where `allowed` refuses one
/// (in the physics the end-effector passes through static obstacles; an arm does not).
pub fn follow_path_guarded(
    world: &mut ExecutionWorld,
    policy: &Policy,
    chain: &[usize],
    path: &[Pose2],
    params: &FollowParams,
    allowed: &dyn Fn(&Pose2) -> bool,
) -> FollowOutcome {
    follow_path_watched(world, policy, chain, path, params, allowed, &|_| None)
}

/// [`follow_path_guarded`] with a watch on the arrangement: the observation the policy
/// decides each action on is shown to `watch` first, and following stops with
/// [`FollowEnd::Disturbed`] where it names an object (in execution: a placed object that
/// the chain, pushed off the model's prediction, has started to shove). The watch sees the
/// observations the policy takes anyway, so a watch that names nothing leaves the run as
/// [`follow_path_guarded`]'s.
pub fn follow_path_watched(
    world: &mut ExecutionWorld,
    policy: &Policy,
    chain: &[usize],
    path: &[Pose2],
    params: &FollowParams,
    allowed: &dyn Fn(&Pose2) -> bool,
    watch: &dyn Fn(&corral_core::State) -> Option<usize>,
) -> FollowOutcome {
    let sym = policy.grid().symmetry;
    let mut out = FollowOutcome {
        end: FollowEnd::Reached,
        ee_path: Vec::new(),
        push_travel_m: 0.0,
        actions: 0,
        final_position_error_m: 0.0,
        final_angle_error_rad: 0.0,
    };
    if world.is_lifted() {
        out.end = FollowEnd::NotLowered;
        return out;
    }
    let n_obj = world.true_state().len();
    if chain.is_empty() || chain.len() > policy.max_chain() || chain.iter().any(|i| *i >= n_obj) {
        out.end = FollowEnd::Lost { waypoint: 0 };
        return out;
    }
    if path.is_empty() {
        return out;
    }
    let poses_of =
        |s: &corral_core::State| -> Vec<Pose2> { chain.iter().map(|i| s.poses[*i]).collect() };
    let tol = (
        params.final_position_tolerance,
        params.final_angle_tolerance,
    );
    let trace = std::env::var_os("CORRAL_MDP_TRACE").is_some();
    for (i, w) in path.iter().enumerate() {
        let last = i + 1 == path.len();
        let obs = world.observe();
        let front0 = *poses_of(&obs).last().expect("non-empty chain");
        let dist = front0.position().dist(w.position());
        let mut budget =
            params.steps_per_horizon + (dist / STEP_ALLOWANCE_M).ceil().min(1e4) as u32;
        if last {
            budget += params.max_final_steps;
        }
        let ee = world.pusher_pose();
        let chain_now = poses_of(&obs);
        let rear = *chain_now.first().expect("non-empty chain");
        let off = ee.relative(&rear).y;
        // only a chain the policy still sees on its grid (one off it is lost)
        let seen = || {
            let target = carrot(policy, &ee, &front0, w);
            policy.cell(&ee, &chain_now, &target).is_ok()
        };
        if params.recentre_offset > 0.0 && off.abs() > params.recentre_offset && seen() {
            let moves = [
                EeAction::cm_deg(-RECENTRE_BACK_CM, 0.0, 0.0),
                EeAction {
                    forward: 0.0,
                    lateral: off,
                    rotation: 0.0,
                },
                EeAction::cm_deg(RECENTRE_BACK_CM, 0.0, 0.0),
            ];
            for a in &moves {
                if !guard_allows(allowed, a, &world.pusher_pose()) {
                    break;
                }
                if trace {
                    eprintln!("  wp {i}: recentre {:.1} mm: {a:?}", off * 1e3);
                }
                act(world, &mut out, a);
                if world.arm_stop().is_some() {
                    break;
                }
            }
        }
        let shorten = last && params.shorten_final_step;
        let mut steps = 0;
        loop {
            let mut obs = world.observe();
            let ee = world.pusher_pose();
            let (mut pe, mut ae) = errors(poses_of(&obs).last().expect("non-empty chain"), w, sym);
            if let Some(object) = watch(&obs) {
                if trace {
                    eprintln!("  wp {i} step {steps}: object {object} moved, stopping");
                }
                out.final_position_error_m = pe;
                out.final_angle_error_rad = ae;
                out.end = FollowEnd::Disturbed {
                    waypoint: i,
                    object,
                };
                return out;
            }
            if last && pe <= NEAR_FACTOR * tol.0 {
                // near the end every decision counts: look longer
                obs = world.observe_filtered(CHECK_FRAMES);
                (pe, ae) = errors(poses_of(&obs).last().expect("non-empty chain"), w, sym);
            }
            let poses = poses_of(&obs);
            let front = *poses.last().expect("non-empty chain");
            // an intermediate waypoint is only a way point: its heading counts loosely, and
            // one the front object has already passed (a push cannot pull back) is done
            let within = if last {
                pe <= tol.0 && ae <= tol.1
            } else {
                let d = (w.position() - front.position()).rotated(-ee.theta);
                (pe <= tol.0 && ae <= 2.0 * tol.1) || (d.x < 0.0 && d.y.abs() <= tol.0)
            };
            if within {
                break;
            }
            if steps >= budget {
                break;
            }
            // how far ahead the final pose still lies along the pushing direction
            let ahead = (w.position() - front.position()).rotated(-ee.theta).x;
            if shorten && ahead < -OVERSHOOT_M {
                // the front object is past its final pose: a push cannot pull it back, and
                // more actions only disturb the chain for the re-docking that follows
                break;
            }
            let target = carrot(policy, &ee, &front, w);
            let a = match policy.action_index(&ee, &poses, &target) {
                Ok(a) => final_approach(policy.header().actions[a], shorten, ahead),
                Err(e) => {
                    if trace {
                        eprintln!("  wp {i}: off the policy's grid: {e:?}");
                    }
                    out.final_position_error_m = pe;
                    out.final_angle_error_rad = ae;
                    out.end = FollowEnd::Lost { waypoint: i };
                    return out;
                }
            };
            if !guard_allows(allowed, &a, &ee) {
                out.final_position_error_m = pe;
                out.final_angle_error_rad = ae;
                out.end = FollowEnd::Blocked { waypoint: i };
                return out;
            }
            if trace {
                let local: Vec<Pose2> = poses.iter().map(|p| ee.relative(p)).collect();
                eprintln!(
                    "  wp {i} step {steps}: err {:.1} mm {:.1}° cell {:?} action {a:?} chain in E {local:?}",
                    pe * 1e3,
                    ae.to_degrees(),
                    policy.cell(&ee, &poses, &target),
                );
            }
            act(world, &mut out, &a);
            steps += 1;
            if world.arm_stop().is_some() {
                out.final_position_error_m = pe;
                out.final_angle_error_rad = ae;
                out.end = FollowEnd::Stopped { waypoint: i };
                return out;
            }
        }
        let f = *poses_of(&world.observe_filtered(CHECK_FRAMES))
            .last()
            .expect("non-empty chain");
        let (pe, ae) = errors(&f, w, sym);
        out.final_position_error_m = pe;
        out.final_angle_error_rad = ae;
        if last {
            if !(pe <= tol.0 && ae <= tol.1) {
                out.end = FollowEnd::Diverged {
                    waypoint: i,
                    error_m: pe,
                };
            }
            return out;
        }
        if pe > params.epsilon {
            out.end = FollowEnd::Diverged {
                waypoint: i,
                error_m: pe,
            };
            return out;
        }
    }
    out
}

/// The noise-free planning model matching a policy: `base` with the fitted table friction,
/// contact-friction factor and mass factor (spans collapsed to the fitted values), zero
/// observation noise and no squeeze count.
pub fn model_world_params(policy: &Policy, base: &WorldParams) -> WorldParams {
    let f = &policy.header().fitted;
    WorldParams {
        table_friction: Span::new(f.table_friction, f.table_friction),
        contact_friction_scale: Span::new(f.contact_friction_scale, f.contact_friction_scale),
        mass_scale: Span::new(f.mass_scale, f.mass_scale),
        observation_sigma_position: 0.0,
        observation_sigma_angle: 0.0,
        count_squeezes: false,
        ..base.clone()
    }
}
