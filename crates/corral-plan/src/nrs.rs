//! NRS: the nested rearrangement search of Song and Boularias, "Object Rearrangement with
//! Nested Nonprehensile Manipulation Actions" (paper 000, Alg. 1–6), with its variants
//! `mono-nrs` and `krrt` (Sec. V-A).
//!
//! NRS plans open-loop in its model — the execution world with the pushing policy's fitted
//! friction and mass and exact observations — and every push in it is a policy push: the
//! end-effector docks behind a chain of objects and the MDP policy of Sec. IV-C drives it so
//! that the chain's front object follows an RRT* path ([`crate::paths`]).
//!
//! * **NRS** (Alg. 1) is a depth-first search with backtracking over subsets P of the objects
//!   not yet placed, each with its orders (Alg. 2, NLC). Placed objects are obstacles for
//!   the object paths and must stay where they are. An object that some push leaves at its
//!   goal counts as placed (paper 000 Sec. V-C: accidental placements). The search ends with
//!   the TRANSIT to the home pose q_F.
//! * **Bounding the powerset.** Chains are at most `max_chain` = 2 objects long (Sec. IV-B),
//!   so the subsets are the pairs and the singletons. Each level tries at most
//!   `max_branching` of them before it backtracks: the ordered pairs whose **expected
//!   saving** exceeds `min_saving` (up to half the branching), then the singletons.
//!   - The expected saving of the pair (rear b, front a) is the end-effector travel of two
//!     single pushes less that of the nested one, on straight lines:
//!     |b − g_b| + |g_a − b| − 2·d(b, a→g_a) − |g_a − g_b|.
//!     So pairs whose rear object lies near the front object's pushing path and whose goals
//!     are close come first; ordering singletons first would make NRS mono-NRS.
//!   - A pair is not tried when its rear object lies ahead on the front one's way, when
//!     the rear's goal lies behind where the chain leaves it (more than 5 cm off, and more
//!     than about 10° past sideways from the chain's arrival axis: nothing can push it back
//!     from against the placed front object), or when the chain would have to turn more
//!     than `max_chain_turn_deg` (the chain is lined up along the front object's body axis
//!     nearest its way, and that same axis must lead at the goal).
//!   - Singletons come by the distance of their goal to the nearest static obstacle (a bin
//!     is packed from its walls inward, Sec. IV-A), then by their distance from the
//!     end-effector; in a packed layout, by the distance of their goal from the robot's
//!     home, farthest first.
//!   - In a packed layout, pairs and singletons that keep every slot open come before the
//!     others (a stable reordering of each list): a candidate shuts a slot in when its own
//!     goal slot lies between two filled goal neighbours, or when it leaves an empty slot
//!     that meets filled ones on two opposite sides along its row (its row filled at both
//!     ends before its middle). The last object into such a slot has to go in square with
//!     a few millimetres to spare on either side, which the object paths rarely find.
//!   - In a packed layout, a candidate that encloses an empty slot is not tried at all: a
//!     slot is enclosed when a placed goal neighbour lies on each of its open sides, the
//!     sides of its goal pose from which an object can be pushed in at all (one slot width
//!     out that way, the object is clear of the walls and the fence behind it within the
//!     reachable region). A tabletop grid's far column cannot be entered from beyond it,
//!     so its middle slot is enclosed by its two column neighbours and the slot in front.
//!     A side is closed too where a placed object stands in the way of the fence on the
//!     last centimetres of a push in (4 cm out, at the fence's lateral offsets that the
//!     object paths ask for there): the 12 cm fence is wider than the grid's 7.5 cm slot
//!     pitch, so a far slot cannot be filled from the front once a near slot diagonal to
//!     it is.
//! * **Restarts with cutoffs** (corral's): the search starts over with fresh random draws
//!   (docking headings, RRT* paths) when its tree fails, up to `max_restarts` times, and
//!   also when `restart_cutoff` · 2^run candidates failed in a run; the last run has
//!   no cutoff. Without cutoffs one object whose push fails from every
//!   docking pose of a draw makes the search try every order of the objects placed before
//!   it. A replanning call (a loop's cycle after the first) restarts at most
//!   `replan_restarts` times: with the first call's count, a replan that finds no full
//!   plan keeps drawing for the rest of the budget while the loop could act on its partial
//!   plan and plan again from there.
//! * **NESTED-PUSH** (Alg. 3):
//!   1. The front object's path π_main is found by PUSH alone (line 5).
//!   2. Each further object joins the back of the chain by the cheaper of two options,
//!      costs including the transits (lines 19–22):
//!      - (a) push it to DOCKING-POSE behind the chain, then the chain to the rendezvous;
//!      - (b) push the chain to RDV-POSE, then the object to NEAREST-POSE on π_main.
//!   3. The chain is pushed until the front object is at its goal (line 23).
//!   4. Each other object is pushed alone to its own goal, with the ones ahead of it placed
//!      (lines 25–30). One that the chain left pressed against the object ahead may nudge
//!      it on its way; that object is then pushed back to its goal.
//!   5. The nested push is kept only when it costs less travel than pushing the same
//!      objects one by one in the same order (corral's; Alg. 3 keeps any feasible one).
//! * **`compare_singles`** (corral's): when the search's plan has a nested push, or it found
//!   none, it searches again with single pushes only, as mono-NRS does, and returns the
//!   plan of less travel; a plan without nested pushes is returned as it is. Against a
//!   nested plan in hand the singles search may take `singles_time_factor` × the time the
//!   nested search took, not the rest of the budget. A nested push
//!   that saves travel where it is made can leave the objects and the end-effector where
//!   the rest costs more; with it, and the budget to finish both searches, NRS's plan in
//!   the model costs no more than mono-NRS's. The nested search may use `nested_share` of
//!   the time left, so that the singles search keeps the rest. Off, NRS is Alg. 1 as
//!   written; krrt, the paper's baseline, always is (its kinodynamic PUSH is too slow to
//!   search twice).
//! * **Nesting into the plan kept** (corral's, `nest_tries`): Alg. 1 takes the pair of
//!   the largest expected saving at each level wherever it lies, and the greedy order after
//!   it sends the end-effector on a different tour, which in open space loses more travel
//!   than the nested push saves. So after the searches, for two objects that the plan kept
//!   places one by one, the ordered pair of the larger expected saving (where the first of
//!   the two starts) is pushed as a nested push in place of that placement, the other one
//!   dropped, and the placements after it made again in their order
//!   (`Search::replay`, which redraws a failing push up to twice). The new plan is kept
//!   when its whole travel is less, and its own pairs are tried next; at most `nest_tries`
//!   pairs in all. The singles plan's tour is kept and changes only where the pair is.
//!   Spread-out goals only: a packed layout's order fills its slots so that none is shut
//!   in, which a pair moved forward can break (on tabletop in Γ the tries doubled NRS's
//!   planning time and lost 4 of 30 scenes).
//! * **PUSH** (Alg. 6):
//!   1. An RRT* path of the front object avoiding static obstacles and placed objects.
//!   2. A docking pose behind the rear object, path-oriented first, then up to
//!      `max_attempts` − 1 random directions within ±45° of the path, the fence centred on
//!      the rear's face. When none of those is free and reachable, the same headings with
//!      the fence slid along the face (corral's): the 12 cm fence covers a 6.5 cm face
//!      slid by up to 3 cm, the lateral reach of the policy's grid, so an object flush
//!      against a wall or a neighbour can still be pushed along it.
//!   3. The collision-free planar TRANSIT to it (a straight lifted move where the task
//!      lets the pusher lift).
//!   4. The policy along the path's small horizons; PUSH fails when the front object ends
//!      a horizon farther than ε from its waypoint.
//!   5. A push is rejected when it moves a placed object off its goal (by more than 5 mm),
//!      or leaves an object that it moved, and that is not at its goal, where the fence
//!      cannot get behind it for a push back toward its goal along each axis (a heading
//!      within 75° of it): an object carried past the tabletop's reach could never be
//!      brought back (corral's). With `strand_margin` (3 cm), also when it leaves one with
//!      less room than that for the fence inside the reachable region, and less than it
//!      had: there only pushes at a slant reach back, and the closed loop's runs that left
//!      objects there ended stuck.
//! * **Releasing a placement** (corral's, for the closed loop): when the search, with its
//!   restarts, places nothing beyond what is already at its goal, it searches again with one
//!   placed object released — the first push may move it by up to 3 cm, and the plan places
//!   it again — at most `max_releases` of them, in this order:
//!   1. placed objects that reach into the goal slot of an object still to place: in Γ a
//!      neighbour can come to rest within its own tolerance but turned or shifted into the
//!      slot beside it, so that no object path ends there. The path into that slot may run
//!      into the released neighbour, and the push shoves it aside;
//!   2. the objects that rejected pushes disturbed, most often first: in Γ an object can come
//!      to rest against a placed neighbour so that every push of it drags the neighbour
//!      along. The path still avoids a neighbour released for this reason.
//! * **Preparatory pushes** (corral's): the planar TRANSIT can leave the fence boxed in —
//!   between a bin's wall and the objects, it reaches no docking pose for any goal push,
//!   and Alg. 1, all of whose moves place objects, fails at once. When the search, its
//!   restarts and its releases place nothing, and the fence docks for the goal pushes of
//!   only some of the objects left (straight to the goal, PUSH's docking poses), it pushes
//!   one loose object 5 or 10 cm in one of 16 directions: of the pushes it can dock for,
//!   the one after which it docks for the most objects (more than before), the shortest on
//!   a tie. Then it searches again; at most `max_opening_pushes` times per planning call.
//!   Without a plan after them, the pushes are returned as an approximate plan, and the
//!   closed loop replans from where they leave the objects.
//! * **Turning pushes** (corral's, `turning_pushes`): in Γ a bin's last object can come to
//!   rest beside its slot but turned 60–90° from it, standing on end between placed
//!   neighbours. No object path gets it in: the RRT* turns an object evenly along its way,
//!   and there is no room to turn it on the way. When no preparatory push opens anything,
//!   one loose object turned 20° or more from its goal heading is pivoted:
//!   the fence is put against it in 16 directions, slid toward either end so that it covers
//!   a quarter, half or three quarters of the object from one end, and pushed 2, 4 or 6 cm
//!   straight ahead, each push simulated in the model. The push that turns the object most
//!   toward its goal heading is taken (at least 10°), unless it leaves the object more
//!   than 1.5 cm farther from its goal where the fence cannot dock for its push back
//!   (shoved past its slot against a wall), or square to its goal (turned less than 20°
//!   from it, so that no turning push works it any more) more than 2 cm off it where the
//!   fence cannot push it back: no docking pose within 45° of the way to its goal is free
//!   with the object clear of the walls 2 cm along it (pressed into a bin's corner, where a
//!   docking pose may be free for a slanted push into the wall, which does not move the
//!   object). Placed objects must
//!   stay at their goals. Failing that, they may be nudged by up to 3 cm and within their
//!   rotation tolerance, provided each has a path back to its goal and a dock. Then the
//!   search runs again; such pushes count toward `max_opening_pushes`. They are robot
//!   pushes (the pusher's path as planned): a pivot has no object path for the policy to
//!   follow.
//! * **Settling pushes** (corral's, with `turning_pushes`): in Γ an object can also come to
//!   rest in its slot between placed neighbours turned or shifted just past its tolerance
//!   (a tabletop grid's slots are 1 cm apart), where no object path leads out of the slot
//!   and back in and no docking pose is free but the one on its open side; and a bin's row
//!   can come to rest square to its slots but shifted along the wall, where the fence
//!   centred on the far face overlaps the wall and the policy's grid does not reach a fence
//!   slid farther. An object within 6 cm of its goal and turned less than 20° from it is
//!   pushed 0.5, 1, 2 or 3 cm (and, from farther off, the rest of the way along the push
//!   and 0.5 or 1 cm more) by the fence square to the goal's faces (or at a multiple of
//!   22.5° from them), centred or slid 1–4 cm along the face, in any direction when it is
//!   within its position tolerance, else within 67.5° of the way to its goal; the push that
//!   leaves it nearest its goal, at it and with the placed objects kept as for turning
//!   pushes, is taken when no turning push is. They are simulated only when no pivot is
//!   taken.
//! * **Escape pushes** (corral's): a push can leave the fence boxed into a bin's corner by
//!   loose objects and the walls, where no planar transit leaves — not even home — so that
//!   the preparatory and turning pushes, which start with a transit, cannot start either.
//!   Then the fence slides straight from where it stands, its heading kept, 3, 6 or 10 cm
//!   in one of 16 directions (shortest first), shoving the loose objects in its way, clear
//!   of the walls and with the placed objects kept at their goals, until a transit leads
//!   home from where it ends; it counts toward `max_opening_pushes`. Turning pushes and
//!   escape pushes keep the fence clear of the walls along their slide as the policy's
//!   guard does: in the physics the kinematic fence passes through walls.
//! * **mono-nrs** tries singletons only (the powerset of line 4 replaced by the singletons).
//! * **krrt** replaces PUSH's policy with a kinodynamic RRT over random end-effector
//!   controls simulated through physics (King et al., \[25\] in paper 000), from the same
//!   docking pose. Its plans are robot pushes executed open-loop. A tree that does not
//!   reach the target within `krrt_nodes` ends the push at its node nearest the target when
//!   that is `krrt_min_progress` nearer than the start, and PUSH docks again from there
//!   (`max_redocks`), as it does after a policy push that strays; the tree's controls only
//!   move the pusher forward from where it touches the object, so it cannot go round to
//!   another face by itself. Each expansion simulates `krrt_controls` controls from the
//!   node nearest its sample: random ones and one steering control, which turns the fence
//!   toward the sample's position while far from it and to its heading when near
//!   (`krrt_pursuit`; `krrt_heading_control` makes a second one steer by the heading
//!   alone); a node that comes nearer the target than any before is expanded
//!   toward the target next (`krrt_greedy`). Its planning calls are slow: one whose best
//!   partial plan places something returns it after `krrt_settle_share` of its budget
//!   (approximate), so that a closed loop executes it and replans.
//!
//! Listing slips read through:
//! - Alg. 3 lines 20, 22 and 27 write `.q` where the object poses `.p` are meant.
//! - Alg. 4 line 3 divides by √(x² + y²).
//! - Alg. 6 line 11 means π(t + 1/H).
//! - In Alg. 3, π4 pushes the joining object alone, and π3 pushes the chain formed so far.
//! - Alg. 4/5's offset 2mR (R the largest bounding radius) becomes the chain's real extent
//!   along the path: for the paper's 9.5 × 6.5 cm cuboids 2R is 11.5 cm, against a 6.5 cm
//!   depth.

use crate::params::NrsParams;
use crate::paths::{
    body_axes, chain_axis, chain_path, dock_offset, extent_behind, fence_behind, home_pose,
    nearest_equivalent, object_path, path_length, pusher_clear_of_obstacles, reach_slack, resample,
    transit_path, Blockers, RrtStarParams, TransitParams, Transits, APPROACH_LATERAL,
};
use crate::rollout_memo::{Pushed, Rolled, RolloutKey, RolloutMemo};
use corral_core::geometry::Convex;
use corral_core::math::{symmetric_angle_diff, Pose2, Vec2};
use corral_core::plan::{Plan, PlanStep, PlannedStep, PolicyPush, RobotPush, Transit};
use corral_core::planner::{
    trivial_outcome, Budget, Counters, PlanObserver, PlanOutcome, PlanStatus, Planner, Problem,
};
use corral_core::rng::{stream_with, Rng, Stream};
use corral_core::scene::{State, TransitMode};
use corral_core::task::Task;
use corral_mdp::{follow_path_guarded, model_world_params, FollowEnd, FollowParams, Policy};
use corral_sim::{ExecutionWorld, WorldParams};
use rand::Rng as _;
use std::sync::Arc;
use std::time::Instant;

/// Gap left between a joining object and the chain's rear (m), so that docking it does not
/// shove the chain; [`close_chain`] closes it before the chain is pushed.
const JOIN_GAP: f64 = 0.012;

/// With `CORRAL_NRS_TRACE` set, every nested push prints where it failed, or what it cost
/// against pushing its objects one by one, every policy run of PUSH how it ended, and every
/// released placement its object, every PUSH that found no object path or no reachable
/// docking pose why, to stderr (objects by index, rear first).
fn trace(msg: std::fmt::Arguments<'_>) {
    if trace_on() {
        eprintln!("nrs: {msg}");
    }
}

/// Whether `CORRAL_NRS_TRACE` is set.
fn trace_on() -> bool {
    static ON: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *ON.get_or_init(|| std::env::var_os("CORRAL_NRS_TRACE").is_some())
}

/// The objects of `blockers` whose footprint overlaps object `i`'s at `goal` by more than
/// the contact slack of the object paths: a placed neighbour turned or shifted within its
/// own tolerance can reach into a packed slot beside it, so that no path ends there.
fn goal_blockers(blockers: &Blockers<'_>, i: usize, goal: &Pose2) -> Vec<usize> {
    blockers
        .objects
        .iter()
        .copied()
        .filter(|&j| {
            let only = [j];
            let b = Blockers {
                objects: &only,
                ..*blockers
            };
            !b.object_free(i, goal, crate::paths::CONTACT)
        })
        .collect()
}

/// Footprint distance between objects `a` and `b` in `s` (m; 0 when touching).
fn gap_between(task: &Task, s: &State, a: usize, b: usize) -> f64 {
    let pa = task.objects[a].shape.world_parts(&s.poses[a]);
    let pb = task.objects[b].shape.world_parts(&s.poses[b]);
    pa.iter()
        .flat_map(|x| pb.iter().map(move |y| x.distance(y)))
        .fold(f64::INFINITY, f64::min)
}

/// Closes the gaps of a docked chain before the policy takes over: the end-effector pushes
/// straight ahead until each object touches the next (the policy's chain grid allows
/// 1.5 cm between neighbours; a joining object is placed within the final tolerance of its
/// docking pose). Counts as pushing travel.
pub(crate) fn close_chain(w: &mut ExecutionWorld, task: &Task, chain: &[usize]) {
    for _ in 0..chain.len() {
        let s = w.true_state();
        let gap: f64 = chain
            .windows(2)
            .map(|p| gap_between(task, &s, p[0], p[1]))
            .sum();
        if gap <= CLOSED_GAP {
            return;
        }
        let dir = Vec2::from_angle(w.pusher_pose().theta);
        let speed = w.params().push_speed;
        let d = gap - 0.5 * CLOSED_GAP;
        w.command_velocity(dir * speed, 0.0, d / speed);
    }
}

/// A chain gap the policy starts from without closing it first (m).
const CLOSED_GAP: f64 = 0.006;

/// Puts the end-effector down at `ee` in a freshly built world. A pusher that just pushed
/// may have sunk a little into the objects it touches (the fence's ends too), so it is put
/// down up to 1 cm away, back or sideways, where `ee` itself is occupied.
fn place_down(w: &mut ExecutionWorld, ee: Pose2) -> bool {
    let x = Vec2::from_angle(ee.theta);
    let dirs = [-x, -x + x.perp(), -x - x.perp(), x.perp(), -x.perp()];
    let at = |w: &mut ExecutionWorld, u: Vec2, d: f64| {
        let q = Pose2::from_parts(ee.position() + u.normalized() * d, ee.theta);
        w.place_lowered(q).is_ok()
    };
    (0..=5).any(|k| dirs.iter().any(|u| at(w, *u, 0.002 * k as f64)))
        // Γ's contacts and sensing noise may show it deeper: straight back up to 2 cm
        || (6..=10).any(|k| at(w, -x, 0.002 * k as f64))
}

/// Which algorithm of paper 000 Sec. V-A the planner runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NrsVariant {
    /// NRS: nested pushes of up to `max_chain` objects.
    Nrs,
    /// mono-NRS: one object per push.
    MonoNrs,
    /// NRS with PUSH replaced by a kinodynamic RRT over end-effector controls.
    Krrt,
    /// plRS (Krontiris and Bekris, \[2\] in paper 000) with pushing: one object at a time
    /// on collision-free paths, blockers first moved to the nearest free pose.
    Plrs,
}

impl NrsVariant {
    /// The registered planner name.
    pub fn name(self) -> &'static str {
        match self {
            NrsVariant::Nrs => "nrs",
            NrsVariant::MonoNrs => "mono-nrs",
            NrsVariant::Krrt => "krrt",
            NrsVariant::Plrs => "plrs",
        }
    }
}

/// The joint arm–objects configuration x = (q, p) of paper 000 Sec. III: the end-effector's
/// pose and the arrangement.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// End-effector pose.
    pub ee: Pose2,
    /// Object poses.
    pub state: State,
}

/// A piece of a rearrangement path: plan steps and their end-effector travel (the cost).
#[derive(Debug, Clone, Default)]
pub(crate) struct Segment {
    pub(crate) steps: Vec<PlannedStep>,
    pub(crate) cost: f64,
    /// How many of its pushes push a chain of two objects or more.
    pub(crate) nested: usize,
    /// The placements of Alg. 1 in it, in order ([`Search::nest_singles`] rearranges them).
    pub(crate) placements: Vec<Placement>,
}

/// One move of Alg. 1 within a [`Segment`]: the subset it placed and where it began.
#[derive(Debug, Clone)]
pub(crate) struct Placement {
    /// The objects placed (rear first, front last).
    pub(crate) objects: Vec<usize>,
    /// The configuration it started from.
    pub(crate) start: Config,
    /// Index of its first step in the segment's steps.
    pub(crate) step: usize,
    /// The segment's travel before it (m).
    pub(crate) cost_before: f64,
}

impl Segment {
    pub(crate) fn then(mut self, other: Segment) -> Segment {
        let (steps, cost) = (self.steps.len(), self.cost);
        self.placements
            .extend(other.placements.into_iter().map(|mut p| {
                p.step += steps;
                p.cost_before += cost;
                p
            }));
        self.steps.extend(other.steps);
        self.cost += other.cost;
        self.nested += other.nested;
        self
    }

    /// This segment as one placement of `objects` from `start` (its inner ones dropped).
    fn placing(mut self, objects: &[usize], start: &Config) -> Segment {
        self.placements = vec![Placement {
            objects: objects.to_vec(),
            start: start.clone(),
            step: 0,
            cost_before: 0.0,
        }];
        self
    }

    /// The first `step` steps, `cost` of travel, as a segment (placements before `step` kept).
    fn truncated(&self, step: usize, cost: f64) -> Segment {
        let steps: Vec<PlannedStep> = self.steps[..step].to_vec();
        let nested = steps
            .iter()
            .filter(|s| matches!(&s.step, PlanStep::PolicyPush(p) if p.chain.len() > 1))
            .count();
        Segment {
            steps,
            cost,
            nested,
            placements: self
                .placements
                .iter()
                .filter(|p| p.step < step)
                .cloned()
                .collect(),
        }
    }
}

/// Whether `variant` pushes chains: NRS and krrt, with chains of two allowed and a policy
/// table for them.
fn pushes_chains(variant: NrsVariant, params: &NrsParams, policy: &Policy) -> bool {
    matches!(variant, NrsVariant::Nrs | NrsVariant::Krrt)
        && params.max_chain >= 2
        && policy.max_chain() >= 2
}

/// Whether `variant` runs `compare_singles`' second search: nrs only. krrt is the paper's
/// baseline, Alg. 1 as written with the kinodynamic PUSH, and that PUSH is too slow to
/// search twice within a budget (with it, krrt placed 0 of 5 open-space-4 scenes in Γ,
/// against 3 of 10 without).
fn compares_singles(variant: NrsVariant, params: &NrsParams, policy: &Policy) -> bool {
    params.compare_singles && variant == NrsVariant::Nrs && pushes_chains(variant, params, policy)
}

/// An object's goal pose and tolerances.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PoseGoal {
    pub(crate) pose: Pose2,
    pub(crate) position_tolerance: f64,
    pub(crate) rotation_tolerance: f64,
    pub(crate) symmetry: u32,
}

/// The heading of the docking pose for pushing a chain of `chain_len` objects whose rear
/// object is at `rear` toward `dir`: `dir` itself for one object; for a chain the normal of
/// the rear's face nearest `dir` — a chain is pushed flush on its rear's face, lined up
/// along its objects' axis, as the pushing policy's chain grid is.
pub(crate) fn dock_heading(rear: &Pose2, dir: Vec2, chain_len: usize) -> f64 {
    if chain_len > 1 {
        chain_axis(rear, dir).angle()
    } else {
        dir.angle()
    }
}

/// Every object's goal pose, or the index of one without.
pub(crate) fn pose_goals(task: &Task) -> Result<Vec<PoseGoal>, usize> {
    let mut out: Vec<Option<PoseGoal>> = vec![None; task.len()];
    for g in task.goal.pose_targets() {
        if let Some(slot) = out.get_mut(g.object) {
            *slot = Some(PoseGoal {
                pose: g.pose,
                position_tolerance: g.position_tolerance,
                rotation_tolerance: g.rotation_tolerance,
                symmetry: g.symmetry,
            });
        }
    }
    out.into_iter()
        .enumerate()
        .map(|(k, g)| g.ok_or(k))
        .collect()
}

/// How one docking and policy run of PUSH ended.
enum PushTry {
    /// The front object reached the target.
    Done(Segment, Config),
    /// The policy lost the chain or strayed beyond ε, leaving a valid arrangement with the
    /// placed objects undisturbed: PUSH docks again from there.
    Partial(Segment, Config),
}

/// The models, parameters and goals that PUSH and NESTED-PUSH need; shared with plRS.
pub(crate) struct Pusher<'a> {
    pub(crate) task: &'a Task,
    pub(crate) params: &'a NrsParams,
    pub(crate) policy: &'a Policy,
    pub(crate) world: &'a WorldParams,
    pub(crate) goals: Vec<PoseGoal>,
    pub(crate) variant: NrsVariant,
    pub(crate) budget: &'a Budget,
    pub(crate) rng: Rng,
    pub(crate) counters: Counters,
    pub(crate) seed: u64,
    /// How often the search started over (0 on the first pass): later passes draw docking
    /// directions at random and, every other pass, sample RRT* paths from the start.
    pub(crate) restart: usize,
    /// How often this planning call's search may start over: `max_restarts` for the first
    /// call of a loop, `replan_restarts` for its replans.
    pub(crate) max_restarts: usize,
    /// Per object, how many pushes were rejected because they disturbed it while it was
    /// placed: the placements that a failed search may release ([`Search::release`]).
    pub(crate) disturbed: Vec<u32>,
    /// Placed objects that the current push may move, by at most [`RELEASE_NUDGE`]
    /// ([`Search::release`]).
    pub(crate) released: Vec<usize>,
    /// Rollouts already simulated in this planning call ([`RolloutMemo`]).
    pub(crate) memo: RolloutMemo,
}

/// Fresh draws (those of the search's restarts) for a placement that fails when
/// [`Search::replay`] makes it with the first run's.
const REPLAY_REDRAWS: usize = 2;

/// How far a push may move a placed object that must stay where it is (m).
const PLACED_SLIP: f64 = 0.005;

/// How far the first push of a search may move a released placement (m): far enough to
/// drag a neighbour it rests against, not so far that the plan carries it away.
const RELEASE_NUDGE: f64 = 0.03;

impl Pusher<'_> {
    pub(crate) fn at_goal(&self, i: usize, s: &State) -> bool {
        self.within(i, s, 1.0)
    }

    /// Whether object `i` is within `goal_margin` of its goal tolerances (a placement that
    /// needs no further push).
    fn well_placed(&self, i: usize, s: &State) -> bool {
        self.within(i, s, self.params.goal_margin)
    }

    /// Whether placed object `j` is still placed after a push from `before` to `after`: at
    /// its goal, and moved by at most [`PLACED_SLIP`].
    fn stays_placed(&self, j: usize, before: &State, after: &State) -> bool {
        after.poses[j].position().dist(before.poses[j].position()) <= PLACED_SLIP
            && self.at_goal(j, after)
    }

    /// The fence's room to work object `j` at its pose in `s` back toward its goal
    /// ([`reach_slack`], m; negative: stranded beyond the reach).
    fn room(&self, j: usize, s: &State) -> f64 {
        let g = &self.goals[j];
        reach_slack(
            self.task,
            j,
            &s.poses[j],
            g.pose.position(),
            g.position_tolerance,
        )
    }

    /// Whether a push from `before` to `after` strands object `j`: it moved it (more than
    /// [`PLACED_SLIP`]), not to its goal, and left it where the fence has no room to get
    /// behind it for pushes back toward the goal ([`Pusher::room`]) — or, with
    /// `strand_margin`, less room than that and less than it had.
    fn strands(&self, j: usize, before: &State, after: &State) -> bool {
        if after.poses[j].position().dist(before.poses[j].position()) <= PLACED_SLIP
            || self.at_goal(j, after)
        {
            return false;
        }
        let room = self.room(j, after);
        room < 0.0 || (room < self.params.strand_margin && room < self.room(j, before))
    }

    /// Whether object `i` is within `share` of its goal's position and rotation tolerances.
    fn within(&self, i: usize, s: &State, share: f64) -> bool {
        let g = &self.goals[i];
        let p = s.poses[i];
        p.position().dist(g.pose.position()) <= share * g.position_tolerance
            && self.heading_error(i, s) <= share * g.rotation_tolerance
    }

    /// The expected saving of the ordered pair (rear `b`, front `a`) in `s`
    /// ([`expected_saving`]) when it is worth trying as a nested push: the front object's
    /// chain turns at most `max_chain_turn_deg` ([`chain_turn`]) and the saving exceeds
    /// `min_saving`; else `None`.
    fn pair_saving(&self, s: &State, b: usize, a: usize) -> Option<f64> {
        let max_turn = self.params.max_chain_turn_deg.to_radians();
        if chain_turn(self.task, s, &self.goals, a) > max_turn {
            return None;
        }
        let saving = expected_saving(self.task, s, &self.goals, b, a);
        (saving > self.params.min_saving).then_some(saving)
    }

    /// Whether this variant pushes chains ([`pushes_chains`]).
    fn nests(&self) -> bool {
        pushes_chains(self.variant, self.params, self.policy)
    }

    fn planar(&self) -> bool {
        self.task.transit == TransitMode::Planar
    }

    /// How the policy follows a path to `target`, the pose of object `front`: to the
    /// object's goal it must land well inside the goal tolerances (`goal_margin` of them), so
    /// that the placement survives the next pushes nearby and Γ's differences; to any other
    /// pose (docking, rendezvous) the policy's default tolerances do.
    fn follow_params(&self, front: usize, target: &Pose2, join: bool) -> FollowParams {
        let mut f = FollowParams {
            steps_per_horizon: self.params.steps_per_horizon,
            epsilon: self.params.epsilon,
            ..FollowParams::default()
        };
        let g = &self.goals[front];
        if g.pose.position().dist(target.position()) < 1e-9 {
            f.final_position_tolerance = self.params.goal_margin * g.position_tolerance;
            f.final_angle_tolerance = self.params.goal_margin * g.rotation_tolerance;
        } else if join {
            f.final_position_tolerance *= self.params.join_tolerance;
            f.final_angle_tolerance *= self.params.join_tolerance;
        }
        f
    }

    pub(crate) fn rrt(&self) -> RrtStarParams {
        RrtStarParams {
            iterations: self.params.rrt_iterations,
            step: self.params.rrt_step,
            direct_first: self.restart.is_multiple_of(2),
            ..RrtStarParams::default()
        }
    }

    /// Whether the end-effector gets from `cfg.ee` to `dock` along `transit` without
    /// disturbing an object: slid on the table for planar transit, in a model world built at
    /// `cfg`. Returns the transit's travel (m) and the physics steps it took, or `None`.
    fn transit_clear(&self, cfg: &Config, transit: &[Pose2], dock: &Pose2) -> Option<(f64, u64)> {
        if !self.planar() {
            return Some((path_length(transit), 0));
        }
        let mut w = ExecutionWorld::new(self.task, &cfg.state, self.world.clone(), self.seed);
        if !place_down(&mut w, cfg.ee) {
            return None;
        }
        w.slide_path(transit.get(1..).unwrap_or(&[]));
        if w.pusher_pose().position().dist(dock.position()) > 1e-6 {
            return None;
        }
        // a transit runs clear of every object: one it disturbed is a bad transit
        let s = w.true_state();
        if (0..s.len()).any(|k| s.poses[k].position().dist(cfg.state.position(k)) > 0.002) {
            return None;
        }
        let t = w.totals();
        Some((t.transit_travel_m, t.steps))
    }

    /// A model world at `cfg.state` with the end-effector lowered at `dock`, where a clear
    /// transit ([`Self::transit_clear`]) leaves it: the push's rollout starts from the
    /// docking pose alone, whichever way the end-effector came, so that
    /// [`RolloutMemo`] can reuse it. `None` when the pusher cannot be lowered there.
    fn docked_world(&self, cfg: &Config, dock: &Pose2) -> Option<ExecutionWorld> {
        let mut w = ExecutionWorld::new(self.task, &cfg.state, self.world.clone(), self.seed);
        w.place_lowered(*dock).ok()?;
        Some(w)
    }

    /// `obstacles` without the released placements that overlap `front` at `target` (see
    /// [`goal_blockers`]), or `None` when there are none.
    fn through_released(
        &self,
        obstacles: &[usize],
        front: usize,
        target: &Pose2,
        blockers: &Blockers<'_>,
    ) -> Option<Vec<usize>> {
        if self.released.is_empty() {
            return None;
        }
        let inside: Vec<usize> = goal_blockers(blockers, front, target)
            .into_iter()
            .filter(|j| self.released.contains(j))
            .collect();
        (!inside.is_empty()).then(|| {
            obstacles
                .iter()
                .copied()
                .filter(|j| !inside.contains(j))
                .collect()
        })
    }

    /// The docking pose for pushing a chain whose rear object is `rear` along `path` (Alg. 6
    /// lines 1–5 with Alg. 4) and the transit to it from `cfg.ee`: path-oriented first,
    /// then random directions within ±45° of the path; the first reachable one is used, the
    /// fence centred on the rear object. When none is, the same headings again with the fence
    /// slid along the rear's face as far as the policy's grid reaches
    /// ([`Policy::slid_dock_poses`]), nearest the centre first.
    fn dock(
        &mut self,
        cfg: &Config,
        chain: &[usize],
        path: &[Pose2],
    ) -> Option<(Vec<Pose2>, Pose2)> {
        let rear = *chain.first()?;
        let first = path.first()?.position();
        let dir = (first - cfg.state.poses[rear].position()).normalized();
        let heading0 = dock_heading(&cfg.state.poses[rear], dir, chain.len());
        let all: Vec<usize> = (0..self.task.len()).collect();
        let blockers = Blockers {
            task: self.task,
            state: &cfg.state,
            objects: &all,
        };
        let planar = self.planar();
        let tried = std::cell::Cell::new((0usize, 0usize));
        // every docking pose is tried from where the end-effector is, among the same objects
        let mut transits = Transits::new(&blockers, &cfg.ee, &TransitParams::default());
        let mut reach = |dock: &Pose2| -> Option<Vec<Pose2>> {
            let (n, free) = tried.get();
            tried.set((n + 1, free));
            if !blockers.pusher_free(dock, 0.0) {
                return None;
            }
            tried.set((n + 1, free + 1));
            if !planar {
                return Some(vec![cfg.ee, *dock]);
            }
            transits.path_to(dock)
        };
        let mut headings = Vec::with_capacity(self.params.max_attempts);
        for attempt in 0..self.params.max_attempts {
            let heading = if attempt == 0 && self.restart == 0 {
                heading0
            } else if attempt == 1 && self.restart == 0 {
                // flush on the rear's face nearest the push (as the path's room check allows)
                chain_axis(&cfg.state.poses[rear], dir).angle()
            } else {
                heading0
                    + self
                        .rng
                        .random_range(-std::f64::consts::FRAC_PI_4..=std::f64::consts::FRAC_PI_4)
            };
            headings.push(heading);
            let dock = self.policy.dock_pose(&cfg.state.poses[rear], heading);
            if let Some(t) = reach(&dock) {
                return Some((t, dock));
            }
        }
        // no centred pose at any of those headings: the fence slid along the rear's face,
        // clear of the wall or neighbour that the centred fence overlaps
        for heading in headings {
            let slid = self
                .policy
                .slid_dock_poses(&cfg.state.poses[rear], heading, chain.len());
            for dock in slid.into_iter().skip(1) {
                if let Some(t) = reach(&dock) {
                    return Some((t, dock));
                }
            }
        }
        let (n, free) = tried.get();
        trace(format_args!(
            "dock behind {rear}: {free} of {n} poses free, none reachable from {:?}",
            cfg.ee
        ));
        None
    }

    /// PUSH (Alg. 6): pushes `chain` (rear first) so that its front object reaches `target`,
    /// avoiding `placed`. Returns the step and the configuration after it.
    pub(crate) fn push(
        &mut self,
        cfg: &Config,
        chain: &[usize],
        target: &Pose2,
        placed: &[usize],
    ) -> Option<(Segment, Config)> {
        self.push_with(cfg, chain, target, placed, &[], false)
    }

    /// [`Self::push`] of object `new` to where it joins the back of a chain: it must end
    /// within `join_tolerance` of the policy's final tolerances.
    fn push_join(
        &mut self,
        cfg: &Config,
        new: usize,
        target: &Pose2,
        placed: &[usize],
    ) -> Option<(Segment, Config)> {
        self.push_with(cfg, &[new], target, placed, &[], true)
    }

    /// [`Self::push`] whose object path also avoids the objects in `avoid` (plRS's
    /// collision-free paths); only `placed` must stay where they are.
    pub(crate) fn push_avoiding(
        &mut self,
        cfg: &Config,
        chain: &[usize],
        target: &Pose2,
        placed: &[usize],
        avoid: &[usize],
    ) -> Option<(Segment, Config)> {
        self.push_with(cfg, chain, target, placed, avoid, false)
    }

    /// PUSH with re-docking: up to `max_redocks` further attempts from where a partial one
    /// left the objects; `join` tightens the final tolerances of a joining push.
    fn push_with(
        &mut self,
        cfg: &Config,
        chain: &[usize],
        target: &Pose2,
        placed: &[usize],
        avoid: &[usize],
        join: bool,
    ) -> Option<(Segment, Config)> {
        let mut seg = Segment::default();
        let mut cur = cfg.clone();
        for _ in 0..=self.params.max_redocks {
            match self.push_attempt(&cur, chain, target, placed, avoid, join) {
                Some(PushTry::Done(s, c)) => return Some((seg.then(s), c)),
                Some(PushTry::Partial(s, c)) => {
                    seg = seg.then(s);
                    cur = c;
                }
                None => return None,
            }
        }
        None
    }

    /// One docking and policy run of PUSH; `None` when there is no path, no docking pose,
    /// or the push disturbed a placed object.
    fn push_attempt(
        &mut self,
        cfg: &Config,
        chain: &[usize],
        target: &Pose2,
        placed: &[usize],
        avoid: &[usize],
        join: bool,
    ) -> Option<PushTry> {
        let &front = chain.last()?;
        if self.budget.exhausted(&self.counters) {
            return None;
        }
        if chain.len() > self.policy.max_chain() {
            return None;
        }
        self.counters.expansions += 1;
        let mut obstacles = placed.to_vec();
        obstacles.extend(avoid.iter().filter(|k| !chain.contains(k)));
        let blockers = Blockers {
            task: self.task,
            state: &cfg.state,
            objects: &obstacles,
        };
        let rrt = self.rrt();
        let loose: Vec<usize> = (0..self.task.len())
            .filter(|k| !chain.contains(k))
            .collect();
        let clear_of_loose = Blockers {
            objects: &loose,
            ..blockers
        };
        // a chain first along a curve it turns with (its objects keep their faces across the
        // push), clear of the loose objects if it can be
        let curve = (chain.len() > 1 && rrt.direct_first)
            .then(|| {
                let (r, f) = (cfg.state.poses[chain[0]], cfg.state.poses[front]);
                let axis = chain_axis(&f, (f.position() - r.position()).normalized());
                chain_path(&clear_of_loose, front, axis, target)
                    .or_else(|| chain_path(&blockers, front, axis, target))
            })
            .flatten();
        // then a path clear of the loose objects (straight or staged only; no random draws),
        // else one that runs into them and lets the physics push them aside
        let clear_first = self.params.clear_paths_first && rrt.direct_first && avoid.is_empty();
        let direct = RrtStarParams {
            iterations: 0,
            ..rrt
        };
        let path = match curve {
            Some(p) => p,
            None => match clear_first
                .then(|| {
                    object_path(
                        &clear_of_loose,
                        front,
                        target,
                        &direct,
                        &mut self.rng,
                        self.budget,
                    )
                })
                .flatten()
            {
                Some(p) => p,
                None => {
                    let path =
                        object_path(&blockers, front, target, &rrt, &mut self.rng, self.budget)
                            .or_else(|| {
                                // a released placement in the front object's goal slot: the
                                // path runs into it, and the push may shove it aside (by at
                                // most RELEASE_NUDGE)
                                let through =
                                    self.through_released(&obstacles, front, target, &blockers);
                                through.as_ref().and_then(|objects| {
                                    let b = Blockers {
                                        objects,
                                        ..blockers
                                    };
                                    object_path(&b, front, target, &rrt, &mut self.rng, self.budget)
                                })
                            });
                    let Some(p) = path else {
                        if trace_on() {
                            let inside = goal_blockers(&blockers, front, target);
                            trace(format_args!(
                                "push {chain:?} to {target:?}: no object path around {obstacles:?} (the goal overlaps {inside:?})"
                            ));
                        }
                        return None;
                    };
                    p
                }
            },
        };
        let waypoints = resample(&path, self.params.horizon_length);
        if waypoints.is_empty() {
            return Some(PushTry::Done(Segment::default(), cfg.clone()));
        }
        let Some((transit, dock)) = self.dock(cfg, chain, &waypoints) else {
            trace(format_args!(
                "push {chain:?} to {target:?}: no free, reachable docking pose"
            ));
            return None;
        };
        let Some(rolled) = self.rollout(cfg, chain, target, join, &waypoints, &transit, &dock)
        else {
            trace(format_args!(
                "push {chain:?} to {target:?}: the transit to {dock:?} fails or moves an object"
            ));
            return None;
        };
        // krrt's tree that gained too little pushed nothing (a policy push that strays at
        // once docks again, as before)
        if !rolled.reached && self.variant == NrsVariant::Krrt && rolled.ee_path.is_empty() {
            return None;
        }
        let Pushed {
            reached: ok,
            state: s,
            ee: ee_end,
            ee_path,
            travel: cost,
        } = rolled;
        let mut disturbed = false;
        for &j in placed {
            let moved = s.poses[j].position().dist(cfg.state.poses[j].position());
            if self.released.contains(&j) {
                disturbed |= moved > RELEASE_NUDGE;
            } else if !self.stays_placed(j, &cfg.state, &s) {
                disturbed = true;
                if let Some(n) = self.disturbed.get_mut(j) {
                    *n += 1;
                }
            }
        }
        if disturbed || !self.task.valid(&s) {
            return None;
        }
        // a push that carries a loose object where the fence can no longer get behind it
        // (past the reachable region's edge) strands it: no later push can bring it back
        if let Some(j) = (0..self.task.len()).find(|&j| self.strands(j, &cfg.state, &s)) {
            trace(format_args!(
                "push {chain:?} to {target:?}: leaves object {j} where the fence cannot get behind it"
            ));
            return None;
        }
        self.counters.nodes += 1;
        let step = if self.variant == NrsVariant::Krrt {
            self.robot_push_steps(
                transit,
                RobotPush {
                    object: Some(self.task.objects[front].id),
                    start: dock,
                    path: ee_path,
                },
                &s,
            )
        } else {
            vec![PlannedStep {
                step: PlanStep::PolicyPush(PolicyPush {
                    chain: chain.iter().map(|&k| self.task.objects[k].id).collect(),
                    transit,
                    dock,
                    lateral: self.policy.dock_lateral(&cfg.state.poses[chain[0]], &dock),
                    path: waypoints,
                    ee_path,
                }),
                predicted: Some(s.clone()),
            }]
        };
        let seg = Segment {
            steps: step,
            cost,
            nested: usize::from(chain.len() > 1),
            placements: Vec::new(),
        };
        let end = Config {
            ee: ee_end,
            state: s,
        };
        Some(if ok {
            PushTry::Done(seg, end)
        } else {
            PushTry::Partial(seg, end)
        })
    }

    /// The rollout of pushing `chain` to `target` along `waypoints` after the transit to
    /// `dock`: the transit checked ([`Self::transit_clear`]), then the policy's push
    /// (krrt's kinodynamic RRT for that variant) in a model world docked at `dock`
    /// ([`Self::docked_world`]), or the same push from the memo ([`RolloutMemo`],
    /// `memo_rollouts`). `None` when the transit fails or moves an object, or the pusher
    /// cannot be lowered at the dock.
    #[allow(clippy::too_many_arguments)]
    fn rollout(
        &mut self,
        cfg: &Config,
        chain: &[usize],
        target: &Pose2,
        join: bool,
        waypoints: &[Pose2],
        transit: &[Pose2],
        dock: &Pose2,
    ) -> Option<Pushed> {
        let (transit_m, transit_steps) = self.transit_clear(cfg, transit, dock)?;
        self.counters.sim_steps += transit_steps;
        // krrt's rollouts draw random controls: they are never the same twice
        let key = (self.params.memo_rollouts && self.variant != NrsVariant::Krrt)
            .then(|| RolloutKey::new(chain, target, join, dock, waypoints));
        if let Some(key) = &key {
            if let Some(rolled) = self.memo.get(key, self.task, &cfg.state) {
                self.counters.reused_rollouts += 1;
                return match rolled {
                    Rolled::NotDocked => None,
                    Rolled::Pushed(mut p) => {
                        trace(format_args!(
                            "push {chain:?} to {target:?} from dock {dock:?}: reused, reached {} after {} actions ({transit_m:.2} m transit, {:.2} m push)",
                            p.reached,
                            p.ee_path.len(),
                            p.travel
                        ));
                        p.travel += transit_m;
                        Some(p)
                    }
                };
            }
        }
        let remember = |memo: &mut RolloutMemo, outcome: Rolled| {
            if let Some(key) = key.clone() {
                memo.insert(key, self.task, &cfg.state, chain, dock, outcome);
            }
        };
        let Some(mut w) = self.docked_world(cfg, dock) else {
            remember(&mut self.memo, Rolled::NotDocked);
            return None;
        };
        let (ee_path, reached) = if self.variant == NrsVariant::Krrt {
            match self.krrt(&mut w, chain, target) {
                Some(k) => (k.path, k.reached),
                None => (Vec::new(), false),
            }
        } else {
            close_chain(&mut w, self.task, chain);
            let &front = chain.last()?;
            let follow = self.follow_params(front, target, join);
            let task = self.task;
            let out = follow_path_guarded(&mut w, self.policy, chain, waypoints, &follow, &|p| {
                pusher_clear_of_obstacles(task, p)
            });
            trace(format_args!(
                "push {chain:?} to {target:?} from dock {dock:?}: {:?} after {} actions, {} waypoints ({transit_m:.2} m transit, {:.2} m push)",
                out.end,
                out.ee_path.len(),
                waypoints.len(),
                out.push_travel_m
            ));
            (out.ee_path, out.end == FollowEnd::Reached)
        };
        let t = w.totals();
        self.counters.rollouts += 1;
        self.counters.sim_steps += t.steps;
        let pushed = Pushed {
            reached,
            state: w.true_state(),
            ee: w.pusher_pose(),
            ee_path,
            travel: t.push_travel_m + t.transit_travel_m,
        };
        remember(&mut self.memo, Rolled::Pushed(pushed.clone()));
        Some(Pushed {
            travel: pushed.travel + transit_m,
            ..pushed
        })
    }

    /// krrt's replacement of the policy: a kinodynamic RRT over short end-effector controls
    /// from the docked world, each simulated from a freshly built world (exact branching).
    /// Returns the end-effector path to the node that reached the target, or else to the
    /// node nearest it when that gained `krrt_min_progress`, leaving `w` at its end; `None`
    /// when neither.
    fn krrt(
        &mut self,
        w: &mut ExecutionWorld,
        chain: &[usize],
        target: &Pose2,
    ) -> Option<KrrtPath> {
        let front = *chain.last()?;
        let g = self.goals[front];
        let tol_p = g.position_tolerance;
        let tol_r = g.rotation_tolerance;
        struct Node {
            state: State,
            ee: Pose2,
            parent: usize,
        }
        let mut nodes = vec![Node {
            state: w.true_state(),
            ee: w.pusher_pose(),
            parent: usize::MAX,
        }];
        let close = |s: &State| {
            s.poses[front].position().dist(target.position()) <= tol_p
                && symmetric_angle_diff(s.poses[front].theta, target.theta, g.symmetry).abs()
                    <= tol_r
        };
        let metric = |s: &State, q: &Pose2| {
            s.poses[front].position().dist(q.position())
                + KRRT_ANGLE_WEIGHT
                    * symmetric_angle_diff(s.poses[front].theta, q.theta, g.symmetry).abs()
        };
        // the tree's node nearest `q` by `metric` (the root of an empty tree)
        let nearest = |nodes: &[Node], q: &Pose2| {
            (0..nodes.len())
                .min_by(|&a, &b| metric(&nodes[a].state, q).total_cmp(&metric(&nodes[b].state, q)))
                .unwrap_or(0)
        };
        let start_pos = nodes[0].state.poses[front].position();
        let span = start_pos.dist(target.position()) * 0.5 + 0.1;
        let mid = start_pos.lerp(target.position(), 0.5);
        let mut found = None;
        // the tree's least distance to the target, and whether the node that set it is to be
        // expanded toward the target next (`krrt_greedy`)
        let mut best_to_target = metric(&nodes[0].state, target);
        let mut greedy = false;
        for _ in 0..self.params.krrt_nodes {
            if self.budget.exhausted(&self.counters) {
                break;
            }
            let sample = if std::mem::take(&mut greedy) || self.rng.random::<f64>() < KRRT_GOAL_BIAS
            {
                *target
            } else {
                Pose2::new(
                    mid.x + self.rng.random_range(-span..=span),
                    mid.y + self.rng.random_range(-span..=span),
                    self.rng
                        .random_range(-std::f64::consts::PI..std::f64::consts::PI),
                )
            };
            let near = nearest(&nodes, &sample);
            let mut best: Option<(State, Pose2, f64)> = None;
            // the steering control (the end-effector moved so the front object heads for the
            // sample, see `krrt_pursuit`) and random ones; the outcome nearest the sample is kept
            // and, with `krrt_heading_control`, the second control by the heading rule
            let steer = |pursuit: f64| {
                let ee = nodes[near].ee;
                let fp = nodes[near].state.poses[front];
                let rel = (sample.position() - fp.position()).rotated(-ee.theta);
                let heading = symmetric_angle_diff(fp.theta, sample.theta, g.symmetry);
                let (forward, turn) = if pursuit > 0.0 {
                    let far = (rel.norm() / pursuit).min(1.0);
                    (rel.norm(), far * rel.y.atan2(rel.x) + (1.0 - far) * heading)
                } else {
                    (rel.x, heading)
                };
                (
                    forward.clamp(0.005, 0.04),
                    (0.5 * rel.y).clamp(-0.01, 0.01),
                    turn.clamp(-10f64.to_radians(), 10f64.to_radians()),
                )
            };
            let pursuit = self.params.krrt_pursuit;
            let both = pursuit > 0.0 && self.params.krrt_heading_control;
            for c in 0..self.params.krrt_controls {
                let (forward, lateral, rot) = if c == 0 {
                    steer(pursuit)
                } else if c == 1 && both {
                    steer(0.0)
                } else {
                    (
                        self.rng.random_range(0.005..=0.04),
                        self.rng.random_range(-0.01..=0.01),
                        self.rng
                            .random_range(-10f64.to_radians()..=10f64.to_radians()),
                    )
                };
                let mut sim = ExecutionWorld::new(
                    self.task,
                    &nodes[near].state,
                    self.world.clone(),
                    self.seed,
                );
                if !place_down(&mut sim, nodes[near].ee) {
                    continue;
                }
                let ee = nodes[near].ee;
                let v = Vec2::new(forward, lateral).rotated(ee.theta);
                let dur = (v.norm() / sim.params().push_speed)
                    .max(rot.abs())
                    .max(1e-3);
                sim.command_velocity(v / dur, rot / dur, dur);
                self.counters.rollouts += 1;
                self.counters.sim_steps += sim.totals().steps;
                let s = sim.true_state();
                if !self.task.valid(&s) {
                    continue;
                }
                let d = metric(&s, &sample);
                if best.as_ref().is_none_or(|b| d < b.2) {
                    best = Some((s, sim.pusher_pose(), d));
                }
            }
            let Some((s, ee, _)) = best else { continue };
            let done = close(&s);
            let to_target = metric(&s, target);
            if to_target < best_to_target {
                best_to_target = to_target;
                greedy = self.params.krrt_greedy;
            }
            nodes.push(Node {
                state: s,
                ee,
                parent: near,
            });
            self.counters.nodes += 1;
            if done {
                found = Some(nodes.len() - 1);
                break;
            }
        }
        if trace_on() {
            let (mut dp, mut dr) = (f64::INFINITY, f64::INFINITY);
            for n in &nodes {
                let d = n.state.poses[front].position().dist(target.position());
                if d < dp {
                    dp = d;
                    dr = symmetric_angle_diff(n.state.poses[front].theta, target.theta, g.symmetry)
                        .abs();
                }
            }
            trace(format_args!(
                "krrt {chain:?}: {} after {} nodes; nearest {:.3} m, {:.1} deg off; start {:.3} m",
                if found.is_some() { "reached" } else { "failed" },
                nodes.len(),
                dp,
                dr.to_degrees(),
                start_pos.dist(target.position())
            ));
        }
        // a tree that did not reach the target ends at its node nearest it, when that is
        // `krrt_min_progress` nearer than the start: PUSH docks again from there
        let (end, reached) = match found {
            Some(k) => (k, true),
            None => {
                let k = nearest(&nodes, target);
                let gained = metric(&nodes[0].state, target) - metric(&nodes[k].state, target);
                if gained < self.params.krrt_min_progress {
                    return None;
                }
                (k, false)
            }
        };
        let mut k = end;
        let mut path = Vec::new();
        while nodes[k].parent != usize::MAX {
            path.push(nodes[k].ee);
            k = nodes[k].parent;
        }
        path.reverse();
        // replay the controls in the docked world so it ends where the tree did
        w.push_path(&path);
        Some(KrrtPath { path, reached })
    }

    /// A robot push's plan steps: the transit to its start, then the push, which the model
    /// predicts ends at `after`.
    fn robot_push_steps(
        &self,
        transit: Vec<Pose2>,
        push: RobotPush,
        after: &State,
    ) -> Vec<PlannedStep> {
        vec![
            PlannedStep {
                step: PlanStep::Transit(Transit {
                    path: transit,
                    lifted: !self.planar(),
                }),
                predicted: None,
            },
            PlannedStep {
                step: PlanStep::Push(push),
                predicted: Some(after.clone()),
            },
        ]
    }

    /// Where along `path` (arc length) the point nearest `p` lies, and that point.
    fn project(path: &[Pose2], p: Vec2) -> (f64, Vec2) {
        let mut best = (f64::INFINITY, 0.0, p);
        let mut acc = 0.0;
        for w in path.windows(2) {
            let (a, b) = (w[0].position(), w[1].position());
            let ab = b - a;
            let len = ab.norm();
            let t = if len > 0.0 {
                ((p - a).dot(ab) / (len * len)).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let q = a + ab * t;
            let d = q.dist(p);
            if d < best.0 {
                best = (d, acc + t * len, q);
            }
            acc += len;
        }
        (best.1, best.2)
    }

    /// The pose at arc length `s` along `path` and the path's direction there.
    fn at_arc(path: &[Pose2], s: f64) -> (Vec2, Vec2) {
        let mut acc = 0.0;
        for w in path.windows(2) {
            let (a, b) = (w[0].position(), w[1].position());
            let len = a.dist(b);
            if acc + len >= s && len > 0.0 {
                let t = ((s - acc) / len).clamp(0.0, 1.0);
                return (a.lerp(b, t), (b - a) / len);
            }
            acc += len;
        }
        let n = path.len();
        let dir = if n >= 2 {
            (path[n - 1].position() - path[n - 2].position()).normalized()
        } else {
            Vec2::new(1.0, 0.0)
        };
        (path.last().map(|p| p.position()).unwrap_or_default(), dir)
    }

    /// Where object `new` joins the back of a chain whose rear object is `rear`, pushed
    /// along `dir`: face to face behind it along the rear's own axis nearest `dir` (a chain
    /// is lined up in its objects' frame, as the pushing policy's chain grid is), with the
    /// rear's orientation (Alg. 4: docking poses keep the frontal object's rotation).
    fn join_pose(&self, s: &State, rear: usize, new: usize, dir: Vec2) -> Pose2 {
        let rp = s.poses[rear];
        let u = chain_axis(&rp, dir);
        let sym = self.task.objects[new].shape.symmetry;
        let theta = nearest_equivalent(rp.theta, s.poses[new].theta, sym);
        let np = Pose2::from_parts(s.poses[new].position(), theta);
        Pose2::from_parts(
            rp.position() - u * self.spacing(rear, &rp, new, &np, u),
            theta,
        )
    }

    /// Distance from the front object's centre to that of `new` joined behind `chain`
    /// (rear first) along `dir`.
    fn chain_length(&self, s: &State, chain: &[usize], new: usize, dir: Vec2) -> f64 {
        let mut d = 0.0;
        let mut order: Vec<usize> = chain.iter().rev().copied().collect();
        order.push(new);
        for w in order.windows(2) {
            let u = chain_axis(&s.poses[w[0]], dir);
            d += self.spacing(w[0], &s.poses[w[0]], w[1], &s.poses[w[1]], u);
        }
        d
    }

    /// Centre distance of two objects lined up along `dir`, `a` ahead of `b`.
    fn spacing(&self, a: usize, pa: &Pose2, b: usize, pb: &Pose2, dir: Vec2) -> f64 {
        extent_behind(self.task, a, pa, dir) + extent_behind(self.task, b, pb, -dir) + JOIN_GAP
    }

    /// NESTED-PUSH (Alg. 3) of the ordered list `l` (rear first, front last).
    pub(crate) fn nested_push(
        &mut self,
        cfg: &Config,
        l: &[usize],
        placed: &[usize],
    ) -> Option<(Segment, Config)> {
        let n = l.len();
        let front = *l.last()?;
        let goal = |k: usize, me: &Self| me.goals[k].pose;
        // line 5: the front object alone along π_main
        let Some((main, main_end)) = self.push(cfg, &[front], &goal(front, self), placed) else {
            if n > 1 {
                trace(format_args!(
                    "{l:?}: line 5 failed (the front object alone to its goal)"
                ));
            }
            return None;
        };
        if n == 1 {
            return Some((main, main_end));
        }
        let mut main_path = vec![cfg.state.poses[front]];
        for st in &main.steps {
            if let PlanStep::PolicyPush(p) = &st.step {
                main_path.extend(p.path.iter().copied());
            } else if let PlanStep::Push(_) = &st.step {
                if let Some(s) = &st.predicted {
                    main_path.push(s.poses[front]);
                }
            }
        }
        let total = path_length(&main_path);
        let mut seg = Segment::default();
        let mut cur = cfg.clone();
        let mut chain = vec![front];
        for i in (0..n - 1).rev() {
            let new = l[i];
            let fp = cur.state.poses[front];
            let (s_front, _) = Self::project(&main_path, fp.position());
            let (_, v) = Self::at_arc(&main_path, s_front);
            // chain length from the front's centre to the new object's
            let d_chain = self.chain_length(&cur.state, &chain, new, v);
            // NEAREST-POSE on π_main and RDV-POSE ahead of it
            let (mut s_q, _) = Self::project(&main_path, cur.state.poses[new].position());
            if self.params.nearest_rrt {
                s_q = self.nearest_by_rrt(&cur, new, &main_path, s_q, placed);
            }
            let s_rdv = s_q + d_chain;
            let rdv = (s_rdv > s_front + 0.01 && s_rdv < total - 0.01).then(|| {
                let (r, _) = Self::at_arc(&main_path, s_rdv);
                Pose2::from_parts(r, fp.theta)
            });
            let mut joined = vec![new];
            joined.extend(&chain);
            // option (a): DOCKING-POSE right behind the chain's rear, then the chain on to
            // the rendezvous
            let a = {
                let dock1 = self.join_pose(&cur.state, chain[0], new, v);
                self.push_join(&cur, new, &dock1, placed)
                    .and_then(|(s1, c1)| match &rdv {
                        Some(r) => self
                            .push(&c1, &joined, r, placed)
                            .map(|(s2, c2)| (s1.then(s2), c2)),
                        None => Some((s1, c1)),
                    })
            };
            // option (b): the chain to RDV-POSE, then the object to NEAREST-POSE on π_main,
            // which is behind the chain's rear as the chain ended up there
            let b = rdv.and_then(|r| {
                self.push(&cur, &chain, &r, placed).and_then(|(s3, c3)| {
                    let (s_r, _) = Self::project(&main_path, c3.state.poses[front].position());
                    let (_, vr) = Self::at_arc(&main_path, s_r);
                    let dock2 = self.join_pose(&c3.state, chain[0], new, vr);
                    self.push_join(&c3, new, &dock2, placed)
                        .map(|(s4, c4)| (s3.then(s4), c4))
                })
            });
            let (s, c) = match (a, b) {
                (Some(a), Some(b)) => {
                    if a.0.cost <= b.0.cost {
                        a
                    } else {
                        b
                    }
                }
                (Some(a), None) => a,
                (None, Some(b)) => b,
                (None, None) => {
                    trace(format_args!(
                        "{l:?}: object {new} joins the chain by neither option"
                    ));
                    return None;
                }
            };
            seg = seg.then(s);
            cur = c;
            chain = joined;
        }
        // line 23: the whole chain until the front object is at its goal
        let Some((s_all, c_all)) = self.push(&cur, &chain, &goal(front, self), placed) else {
            trace(format_args!(
                "{l:?}: line 23 failed (the chain to the front object's goal)"
            ));
            return None;
        };
        seg = seg.then(s_all);
        cur = c_all;
        // lines 25–30: every other object alone, the ones ahead of it placed
        let mut placed2 = placed.to_vec();
        for i in (0..n - 1).rev() {
            placed2.push(l[i + 1]);
            // the chain may have left it at its goal already
            if self.well_placed(l[i], &cur.state) {
                continue;
            }
            let direct = self.push(&cur, &[l[i]], &goal(l[i], self), &placed2);
            let Some((s_i, c_i)) =
                direct.or_else(|| self.push_leaving(&cur, l[i], l[i + 1], &placed2))
            else {
                trace(format_args!(
                    "{l:?}: line 27 failed (object {} alone to its goal)",
                    l[i]
                ));
                return None;
            };
            seg = seg.then(s_i);
            cur = c_i;
        }
        // kept only when cheaper than pushing the same objects one by one in the same
        // order, the front one first along π_main as line 5 did: a chain that needs long
        // detours to form, or a rear object that nudged the front one off its goal, can
        // cost more than it saves
        let mut singles = main.cost;
        let mut alone = main_end;
        let mut placed3 = placed.to_vec();
        placed3.push(front);
        for &k in l[..n - 1].iter().rev() {
            match self.push(&alone, &[k], &goal(k, self), &placed3) {
                Some((s_k, c_k)) => {
                    singles += s_k.cost;
                    alone = c_k;
                    placed3.push(k);
                }
                None => {
                    singles = f64::INFINITY;
                    break;
                }
            }
        }
        trace(format_args!(
            "{l:?}: placed, {:.2} m of travel against {:.2} m pushed one by one (expected saving {:.2} m)",
            seg.cost,
            singles,
            expected_saving(self.task, &cfg.state, &self.goals, l[0], front)
        ));
        (seg.cost <= singles).then_some((seg, cur))
    }

    /// Line 27 for an object `rear` that the chain left pressed against the back of the
    /// placed object `front`: nothing can push it straight back from there (the end-effector
    /// would have to be between the two), and a push that leaves sideways or around
    /// `front` tends to nudge it. So `rear` is pushed to its goal with its path still clear
    /// of `front` but `front` allowed to move, and `front` is then pushed back to its goal
    /// if it left it. `None` unless both end at their goals, the other placed objects
    /// undisturbed.
    fn push_leaving(
        &mut self,
        cur: &Config,
        rear: usize,
        front: usize,
        placed: &[usize],
    ) -> Option<(Segment, Config)> {
        if gap_between(self.task, &cur.state, rear, front) > LEAVING_GAP {
            return None;
        }
        let others: Vec<usize> = placed.iter().copied().filter(|&k| k != front).collect();
        let goal_r = self.goals[rear].pose;
        let (s_r, c_r) = self.push_avoiding(cur, &[rear], &goal_r, &others, &[front])?;
        if self.at_goal(front, &c_r.state) {
            return Some((s_r, c_r));
        }
        let mut back = others;
        back.push(rear);
        let goal_f = self.goals[front].pose;
        let (s_f, c_f) = self.push(&c_r, &[front], &goal_f, &back)?;
        Some((s_r.then(s_f), c_f))
    }

    /// NEAREST-POSE by RRT*: among points of π_main within 20 cm (arc) of the projection,
    /// every 5 cm, the one the object reaches by the shortest RRT* path.
    fn nearest_by_rrt(
        &mut self,
        cur: &Config,
        new: usize,
        main_path: &[Pose2],
        s_proj: f64,
        placed: &[usize],
    ) -> f64 {
        let blockers = Blockers {
            task: self.task,
            state: &cur.state,
            objects: placed,
        };
        let rrt = self.rrt();
        let mut best = (f64::INFINITY, s_proj);
        for k in -4..=4 {
            let s = s_proj + 0.05 * k as f64;
            if s < 0.0 {
                continue;
            }
            let (q, _) = Self::at_arc(main_path, s);
            let target = Pose2::from_parts(q, cur.state.poses[new].theta);
            if let Some(p) = object_path(&blockers, new, &target, &rrt, &mut self.rng, self.budget)
            {
                let len = path_length(&p);
                if len < best.0 {
                    best = (len, s);
                }
            }
        }
        best.1
    }

    /// Whether the fence, from `cfg`, reaches a free docking pose for pushing object `j`
    /// to its goal along the straight line there (the docking poses PUSH tries first:
    /// path-oriented, flush, then random within ±45°, each centred and slid).
    fn dockable(&mut self, cfg: &Config, j: usize) -> bool {
        let waypoints = resample(
            &[cfg.state.poses[j], self.goals[j].pose],
            self.params.horizon_length,
        );
        waypoints.is_empty() || self.dock(cfg, &[j], &waypoints).is_some()
    }

    /// Whether the fence can push object `j` at `cfg` back toward its goal, as far as the
    /// static obstacles and the other objects tell without a transit: for some push heading
    /// within 45° of the way to its goal, the fence docked behind the object (centred or
    /// slid along the face) is clear, and the object moved [`WORK_SHIFT`] that way stays
    /// clear of the static obstacles. What [`Self::dockable`] misses against a wall: a
    /// docking pose may be free there for a push at a slant into the wall, which does not
    /// move the object.
    fn way_back_clear(&self, cfg: &Config, j: usize) -> bool {
        let p = cfg.state.poses[j];
        let base = (self.goals[j].pose.position() - p.position()).angle();
        let all: Vec<usize> = (0..self.task.len()).collect();
        let objects = Blockers {
            task: self.task,
            state: &cfg.state,
            objects: &all,
        };
        let statics = Blockers {
            task: self.task,
            state: &cfg.state,
            objects: &[],
        };
        (-3..=3).any(|k| {
            let heading = base + f64::from(k) * std::f64::consts::PI / 12.0;
            let u = Vec2::from_angle(heading);
            let shifted = Pose2::from_parts(p.position() + u * WORK_SHIFT, p.theta);
            statics.object_free(j, &shifted, crate::paths::CONTACT)
                && self
                    .policy
                    .slid_dock_poses(&p, heading, 1)
                    .iter()
                    .any(|dock| objects.pusher_free(dock, 0.0))
        })
    }

    /// A preparatory push (corral's, see the module docs): the fence boxed in by the loose
    /// objects, so that it docks for the goal pushes of only some of the objects in `rem`,
    /// or none, pushes one of them [`OPENING_STEPS`] in one of [`OPENING_HEADINGS`]
    /// directions (avoiding `placed`). Of those it can dock for, the one after which it
    /// docks for the most objects of `rem` — more than before — is returned, the shortest
    /// travel on a tie, with how many it docks for then. `None` when no such push opens
    /// anything.
    fn opening_push(
        &mut self,
        cfg: &Config,
        rem: &[usize],
        placed: &[usize],
    ) -> Option<(Segment, Config, usize)> {
        let now = rem.iter().filter(|&&j| self.dockable(cfg, j)).count();
        if now == rem.len() {
            return None;
        }
        let mut best: Option<(Segment, Config, usize)> = None;
        for &k in rem {
            let p = cfg.state.poses[k];
            for h in 0..OPENING_HEADINGS {
                let u =
                    Vec2::from_angle(std::f64::consts::TAU * h as f64 / OPENING_HEADINGS as f64);
                for d in OPENING_STEPS {
                    if self.budget.exhausted(&self.counters) {
                        return best;
                    }
                    let target = Pose2::from_parts(p.position() + u * d, p.theta);
                    let Some((seg, next)) = self.push(cfg, &[k], &target, placed) else {
                        continue;
                    };
                    let opened = rem.iter().filter(|&&j| self.dockable(&next, j)).count();
                    let better = best
                        .as_ref()
                        .is_none_or(|b| opened > b.2 || (opened == b.2 && seg.cost < b.0.cost));
                    if opened > now && better {
                        best = Some((seg, next, opened));
                    }
                }
            }
        }
        if let Some((seg, _, opened)) = &best {
            trace(format_args!(
                "opening push ({:.2} m): the fence docks for {opened} of {} objects, against {now}",
                seg.cost,
                rem.len()
            ));
        }
        best
    }
}

impl Pusher<'_> {
    /// An escape push (corral's, the last of the preparatory pushes): the fence stands where
    /// no transit leaves — boxed into a bin's corner by loose objects and the walls, no
    /// planar path home — so the preparatory and turning pushes, which start with a transit,
    /// cannot start. It slides straight from where it stands, its heading kept,
    /// [`ESCAPE_STEPS`] in one of [`ESCAPE_HEADINGS`] directions, shoving the loose objects
    /// in its way, clear of the walls (as the policy's guard keeps it) and with every
    /// placed object kept at its goal. The first slide, shortest first, after which a
    /// transit leads home is returned. `None` when one does already, or no slide frees it.
    fn escape_push(
        &mut self,
        cfg: &Config,
        home: &Pose2,
        placed: &[usize],
    ) -> Option<(Segment, Config)> {
        let all: Vec<usize> = (0..self.task.len()).collect();
        let boxed_in = |c: &Config| {
            let blockers = Blockers {
                task: self.task,
                state: &c.state,
                objects: &all,
            };
            transit_path(&blockers, &c.ee, home, &TransitParams::default()).is_none()
        };
        if !self.planar() || !boxed_in(cfg) {
            return None;
        }
        let mut tried = 0usize;
        for d in ESCAPE_STEPS {
            for h in 0..ESCAPE_HEADINGS {
                if self.budget.exhausted(&self.counters) {
                    return None;
                }
                let u = Vec2::from_angle(std::f64::consts::TAU * h as f64 / ESCAPE_HEADINGS as f64);
                if !slide_clear(self.task, &cfg.ee, u, d) {
                    continue;
                }
                let mut w =
                    ExecutionWorld::new(self.task, &cfg.state, self.world.clone(), self.seed);
                if !place_down(&mut w, cfg.ee) {
                    return None;
                }
                let end = Pose2::from_parts(cfg.ee.position() + u * d, cfg.ee.theta);
                w.push_path(&[end]);
                tried += 1;
                self.counters.rollouts += 1;
                self.counters.sim_steps += w.totals().steps;
                let s = w.true_state();
                if !self.task.valid(&s)
                    || !placed.iter().all(|&j| self.stays_placed(j, &cfg.state, &s))
                {
                    continue;
                }
                let next = Config {
                    ee: w.pusher_pose(),
                    state: s,
                };
                if boxed_in(&next) {
                    continue;
                }
                self.counters.nodes += 1;
                let travel = w.totals().push_travel_m;
                trace(format_args!(
                    "escape push ({travel:.2} m, {:.0} deg): the boxed-in fence has a way home after it, of {tried} slides tried",
                    u.angle().to_degrees()
                ));
                let seg = Segment {
                    steps: vec![PlannedStep {
                        step: PlanStep::Push(RobotPush {
                            object: None,
                            start: cfg.ee,
                            path: vec![end],
                        }),
                        predicted: Some(next.state.clone()),
                    }],
                    cost: travel,
                    nested: 0,
                    placements: Vec::new(),
                };
                return Some((seg, next));
            }
        }
        trace(format_args!(
            "escape push: none of {tried} slides of the boxed-in fence gives it a way home"
        ));
        None
    }
}

impl Pusher<'_> {
    /// Object `k`'s heading error at `s`: how far (rad, up to its symmetry) it is turned
    /// from its goal.
    fn heading_error(&self, k: usize, s: &State) -> f64 {
        let g = &self.goals[k];
        symmetric_angle_diff(s.poses[k].theta, g.pose.theta, g.symmetry).abs()
    }

    /// A turning push (corral's, see the module docs): of the objects in `rem` turned at
    /// least [`TURN_MIN_ERROR`] from their goals, one is pushed straight by the fence
    /// against one end of a face, so that it pivots. The fence is put against the object
    /// in [`TURN_HEADINGS`] directions from its body axis, slid toward either end of the
    /// face so that it covers [`TURN_COVER`] shares of it, and pushed [`TURN_STEPS`]
    /// straight ahead, each simulated in the model. Of the pushes after which the object is
    /// at least [`TURN_MIN_GAIN`] nearer its goal heading, `placed` undisturbed, and that
    /// the fence reaches by a clear transit, the one of the largest gain is returned (the
    /// shortest on a tie).
    ///
    /// An object less turned, within [`SETTLE_NEAR`] of its goal but not at it (wedged in
    /// its slot between placed neighbours, turned or shifted just past its tolerance, where
    /// no object path leads out and back in; or square to its slot but shifted along a
    /// bin's wall, where the fence centred on its face overlaps the wall), gets a *settling
    /// push* instead: the fence square to one of the goal's faces or at a multiple of 22.5°
    /// from them, centred or slid by [`SETTLE_LATERALS`], pushed [`SETTLE_STEPS`] (and the
    /// rest of the way plus [`SETTLE_BEYOND`] from farther off); in any direction when the
    /// object is within its position tolerance (a flat fence presses it square as it moves
    /// it), otherwise within [`SETTLE_MAX_ANGLE`] of the way to its goal. One that leaves
    /// the object at its goal is taken when no pivot is, the one that leaves it nearest
    /// first; the settling pushes are simulated only when no pivot passes its checks.
    ///
    /// Both are robot pushes (the pusher's path executed as planned), not policy pushes:
    /// the policy drives an object along a path, and these have none.
    fn turning_push(
        &mut self,
        cfg: &Config,
        rem: &[usize],
        placed: &[usize],
    ) -> Option<(Segment, Config)> {
        let all: Vec<usize> = (0..self.task.len()).collect();
        let blockers = Blockers {
            task: self.task,
            state: &cfg.state,
            objects: &all,
        };
        let half_fence = match self.task.pusher {
            corral_core::scene::Pusher::Fence { width, .. } => 0.5 * width,
            _ => return None,
        };
        // pivots first; the settling pushes are simulated only when no pivot passes its
        // checks (a settling push only where no pivot is taken). Within each, the
        // placements kept first, then the largest turn (the nearest landing for settling
        // pushes), then the shortest push.
        let (mut tried, mut candidates) = (0usize, 0usize);
        let mut chosen = None;
        for settle in [false, true] {
            let (mut found, n) =
                self.turn_tries(cfg, rem, placed, settle, half_fence, &blockers)?;
            tried += n;
            candidates += found.len();
            found.sort_by(|a, b| {
                a.nudges
                    .cmp(&b.nudges)
                    .then(b.gain.total_cmp(&a.gain))
                    .then(a.travel.total_cmp(&b.travel))
            });
            chosen = found
                .into_iter()
                .take(TURN_CHECKS)
                .find_map(|t| self.checked_turn(cfg, t, placed, &blockers));
            if chosen.is_some() {
                break;
            }
        }
        let Some((turn, transit, transit_m)) = chosen else {
            trace(format_args!(
                "turning push: none of {tried} pushes tried ({candidates} turning an object {:.0} deg or more toward its goal heading or settling one at it) is taken",
                TURN_MIN_GAIN.to_degrees()
            ));
            return None;
        };
        self.counters.nodes += 1;
        let k = turn.object;
        if trace_on() {
            let what = if turn.settles {
                format!("settling push of {k}: at its goal")
            } else {
                format!(
                    "turning push of {k}: {:.0} deg nearer its goal heading",
                    turn.gain.to_degrees()
                )
            };
            trace(format_args!(
                "{what} ({:.2} m), of {tried} pushes tried{}",
                transit_m + turn.travel,
                if turn.nudges {
                    ", nudging a placed object"
                } else {
                    ""
                }
            ));
        }
        let steps = self.robot_push_steps(
            transit,
            RobotPush {
                object: Some(self.task.objects[k].id),
                start: turn.start,
                path: vec![turn.end.ee],
            },
            &turn.end.state,
        );
        let seg = Segment {
            steps,
            cost: transit_m + turn.travel,
            nested: 0,
            placements: Vec::new(),
        };
        Some((seg, turn.end))
    }

    /// The pivots (`settle` false) or the settling pushes (`settle` true) of
    /// [`Pusher::turning_push`] for the objects of `rem`, each simulated in the model, with
    /// `placed` kept, their fence poses free of `blockers` (every object at `cfg`); and how
    /// many pushes were simulated. `None` when the budget runs out.
    fn turn_tries(
        &mut self,
        cfg: &Config,
        rem: &[usize],
        placed: &[usize],
        settle: bool,
        half_fence: f64,
        blockers: &Blockers<'_>,
    ) -> Option<(Vec<TurnTry>, usize)> {
        let mut found: Vec<TurnTry> = Vec::new();
        let mut tried = 0usize;
        for &k in rem {
            let e0 = self.heading_error(k, &cfg.state);
            let g = &self.goals[k];
            let p = cfg.state.poses[k];
            let off0 = p.position().dist(g.pose.position());
            // a pivot for an object turned far from its goal; a settling push for one at
            // its slot but turned or shifted just past the tolerance
            if (e0 < TURN_MIN_ERROR) != settle
                || settle && (off0 > SETTLE_NEAR || self.at_goal(k, &cfg.state))
            {
                continue;
            }
            let (pos_tol, rot_tol) = (g.position_tolerance, g.rotation_tolerance);
            // a pivot's fence is flush on a face of the object and covers one end of it; a
            // settling push's fence is square to the goal's faces, so that it presses the
            // object square as it moves it
            let base = if settle { g.pose.theta } else { p.theta };
            let to_goal = g.pose.position() - p.position();
            for h in 0..TURN_HEADINGS {
                let heading = base + std::f64::consts::TAU * h as f64 / TURN_HEADINGS as f64;
                let dir = Vec2::from_angle(heading);
                // a settling push shifted off its goal moves it toward the goal
                if settle
                    && off0 > SETTLE_ANY_WAY * pos_tol
                    && dir.dot(to_goal) < off0 * SETTLE_MAX_ANGLE.cos()
                {
                    continue;
                }
                // a settling push farther off than its longest step goes the rest of the
                // way along its direction, and a little more (the fence may start short
                // of the object)
                let rest = dir.dot(to_goal);
                let steps: Vec<f64> = if !settle {
                    TURN_STEPS.to_vec()
                } else if rest > SETTLE_STEPS[SETTLE_STEPS.len() - 1] {
                    SETTLE_STEPS
                        .iter()
                        .copied()
                        .chain(SETTLE_BEYOND.iter().map(|b| rest + b))
                        .collect()
                } else {
                    SETTLE_STEPS.to_vec()
                };
                // the object's half-extent along the fence
                let half_face = extent_behind(self.task, k, &p, dir.perp());
                let laterals: Vec<f64> = if settle {
                    SETTLE_LATERALS.to_vec()
                } else {
                    TURN_COVER
                        .iter()
                        .flat_map(|cover| {
                            [1.0, -1.0]
                                .map(|side| side * (half_fence + half_face * (1.0 - 2.0 * cover)))
                        })
                        .collect()
                };
                for lateral in laterals {
                    let start = self.policy.slid_dock_pose(&p, heading, lateral);
                    if !blockers.pusher_free(&start, 0.0) {
                        continue;
                    }
                    for &d in &steps {
                        if self.budget.exhausted(&self.counters) {
                            return None;
                        }
                        // the kinematic fence would pass through a wall in the physics
                        if !slide_clear(self.task, &start, dir, d) {
                            continue;
                        }
                        let Some(mut w) = self.docked_world(cfg, &start) else {
                            continue;
                        };
                        w.push_path(&[Pose2::from_parts(start.position() + dir * d, heading)]);
                        tried += 1;
                        self.counters.rollouts += 1;
                        self.counters.sim_steps += w.totals().steps;
                        let s = w.true_state();
                        if !self.task.valid(&s) {
                            continue;
                        }
                        // a pivot turns the object at least TURN_MIN_GAIN toward its goal
                        // heading; a settling push leaves it at its goal (ranked by how near
                        // it lands)
                        let e1 = self.heading_error(k, &s);
                        let gain = if settle {
                            let off1 = s.position(k).dist(g.pose.position());
                            if off1 > pos_tol || e1 > rot_tol {
                                continue;
                            }
                            -(off1 / pos_tol).max(e1 / rot_tol)
                        } else {
                            if e0 - e1 < TURN_MIN_GAIN {
                                continue;
                            }
                            e0 - e1
                        };
                        // every placed object kept at its goal, or nudged by at most
                        // RELEASE_NUDGE and turned within its goal tolerance (the plan
                        // after the push places it again)
                        let mut nudges = false;
                        let kept = placed.iter().all(|&j| {
                            if self.stays_placed(j, &cfg.state, &s) {
                                return true;
                            }
                            nudges = true;
                            let moved = s.poses[j].position().dist(cfg.state.poses[j].position());
                            let turned = symmetric_angle_diff(
                                s.poses[j].theta,
                                cfg.state.poses[j].theta,
                                self.goals[j].symmetry,
                            );
                            moved <= RELEASE_NUDGE
                                && turned.abs() <= self.goals[j].rotation_tolerance
                        });
                        if kept {
                            found.push(TurnTry {
                                nudges,
                                settles: settle,
                                gain,
                                travel: w.totals().push_travel_m,
                                object: k,
                                start,
                                end: Config {
                                    ee: w.pusher_pose(),
                                    state: s,
                                },
                            });
                        }
                    }
                }
            }
        }
        Some((found, tried))
    }

    /// Turning push `t` with its transit from `cfg`, when it passes the checks of
    /// [`Pusher::turning_push`]: the turned object left where the fence can push it back,
    /// every nudged placement one that can be pushed back, and a clear transit.
    fn checked_turn(
        &mut self,
        cfg: &Config,
        t: TurnTry,
        placed: &[usize],
        blockers: &Blockers<'_>,
    ) -> Option<(TurnTry, Vec<Pose2>, f64)> {
        // the turned object not carried away from its goal where the fence cannot get
        // behind it to push it back (shoved against a wall past its slot), nor left
        // square to its goal (so that no turning push works it any more) where no push
        // moves it back (pressed into a bin's corner)
        let k = t.object;
        let goal = self.goals[k].pose.position();
        let off = t.end.state.position(k).dist(goal);
        let drift = off - cfg.state.position(k).dist(goal);
        let square_off = self.heading_error(k, &t.end.state) < TURN_MIN_ERROR && off > WORK_NEAR;
        if square_off && !self.way_back_clear(&t.end, k) {
            trace(format_args!(
                "turning push of {k}: square off its goal with no way back"
            ));
            return None;
        }
        if (drift > TURN_MAX_DRIFT || square_off) && !self.dockable(&t.end, k) {
            trace(format_args!(
                "turning push of {k}: carried {drift:.3} m off with no dock"
            ));
            return None;
        }
        // a nudged placement must be one that can be pushed back: a path to its goal
        // clear of the other placements, and a docking pose for the fence (not shoved
        // into a corner it cannot get behind)
        let nudged: Vec<usize> = placed
            .iter()
            .copied()
            .filter(|&j| !self.at_goal(j, &t.end.state))
            .collect();
        let rrt = self.rrt();
        let pushed_back = nudged.iter().all(|&j| {
            let others: Vec<usize> = placed.iter().copied().filter(|&i| i != j).collect();
            let around = Blockers {
                task: self.task,
                state: &t.end.state,
                objects: &others,
            };
            let goal = self.goals[j].pose;
            object_path(&around, j, &goal, &rrt, &mut self.rng, self.budget).is_some()
                && self.dockable(&t.end, j)
        });
        if !pushed_back {
            trace(format_args!(
                "turning push of {k}: a nudged placement {nudged:?} cannot be pushed back"
            ));
            return None;
        }
        let transit = if self.planar() {
            let Some(path) = transit_path(blockers, &cfg.ee, &t.start, &TransitParams::default())
            else {
                trace(format_args!("turning push of {k}: no transit"));
                return None;
            };
            path
        } else {
            vec![cfg.ee, t.start]
        };
        let Some((transit_m, steps)) = self.transit_clear(cfg, &transit, &t.start) else {
            trace(format_args!(
                "turning push of {k}: the transit is not clear"
            ));
            return None;
        };
        self.counters.sim_steps += steps;
        Some((t, transit, transit_m))
    }
}

/// A turning push simulated in the model ([`Pusher::turning_push`]).
struct TurnTry {
    /// Whether it nudges a placed object off its goal (by at most [`RELEASE_NUDGE`]).
    nudges: bool,
    /// Whether it is a settling push, which leaves its object at its goal.
    settles: bool,
    /// For a pivot, how much nearer its goal heading it turns the object (rad); for a
    /// settling push, minus the larger of its position and heading errors after it, each
    /// as a share of its tolerance.
    gain: f64,
    /// The push's travel (m).
    travel: f64,
    /// The object turned.
    object: usize,
    /// Where the fence is lowered.
    start: Pose2,
    /// The end-effector and the objects after the push.
    end: Config,
}

/// Turning pushes, best first, that are checked (the turned object left where the fence can
/// push it back toward its goal, the transit, and for a nudge the docking for pushing the
/// nudged object back) before none is taken.
const TURN_CHECKS: usize = 8;

/// Heading error from which an object is a candidate for a turning push
/// ([`Pusher::turning_push`]) (rad): 20°, twice the goal tolerance.
const TURN_MIN_ERROR: f64 = 20.0 * std::f64::consts::PI / 180.0;

/// How much farther from its goal a turning push may leave the object it turns (m)
/// without the fence docking for its push back ([`Pusher::turning_push`]).
const TURN_MAX_DRIFT: f64 = 0.015;
/// How far [`Pusher::way_back_clear`] moves an object toward its goal for its clearance
/// test (m).
const WORK_SHIFT: f64 = 0.02;
/// How near its goal position an object left square to its goal by a turning push is at its
/// slot, so that the fence need not push it back (m): twice the tasks' 1 cm position
/// tolerance.
const WORK_NEAR: f64 = 0.02;

/// Least turn toward its goal heading that a turning push must give (rad): 10°.
const TURN_MIN_GAIN: f64 = 10.0 * std::f64::consts::PI / 180.0;

/// Directions of a turning push, every 22.5° from the object's body x axis: square to its
/// faces and onto its corners.
const TURN_HEADINGS: usize = 16;

/// Shares of a face that the fence of a turning push covers, from one end: three quarters,
/// half and a quarter of it (the smaller, the larger the lever).
const TURN_COVER: [f64; 3] = [0.75, 0.5, 0.25];

/// Lengths of a turning push (m).
const TURN_STEPS: [f64; 3] = [0.02, 0.04, 0.06];

/// Lengths of a settling push (m): the fence starts against the object, so the object moves
/// about as far.
const SETTLE_STEPS: [f64; 4] = [0.005, 0.01, 0.02, 0.03];

/// Where the fence of a settling push is slid along its face (m): centred, and by 1–4 cm
/// either way. The 12 cm fence slid 4 cm still covers most of a 6.5 cm face, and it lets the
/// fence dock beside a wall that the object lies along (a bin's row, shifted along it).
const SETTLE_LATERALS: [f64; 9] = [0.0, 0.01, -0.01, 0.02, -0.02, 0.03, -0.03, 0.04, -0.04];

/// How far from its goal an object may lie for a settling push (m): beyond [`WORK_NEAR`], an
/// object square to its goal slot but shifted along its row (pressed against a wall or
/// shoved with a neighbour), where the 12 cm fence centred on its face would overlap the
/// wall and the policy's grid does not reach a fence slid farther.
const SETTLE_NEAR: f64 = 0.06;

/// A settling push from farther off than the longest of [`SETTLE_STEPS`] is also pushed the
/// rest of the way along its direction plus these (m).
const SETTLE_BEYOND: [f64; 3] = [0.0, 0.005, 0.01];

/// Share of its position tolerance within which an object is settled by pushes in any
/// direction (it is only turned past its tolerance: a push that moves it a few millimetres
/// off the way to its goal presses it square against a neighbour); farther off, only by
/// pushes within [`SETTLE_MAX_ANGLE`] of the way to its goal.
const SETTLE_ANY_WAY: f64 = 1.0;

/// Largest angle between a settling push and the way to the object's goal (rad): 67.5°,
/// three of the 16 headings either side.
const SETTLE_MAX_ANGLE: f64 = 67.5 * std::f64::consts::PI / 180.0;

/// Whether the end-effector sliding `d` (m) from `from` along `u`, its heading kept, stays
/// clear of the static obstacles at every 5 mm ([`pusher_clear_of_obstacles`], the policy's
/// guard): in the physics the kinematic pusher passes through walls, and an arm does not.
fn slide_clear(task: &Task, from: &Pose2, u: Vec2, d: f64) -> bool {
    let n = (d / 0.005).ceil().max(1.0) as usize;
    (1..=n).all(|k| {
        let t = d * k as f64 / n as f64;
        pusher_clear_of_obstacles(
            task,
            &Pose2::from_parts(from.position() + u * t, from.theta),
        )
    })
}

/// Directions of an escape push's slide ([`Pusher::escape_push`]): every 22.5°.
const ESCAPE_HEADINGS: usize = 16;

/// Lengths of an escape push's slide (m), shortest first: a few centimetres free a fence
/// wedged beside an object, 10 cm one boxed in by several.
const ESCAPE_STEPS: [f64; 3] = [0.03, 0.06, 0.1];

/// Directions of the preparatory pushes tried when the fence is boxed in (see
/// [`Pusher::opening_push`]): every 22.5°.
const OPENING_HEADINGS: usize = 16;

/// Lengths of the preparatory pushes tried in each direction (m): about one object's short
/// side and long side, the room a 12 cm fence needs to get by or turn.
const OPENING_STEPS: [f64; 2] = [0.05, 0.1];

/// A rear object this close to the placed object ahead of it may nudge that object on its
/// way to its goal, which is then pushed back (m; see [`Pusher::push_leaving`]).
const LEAVING_GAP: f64 = 0.01;

/// A nested pair's rear object whose goal lies within this distance of where the chain
/// leaves it needs no push back from against the front one (m).
const REAR_LEFT_AT_GOAL: f64 = 0.05;

/// A rear object's goal counts as behind the chain when the way to it from where the chain
/// leaves it points back by more than this sine (about 10° past sideways).
const REAR_BACK_SINE: f64 = 0.17;

/// Expected saving in end-effector travel of pushing `b` behind `a` over pushing each alone
/// (straight-line estimate, see the module docs).
///
/// A rear object that lies ahead of the front one, on its path, cannot get behind it without
/// a detour around it: such a pair saves nothing (its reverse is the one to try).
pub(crate) fn expected_saving(
    task: &Task,
    s: &State,
    goals: &[PoseGoal],
    b: usize,
    a: usize,
) -> f64 {
    let (pa, pb) = (s.position(a), s.position(b));
    let (ga, gb) = (goals[a].pose.position(), goals[b].pose.position());
    let along = (ga - pa).normalized();
    let ahead = (pb - pa).dot(along);
    let lateral = (pb - pa).cross(along).abs();
    if ahead > 0.0 && ahead < pa.dist(ga) && lateral < task.objects[a].shape.size() {
        return f64::NEG_INFINITY;
    }
    // the chain arrives along the goal's body axis nearest its way (see [`chain_path`]) and
    // leaves `b` right behind `a` there: a goal of `b`'s farther back than sideways means
    // pushing `b` back from against `a`, with the fence between them or dragging the placed
    // `a` along
    let ga_pose = goals[a].pose;
    let u = chain_axis(&ga_pose, along);
    let b_end = ga
        - u * (extent_behind(task, a, &ga_pose, u)
            + extent_behind(task, b, &Pose2::from_parts(pb, ga_pose.theta), -u));
    if b_end.dist(gb) > REAR_LEFT_AT_GOAL && (gb - b_end).normalized().dot(u) < -REAR_BACK_SINE {
        return f64::NEG_INFINITY;
    }
    let e = corral_core::geometry::point_segment_distance(pb, pa, ga);
    pb.dist(gb) + ga.dist(pb) - 2.0 * e - ga.dist(gb)
}

/// How far a chain led by object `a` must turn on its way to `a`'s goal (rad): the larger of
/// the angles between the straight line to the goal and the chain's body axis — the one
/// nearest that line at the start, and the same axis (or a symmetric equivalent) at the
/// goal. A chain is pushed along that axis and can turn only gently with it (see
/// [`chain_path`]); a pair whose front object would have to turn far is not worth trying as
/// a nested push.
pub(crate) fn chain_turn(task: &Task, s: &State, goals: &[PoseGoal], a: usize) -> f64 {
    let (pa, ga) = (s.poses[a], goals[a].pose);
    let dir = (ga.position() - pa.position()).normalized();
    let angle = |u: Vec2| u.dot(dir).clamp(-1.0, 1.0).acos();
    // the chain lines up along the start's body axis nearest its way, and that same body
    // axis (or a symmetric equivalent of it) leads at the goal
    let axis = chain_axis(&pa, dir);
    let local = axis.rotated(-pa.theta);
    let sym = task.objects[a].shape.symmetry;
    if sym == 0 {
        // a disk has no faces to keep: its chain turns with the path alone
        return 0.0;
    }
    let period = std::f64::consts::TAU / f64::from(sym);
    let at_goal = (0..sym)
        .map(|k| angle(local.rotated(ga.theta + period * f64::from(k))))
        .fold(f64::INFINITY, f64::min);
    angle(axis).max(at_goal)
}

/// krrt's distance of a state to a target: metres of the front object's position plus this
/// many metres per radian off the target's heading (modulo the goal's symmetry).
const KRRT_ANGLE_WEIGHT: f64 = 0.05;

/// Share of krrt's expansions toward the target itself (goal bias).
const KRRT_GOAL_BIAS: f64 = 0.3;

/// What krrt's kinodynamic RRT returns: the end-effector path to the node it ends at, and
/// whether that node reached the target (else it is the tree's node nearest the target).
struct KrrtPath {
    path: Vec<Pose2>,
    reached: bool,
}

/// The NRS planner (also `mono-nrs` and `krrt`).
pub struct NrsPlanner {
    params: NrsParams,
    policy: Arc<Policy>,
    variant: NrsVariant,
    world: WorldParams,
    /// The last task's home pose, under the task's fingerprint ([`home_key`]): closed-loop
    /// replanning asks for the same task every cycle, and [`home_pose`]'s flood fills cost
    /// up to 0.2 s on a large table.
    home: Option<(Vec<u64>, Pose2)>,
}

/// What [`home_pose`] depends on: the table, the reachable region, the obstacles, the
/// pusher, the objects' shapes, where the task starts them and their goal poses.
fn home_key(task: &Task) -> Vec<u64> {
    use std::hash::{Hash, Hasher};
    let mut k: Vec<f64> = vec![
        task.workspace.min.x,
        task.workspace.min.y,
        task.workspace.max.x,
        task.workspace.max.y,
    ];
    if let Some((a, b)) = task.reachable {
        k.extend([a.x, a.y, b.x, b.y]);
    }
    for ob in &task.obstacles {
        k.push(f64::NAN);
        k.extend(ob.polygon.iter().flat_map(|v| [v.x, v.y]));
    }
    for p in &task.initial.poses {
        k.extend([p.x, p.y, p.theta]);
    }
    for g in task.goal.pose_targets() {
        k.extend([g.object as f64, g.pose.x, g.pose.y, g.pose.theta]);
    }
    // the pusher's and the objects' shapes, by their full description
    let mut h = std::collections::hash_map::DefaultHasher::new();
    format!("{:?}", task.pusher).hash(&mut h);
    for o in &task.objects {
        format!("{:?}", o.shape).hash(&mut h);
    }
    let mut key: Vec<u64> = k.into_iter().map(f64::to_bits).collect();
    key.push(h.finish());
    key
}

impl NrsPlanner {
    /// NRS (or a variant) with the given pushing policy.
    pub fn new(variant: NrsVariant, params: NrsParams, policy: Arc<Policy>) -> Self {
        let world = model_world_params(&policy, &WorldParams::default());
        Self {
            params,
            policy,
            variant,
            world,
            home: None,
        }
    }

    /// The parameters.
    pub fn params(&self) -> &NrsParams {
        &self.params
    }

    /// The pushing policy.
    pub fn policy(&self) -> &Arc<Policy> {
        &self.policy
    }
}

/// Alg. 1's depth-first search, with the best partial path kept for a budget cut.
pub(crate) struct Search<'a> {
    pub(crate) pusher: Pusher<'a>,
    pub(crate) prefix: Segment,
    pub(crate) best: Option<(usize, f64, Segment)>,
    pub(crate) home: Pose2,
    /// Whether the goal poses are packed (some two goal footprints within
    /// [`PACKED_GAP`]): orders the singletons and pairs of [`Search::candidates`].
    pub(crate) packed: bool,
    /// Each object's goal neighbours ([`goal_neighbours`]): a packed layout's slots are
    /// filled so that none is shut in between two filled ones ([`shut_in`]).
    pub(crate) neighbours: Vec<Vec<usize>>,
    /// Each object's goal slot's open sides ([`goal_sides`]): a packed layout's slots are
    /// never closed on all of them ([`enclosed`]).
    pub(crate) sides: Vec<Vec<Side>>,
    /// Only single pushes, whatever the variant (the second search of `compare_singles`).
    pub(crate) singles_only: bool,
    /// Objects at their goals that the first push of the next top-level [`Search::search`]
    /// may move (by at most [`RELEASE_NUDGE`]; its path still avoids them); the rest of the
    /// plan places them again if they left their goals.
    pub(crate) release: Vec<usize>,
    /// Candidates that failed in this run of the search: a push that failed, or one below
    /// which the rest could not be placed. Compared with [`Search::cutoff`].
    pub(crate) failures: usize,
    /// Objects at their goals in the planning call's start state.
    pub(crate) at_start: usize,
    /// The time after which the search stops at its best partial plan, if that places more
    /// than [`Search::at_start`] objects (`krrt_settle_share`); `None`: it never does.
    pub(crate) settle: Option<Budget>,
}

/// The failed candidates (a push that failed, or one below which the rest could not be
/// placed) after which run `run` (0 for the first) of Alg. 1's search gives up and starts
/// over (`base` · 2^run), or `None` for no cutoff: `base` 0, or the last run
/// allowed (`run >= max_restarts`), which searches to the end.
///
/// The search's time is heavy-tailed: the same scene with other random draws is planned in
/// a second or not within minutes, when one object's push fails from every docking pose
/// that the draws give and the search backtracks through the orders of the objects placed
/// before it. Cutoffs that double from run to run (Gomes, Selman and Kautz, "Boosting
/// combinatorial search through randomization", AAAI 1998) bound the time lost in such a
/// tree and keep the search complete in its last run.
pub(crate) fn restart_cutoff(base: usize, run: usize, max_restarts: usize) -> Option<usize> {
    if base == 0 || run >= max_restarts {
        return None;
    }
    let shift = u32::try_from(run).unwrap_or(u32::MAX);
    Some(base.saturating_mul(1usize.checked_shl(shift).unwrap_or(usize::MAX)))
}

/// Goal footprints closer than this make a packed layout (m).
pub(crate) const PACKED_GAP: f64 = 0.02;

/// Whether the goal footprints of objects `a` and `b` lie within [`PACKED_GAP`] of each
/// other, for each pair of objects.
fn goal_footprints_touch(task: &Task, goals: &[PoseGoal]) -> impl Fn(usize, usize) -> bool {
    let parts: Vec<_> = (0..goals.len())
        .map(|k| task.objects[k].shape.world_parts(&goals[k].pose))
        .collect();
    move |a, b| {
        parts[a]
            .iter()
            .any(|p| parts[b].iter().any(|q| p.distance(q) < PACKED_GAP))
    }
}

/// Whether some two goal footprints of `goals` lie within [`PACKED_GAP`] of each other.
pub(crate) fn packed_goals(task: &Task, goals: &[PoseGoal]) -> bool {
    let touch = goal_footprints_touch(task, goals);
    (0..goals.len()).any(|a| (0..a).any(|b| touch(a, b)))
}

/// For each object, the objects whose goal footprints face its own across a gap of less
/// than [`PACKED_GAP`]: side by side, not corner to corner (their centres closer than
/// their mean size plus that gap).
pub(crate) fn goal_neighbours(task: &Task, goals: &[PoseGoal]) -> Vec<Vec<usize>> {
    let touch = goal_footprints_touch(task, goals);
    let size = |k: usize| task.objects[k].shape.size();
    (0..goals.len())
        .map(|a| {
            (0..goals.len())
                .filter(|&b| {
                    let centres = goals[a].pose.position().dist(goals[b].pose.position());
                    b != a && centres < 0.5 * (size(a) + size(b)) + PACKED_GAP && touch(a, b)
                })
                .collect()
        })
        .collect()
}

/// Two filled goal neighbours on sides of a slot this far apart (cosine of the angle
/// between the directions to them, about 120°) shut it in.
const SHUT_IN_COS: f64 = -0.5;

/// Whether object `k`'s goal slot is shut in: two of its goal `neighbours` that `filled`
/// says are placed lie on opposite sides of it (as the two neighbours of a middle slot of a
/// bin's row). An object then has to go in straight, square to the gap, with a few
/// millimetres to spare on either side: the object paths do not find that, and the
/// search spent most of its time on such slots (inside-box-6 seed 4: 860 of the pushes it
/// tried were object 5 to the middle slot between its two placed neighbours).
pub(crate) fn shut_in(
    goals: &[PoseGoal],
    neighbours: &[Vec<usize>],
    k: usize,
    filled: &dyn Fn(usize) -> bool,
) -> bool {
    let g = goals[k].pose.position();
    let dirs: Vec<Vec2> = neighbours[k]
        .iter()
        .filter(|&&j| filled(j))
        .map(|&j| (goals[j].pose.position() - g).normalized())
        .collect();
    opposite(&dirs)
}

/// Whether two of the unit directions `dirs` point to opposite sides ([`SHUT_IN_COS`]).
fn opposite(dirs: &[Vec2]) -> bool {
    dirs.iter()
        .enumerate()
        .any(|(i, u)| dirs[..i].iter().any(|v| u.dot(*v) < SHUT_IN_COS))
}

/// Two neighbours lie the same way from a slot when the directions to them are this close
/// (cosine, about 25°): the next slot of a row.
const SAME_WAY_COS: f64 = 0.9;

/// Whether object `k`'s empty goal slot will be shut in ([`shut_in`]) whatever the order:
/// along its row it meets, through empty slots only, a filled one on two opposite sides.
/// The empty run between them has to be filled, and its last slot then goes in between
/// two filled neighbours (a bin's row filled at both ends before its middle).
pub(crate) fn walled_in(
    goals: &[PoseGoal],
    neighbours: &[Vec<usize>],
    k: usize,
    filled: &dyn Fn(usize) -> bool,
) -> bool {
    let at = |j: usize| goals[j].pose.position();
    let mut closed: Vec<Vec2> = Vec::new();
    for &n in &neighbours[k] {
        let u = (at(n) - at(k)).normalized();
        let (mut prev, mut next) = (k, n);
        let mut steps = 0;
        let shut = loop {
            if filled(next) {
                break true;
            }
            steps += 1;
            let ahead = neighbours[next].iter().copied().find(|&m| {
                m != prev && m != k && (at(m) - at(next)).normalized().dot(u) > SAME_WAY_COS
            });
            match ahead {
                Some(m) if steps <= goals.len() => (prev, next) = (next, m),
                _ => break false,
            }
        };
        if shut {
            closed.push(u);
        }
    }
    opposite(&closed)
}

/// An open side of a goal slot ([`goal_sides`]).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Side {
    /// The side's direction (one of the goal pose's body axes, pointing out of the slot).
    pub dir: Vec2,
    /// The goal slots whose objects, placed, stand where the fence must pass on the last
    /// centimetres of a push in from this side ([`APPROACH_OUT`] out, at each of the
    /// fence's lateral offsets that the object paths ask for on the approach).
    pub fence_blockers: Vec<usize>,
}

/// How far out of its goal slot an object being pushed in is where [`goal_sides`] checks
/// the fence behind it (m): inside the approach on which the object paths need room for
/// the fence wherever the policy's corrections may put it.
const APPROACH_OUT: f64 = 0.04;

/// For each object's goal slot, the sides (its goal pose's body axes, pointing out) from
/// which an object can be pushed into it at all, whatever is placed: one slot width out that
/// way the object's footprint is inside the workspace and clear of the static obstacles,
/// and the fence behind it, for the push back in, has its centre where the end-effector may
/// be (the task's reachable region). A tabletop grid's far column cannot be entered from
/// beyond it, a bin's slot from its wall. Each side also lists the goal slots whose objects
/// would stand in the fence's way as it pushes the last centimetres in ([`Side`]): the
/// fence is wider than a slot, so a tabletop grid's far slot cannot be filled from the
/// front once a near slot diagonal to it is.
pub(crate) fn goal_sides(task: &Task, goals: &[PoseGoal]) -> Vec<Vec<Side>> {
    // the static obstacles only (no object is checked, so any arrangement serves)
    let statics = Blockers {
        task,
        state: &task.initial,
        objects: &[],
    };
    // each object's footprint at its goal pose, for the fence's way in
    let at_goal: Vec<Vec<Convex>> = goals
        .iter()
        .enumerate()
        .map(|(k, g)| task.objects[k].shape.world_parts(&g.pose))
        .collect();
    goals
        .iter()
        .enumerate()
        .map(|(k, g)| {
            body_axes(&g.pose)
                .into_iter()
                .filter(|&d| {
                    let reach = extent_behind(task, k, &g.pose, -d);
                    let out = Pose2::from_parts(
                        g.pose.position() + d * (2.0 * reach + PACKED_GAP),
                        g.pose.theta,
                    );
                    let fence = out.position() + d * dock_offset(task, k, &out, -d);
                    statics.object_free(k, &out, 0.0) && task.pusher_may_be_at(fence)
                })
                .map(|d| {
                    let q = Pose2::from_parts(g.pose.position() + d * APPROACH_OUT, g.pose.theta);
                    let u = -d;
                    let off = dock_offset(task, k, &q, u);
                    // the fence's footprints at the lateral offsets (only the objects
                    // count: a wall the fence would meet closes no side that is open)
                    let fences: Vec<Vec<Convex>> = APPROACH_LATERAL
                        .iter()
                        .map(|lat| fence_behind(&q, u, off, *lat))
                        .filter(|ee| task.pusher_may_be_at(ee.position()))
                        .map(|ee| task.pusher.parts(&ee))
                        .collect();
                    let fence_blockers = (0..goals.len())
                        .filter(|&j| {
                            j != k
                                && fences.iter().any(|fence| {
                                    fence
                                        .iter()
                                        .any(|f| at_goal[j].iter().any(|o| o.overlaps(f, 0.0)))
                                })
                        })
                        .collect();
                    Side {
                        dir: d,
                        fence_blockers,
                    }
                })
                .collect()
        })
        .collect()
}

/// Whether object `k`'s empty goal slot is closed on every open side ([`goal_sides`]): a
/// goal neighbour that `filled` says is placed lies that way, or stands in the fence's way
/// in. No push can bring an object into it then; the search does not place an object that
/// encloses another's slot.
pub(crate) fn enclosed(
    goals: &[PoseGoal],
    neighbours: &[Vec<usize>],
    sides: &[Vec<Side>],
    k: usize,
    filled: &dyn Fn(usize) -> bool,
) -> bool {
    let g = goals[k].pose.position();
    sides[k].iter().all(|side| {
        side.fence_blockers.iter().any(|&j| filled(j))
            || neighbours[k].iter().any(|&j| {
                filled(j)
                    && (goals[j].pose.position() - g).normalized().dot(side.dir) > SAME_WAY_COS
            })
    })
}

impl Search<'_> {
    /// Whether placing `l` leaves a slot of the objects still to place that was open
    /// enclosed ([`enclosed`]).
    fn encloses_a_slot(&self, rem: &[usize], l: &[usize]) -> bool {
        let goals = &self.pusher.goals;
        let before = |j: usize| !rem.contains(&j);
        let after = |j: usize| !rem.contains(&j) || l.contains(&j);
        rem.iter().filter(|j| !l.contains(j)).any(|&j| {
            enclosed(goals, &self.neighbours, &self.sides, j, &after)
                && !enclosed(goals, &self.neighbours, &self.sides, j, &before)
        })
    }

    /// Whether placing `l` (rear first, the front placed first) from the arrangement where
    /// `rem` are still to place keeps every slot open: its own when its object goes in
    /// ([`shut_in`]), and those of the objects left, now and later ([`walled_in`]).
    fn keeps_slots_open(&self, rem: &[usize], l: &[usize]) -> bool {
        let goals = &self.pusher.goals;
        let mut added: Vec<usize> = Vec::with_capacity(l.len());
        for &k in l.iter().rev() {
            let filled = |j: usize| !rem.contains(&j) || added.contains(&j);
            if shut_in(goals, &self.neighbours, k, &filled) {
                return false;
            }
            added.push(k);
        }
        let filled = |j: usize| !rem.contains(&j) || l.contains(&j);
        rem.iter()
            .filter(|j| !l.contains(j))
            .all(|&j| !walled_in(goals, &self.neighbours, j, &filled))
    }

    pub(crate) fn candidates(&self, cfg: &Config, rem: &[usize]) -> Vec<Vec<usize>> {
        let p = &self.pusher;
        let task = p.task;
        let wall = |k: usize| {
            let g = p.goals[k].pose.position();
            task.obstacles
                .iter()
                .map(|o| o.convex().distance_to_point(g))
                .fold(f64::INFINITY, f64::min)
        };
        // a packed goal layout (a grid of slots, a bin's rows) is filled from the slot
        // farthest from the robot's home inward, so that a placed object never stands
        // between the robot and a slot still to fill; spread-out goals go nearest first
        let packed = self.packed;
        let home = self.home.position();
        let mut singles: Vec<(f64, usize)> = rem
            .iter()
            .map(|&k| {
                let w = if task.obstacles.is_empty() {
                    0.0
                } else {
                    wall(k)
                };
                let near = cfg.ee.position().dist(cfg.state.position(k));
                if packed {
                    (-p.goals[k].pose.position().dist(home) + 0.1 * near, k)
                } else {
                    (w + near, k)
                }
            })
            .collect();
        singles.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        // a packed layout is filled so that no slot gets shut in between filled ones: the
        // singletons that would shut one in come after the others (an object can at times
        // go in square between two neighbours)
        let open = |l: &[usize]| self.keeps_slots_open(rem, l);
        if packed {
            singles.retain(|&(_, k)| !self.encloses_a_slot(rem, &[k]));
            singles.sort_by_cached_key(|&(_, k)| !open(&[k]));
        }
        let mut out = Vec::new();
        let nest = !self.singles_only && p.nests();
        if nest {
            let mut pairs = Vec::new();
            for &a in rem {
                for &b in rem {
                    if let Some(s) = (a != b).then(|| p.pair_saving(&cfg.state, b, a)).flatten() {
                        pairs.push((s, b, a));
                    }
                }
            }
            pairs.sort_by(|x, y| y.0.total_cmp(&x.0).then((x.1, x.2).cmp(&(y.1, y.2))));
            if packed {
                pairs.retain(|&(_, b, a)| !self.encloses_a_slot(rem, &[b, a]));
                pairs.sort_by_cached_key(|&(_, b, a)| !open(&[b, a]));
            }
            out.extend(
                pairs
                    .into_iter()
                    .take(p.params.max_branching / 2)
                    .map(|(_, b, a)| vec![b, a]),
            );
        }
        let room = p.params.max_branching.saturating_sub(out.len()).max(1);
        out.extend(singles.into_iter().take(room).map(|(_, k)| vec![k]));
        out
    }

    pub(crate) fn finish(&mut self, cfg: &Config) -> Segment {
        let p = &self.pusher;
        let all: Vec<usize> = (0..p.task.len()).collect();
        let blockers = Blockers {
            task: p.task,
            state: &cfg.state,
            objects: &all,
        };
        let planar = p.task.transit == TransitMode::Planar;
        let path = if planar {
            transit_path(&blockers, &cfg.ee, &self.home, &TransitParams::default())
        } else {
            Some(vec![cfg.ee, self.home])
        };
        match path {
            Some(path) => Segment {
                nested: 0,
                placements: Vec::new(),
                cost: path_length(&path),
                steps: vec![PlannedStep {
                    step: PlanStep::Transit(Transit {
                        path,
                        lifted: !planar,
                    }),
                    predicted: Some(cfg.state.clone()),
                }],
            },
            // every object is placed; the end-effector stays where it is
            None => Segment::default(),
        }
    }

    /// [`Self::search`] of every object from `cfg`, started over with fresh random draws
    /// after a failure, up to `max_restarts` times within the budget.
    ///
    /// Run *r* of the search gives up after `restart_cutoff` · 2^*r* failed candidates
    /// ([`restart_cutoff`]); the last one allowed (`r = max_restarts`) has no cutoff.
    fn search_restarting(&mut self, cfg: &Config, all: &[usize]) -> Option<Segment> {
        let release = self.release.clone();
        self.start_run();
        let mut full = self.search(cfg, all, &[]);
        while full.is_none()
            && self.pusher.restart < self.pusher.max_restarts
            && !self.pusher.budget.exhausted(&self.pusher.counters)
            && !self.settled()
        {
            self.pusher.restart += 1;
            self.pusher.counters.restarts += 1;
            self.prefix = Segment::default();
            self.release.clone_from(&release);
            self.start_run();
            full = self.search(cfg, all, &[]);
        }
        self.release.clear();
        full
    }

    /// The failures after which this run of the search gives up, so that
    /// [`Self::search_restarting`] starts over with fresh random draws; `None`: no cutoff.
    fn cutoff(&self) -> Option<usize> {
        let p = &self.pusher;
        restart_cutoff(p.params.restart_cutoff, p.restart, p.max_restarts)
    }

    /// Whether the search stops here and the planning call returns its best partial plan:
    /// past [`Search::settle`] with a plan that places more objects than were at their
    /// goals at the start (`krrt_settle_share`).
    fn settled(&self) -> bool {
        self.settle.as_ref().is_some_and(Budget::time_up)
            && self.best.as_ref().is_some_and(|b| b.0 > self.at_start)
    }

    /// Resets the failures of a new run of the search.
    fn start_run(&mut self) {
        self.failures = 0;
        if let Some(c) = self.cutoff() {
            trace(format_args!(
                "search run {} gives up after {c} failed candidates",
                self.pusher.restart
            ));
        }
    }

    /// When the search places nothing, the placements in the way: first those that reach
    /// into the goal slot of an object still to place ([`goal_blockers`]: a neighbour placed
    /// turned within its tolerance), then the placed objects that rejected pushes disturbed,
    /// most often first; at most `max_releases` of them. Each is released in turn
    /// ([`Self::release`]) and the search run again; the first plan found is kept. Returns
    /// it, or `None`.
    fn search_releasing(&mut self, cfg: &Config, all: &[usize]) -> Option<Segment> {
        let p = &self.pusher;
        let placed: Vec<usize> = all
            .iter()
            .copied()
            .filter(|&k| p.at_goal(k, &cfg.state))
            .collect();
        let blockers = Blockers {
            task: p.task,
            state: &cfg.state,
            objects: &placed,
        };
        let mut order: Vec<usize> = Vec::new();
        for &i in all.iter().filter(|&&i| !placed.contains(&i)) {
            for j in goal_blockers(&blockers, i, &p.goals[i].pose) {
                if !order.contains(&j) {
                    trace(format_args!(
                        "placed object {j} reaches into the goal of {i}"
                    ));
                    order.push(j);
                }
            }
        }
        let mut dragged: Vec<(u32, usize)> = p
            .disturbed
            .iter()
            .enumerate()
            .filter(|&(k, &n)| n > 0 && placed.contains(&k) && !order.contains(&k))
            .map(|(k, &n)| (n, k))
            .collect();
        dragged.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
        order.extend(dragged.into_iter().map(|(_, k)| k));
        for k in order.into_iter().take(self.pusher.params.max_releases) {
            if self.pusher.budget.exhausted(&self.pusher.counters) {
                break;
            }
            trace(format_args!("releasing placed object {k}"));
            self.pusher.restart = 0;
            self.prefix = Segment::default();
            self.release = vec![k];
            if let Some(full) = self.search_restarting(cfg, all) {
                return Some(full);
            }
        }
        None
    }

    /// Whether the searches so far placed nothing beyond the `at_start` objects at their
    /// goals from the start, with budget left: the case for releasing a placement
    /// ([`Self::search_releasing`]) or a preparatory push ([`Self::search_opening`]).
    fn placed_nothing(&self, at_start: usize) -> bool {
        self.best.as_ref().is_none_or(|b| b.0 <= at_start)
            && !self.pusher.budget.exhausted(&self.pusher.counters)
    }

    /// When the search places nothing because the fence is boxed in: up to
    /// `max_opening_pushes` preparatory pushes ([`Pusher::opening_push`]), the search run
    /// again ([`Self::search_restarting`]) after each, until it places something. Returns
    /// the pushes followed by the plan found, or `None` — with [`Self::best`] then holding
    /// the pushes and what the last search placed after them, so that a closed loop
    /// executes them and replans.
    fn search_opening(&mut self, cfg: &Config, all: &[usize]) -> Option<Segment> {
        let mut opened = Segment::default();
        let mut cur = cfg.clone();
        for _ in 0..self.pusher.params.max_opening_pushes {
            if self.pusher.budget.exhausted(&self.pusher.counters) {
                break;
            }
            let (placed, rem): (Vec<usize>, Vec<usize>) = all
                .iter()
                .partition(|&&k| self.pusher.at_goal(k, &cur.state));
            let opening = self
                .pusher
                .opening_push(&cur, &rem, &placed)
                .map(|(seg, next, _)| (seg, next));
            let Some((seg, next)) = opening
                .or_else(|| {
                    self.pusher
                        .params
                        .turning_pushes
                        .then(|| self.pusher.turning_push(&cur, &rem, &placed))
                        .flatten()
                })
                .or_else(|| self.pusher.escape_push(&cur, &self.home, &placed))
            else {
                break;
            };
            opened = opened.then(seg);
            cur = next;
            self.best = None;
            self.pusher.restart = 0;
            self.prefix = Segment::default();
            if let Some(full) = self.search_restarting(&cur, all) {
                return Some(opened.then(full));
            }
            let at_goal = all
                .iter()
                .filter(|&&k| self.pusher.at_goal(k, &cur.state))
                .count();
            let placed_more = self.best.as_ref().is_some_and(|b| b.0 > at_goal);
            self.best = Some(match self.best.take() {
                Some((n, c, seg)) => (n, opened.cost + c, opened.clone().then(seg)),
                None => (at_goal, opened.cost, opened.clone()),
            });
            // the search now gets somewhere: the closed loop carries on from its best plan
            if placed_more {
                break;
            }
        }
        None
    }

    /// The placements `order` (each a subset, rear first) made from `cfg` in that order, as
    /// Alg. 1 makes each — NESTED-PUSH, the objects at their goals placed — and the final
    /// transit; an object that an earlier push left at its goal is not pushed again. `None`
    /// when a push fails or an object is left off its goal.
    fn replay(&mut self, cfg: &Config, order: &[Vec<usize>]) -> Option<Segment> {
        let n = self.pusher.task.len();
        let mut cur = cfg.clone();
        let mut seg = Segment::default();
        for l in order {
            if self.pusher.budget.exhausted(&self.pusher.counters) {
                return None;
            }
            let l: Vec<usize> = l
                .iter()
                .copied()
                .filter(|&k| !self.pusher.at_goal(k, &cur.state))
                .collect();
            if l.is_empty() {
                continue;
            }
            let placed: Vec<usize> = (0..n)
                .filter(|&k| !l.contains(&k) && self.pusher.at_goal(k, &cur.state))
                .collect();
            // the draws of the search's first run, then those of its restarts
            let mut made = None;
            for run in 0..=REPLAY_REDRAWS {
                self.pusher.restart = run;
                made = self
                    .pusher
                    .nested_push(&cur, &l, &placed)
                    .filter(|(_, next)| l.iter().all(|&k| self.pusher.at_goal(k, &next.state)));
                if made.is_some() || self.pusher.budget.exhausted(&self.pusher.counters) {
                    break;
                }
            }
            self.pusher.restart = 0;
            let (s, next) = made?;
            seg = seg.then(s.placing(&l, &cur));
            cur = next;
        }
        if (0..n).any(|k| !self.pusher.at_goal(k, &cur.state)) {
            return None;
        }
        Some(seg.then(self.finish(&cur)))
    }

    /// Nested pushes in place of single ones (corral's, `nest_tries`): for two objects that
    /// `plan` places one by one, the ordered pair (rear b, front a) of the larger expected
    /// saving ([`expected_saving`], where the first of the two placements starts) takes that
    /// placement's place, the other one is dropped, and the placements after it are made
    /// again in their order ([`Self::replay`]). The new plan is kept when its whole travel is
    /// less, and the pairs of the new plan are tried next. At most `nest_tries` pairs in
    /// all; a pair that did not pay is not tried again. Returns the cheapest plan.
    ///
    /// The search of Alg. 1 takes the pair of the largest saving at each level wherever it
    /// lies, and the end-effector's tour around the objects after it is the greedy order's
    /// from there; starting from the order of the singles plan keeps its tour and changes
    /// only where the pair is pushed.
    fn nest_singles(&mut self, plan: Segment) -> Segment {
        let mut tries = self.pusher.params.nest_tries;
        let mut rejected: Vec<(usize, usize)> = Vec::new();
        let mut best = plan;
        // the same first draws as a first search run: path-oriented docking, direct paths
        let restart = std::mem::replace(&mut self.pusher.restart, 0);
        'improve: while tries > 0 {
            let pl = best.placements.clone();
            let mut pairs: Vec<(f64, usize, usize, usize, usize)> = Vec::new();
            for (i, pi) in pl.iter().enumerate().filter(|(_, p)| p.objects.len() == 1) {
                let st = &pi.start.state;
                for (j, pj) in pl.iter().enumerate().skip(i + 1) {
                    if pj.objects.len() != 1 {
                        continue;
                    }
                    let (x, y) = (pi.objects[0], pj.objects[0]);
                    for (b, a) in [(x, y), (y, x)] {
                        if rejected.contains(&(b, a)) {
                            continue;
                        }
                        if let Some(saving) = self.pusher.pair_saving(st, b, a) {
                            pairs.push((saving, i, j, b, a));
                        }
                    }
                }
            }
            trace(format_args!(
                "nesting into a plan of {} placements: {} pairs to try",
                pl.len(),
                pairs.len()
            ));
            pairs.sort_by(|p, q| {
                q.0.total_cmp(&p.0)
                    .then((p.1, p.2, p.3).cmp(&(q.1, q.2, q.3)))
            });
            for (saving, i, j, b, a) in pairs {
                if tries == 0 || self.pusher.budget.exhausted(&self.pusher.counters) {
                    break 'improve;
                }
                tries -= 1;
                let order: Vec<Vec<usize>> = pl
                    .iter()
                    .enumerate()
                    .skip(i)
                    .filter(|&(k, _)| k != j)
                    .map(|(k, p)| {
                        if k == i {
                            vec![b, a]
                        } else {
                            p.objects.clone()
                        }
                    })
                    .collect();
                let tail = self.replay(&pl[i].start, &order);
                let prefix = best.truncated(pl[i].step, pl[i].cost_before);
                let cost = tail
                    .as_ref()
                    .map_or(f64::INFINITY, |t| prefix.cost + t.cost);
                trace(format_args!(
                    "nesting [{b}, {a}] into the plan at placement {i} (expected saving {saving:.2} m): {cost:.2} m against {:.2} m",
                    best.cost
                ));
                if let Some(tail) = tail.filter(|_| cost < best.cost - 1e-9) {
                    best = prefix.then(tail);
                    continue 'improve;
                }
                rejected.push((b, a));
            }
            break;
        }
        self.pusher.restart = restart;
        best
    }

    /// NRS(O_r, x): a complete path from `cfg` placing `remaining`, or `None` (plRS's
    /// search for that variant).
    pub(crate) fn search(
        &mut self,
        cfg: &Config,
        remaining: &[usize],
        placed: &[usize],
    ) -> Option<Segment> {
        let mut rem = Vec::new();
        let mut pl = placed.to_vec();
        // only the top-level call releases
        let release = std::mem::take(&mut self.release);
        for &k in remaining {
            if self.pusher.at_goal(k, &cfg.state) {
                pl.push(k);
            } else {
                rem.push(k);
            }
        }
        if rem.is_empty() {
            return Some(self.finish(cfg));
        }
        for l in self.candidates(cfg, &rem) {
            if self.pusher.budget.exhausted(&self.pusher.counters)
                || self.cutoff().is_some_and(|c| self.failures >= c)
                || self.settled()
            {
                return None;
            }
            self.pusher.released.clone_from(&release);
            let found = if self.pusher.variant == NrsVariant::Plrs {
                self.plrs_place(cfg, l[0], &rem, &pl)
            } else {
                self.pusher.nested_push(cfg, &l, &pl)
            };
            self.pusher.released.clear();
            let Some((seg, next)) = found else {
                self.failures += 1;
                continue;
            };
            if !l.iter().all(|&k| self.pusher.at_goal(k, &next.state)) {
                self.failures += 1;
                continue;
            }
            let seg = seg.placing(&l, cfg);
            let depth_before = self.prefix.steps.len();
            let cost_before = self.prefix.cost;
            let placements_before = self.prefix.placements.len();
            self.prefix = std::mem::take(&mut self.prefix).then(seg.clone());
            let placed_now = pl.len() + l.len();
            if self.best.as_ref().is_none_or(|(n, c, _)| {
                placed_now > *n || (placed_now == *n && self.prefix.cost < *c)
            }) {
                self.best = Some((placed_now, self.prefix.cost, self.prefix.clone()));
            }
            let mut rest: Vec<usize> = rem.iter().copied().filter(|k| !l.contains(k)).collect();
            let mut pl2 = pl.clone();
            pl2.extend(&l);
            // a released placement the push moved off its goal is placed again later
            for &k in &release {
                if !self.pusher.at_goal(k, &next.state) {
                    pl2.retain(|&j| j != k);
                    rest.push(k);
                }
            }
            if let Some(tail) = self.search(&next, &rest, &pl2) {
                return Some(seg.then(tail));
            }
            self.failures += 1;
            self.prefix.steps.truncate(depth_before);
            self.prefix.cost = cost_before;
            self.prefix.placements.truncate(placements_before);
        }
        None
    }
}

impl Planner for NrsPlanner {
    fn name(&self) -> &'static str {
        self.variant.name()
    }

    fn solve(
        &mut self,
        problem: &Problem<'_>,
        budget: &Budget,
        observer: &mut dyn PlanObserver,
    ) -> PlanOutcome {
        let t0 = Instant::now();
        let task = problem.task;
        if let Some(o) = trivial_outcome(task, problem.start, t0) {
            return o;
        }
        let counters = Counters {
            cycles: 1,
            ..Counters::default()
        };
        let goals = match pose_goals(task) {
            Ok(g) => g,
            Err(k) => {
                return PlanOutcome::timed(
                    PlanStatus::UnsupportedTask,
                    Plan::default(),
                    task.goal.heuristic(task, problem.start),
                    counters,
                    t0,
                    Some(format!(
                    "{} needs a goal pose for every object (paper 000's tasks); object {} has none",
                    self.variant.name(),
                    task.objects[k].id
                )),
                )
            }
        };
        let key = home_key(task);
        let home = match &self.home {
            Some((k, h)) if *k == key => *h,
            _ => {
                let h = home_pose(task);
                self.home = Some((key, h));
                h
            }
        };
        let packed = packed_goals(task, &goals);
        let neighbours = goal_neighbours(task, &goals);
        let sides = goal_sides(task, &goals);
        // `compare_singles`: the nested search may use `nested_share` of the time left, so
        // that the singles search keeps the rest
        let compare = compares_singles(self.variant, &self.params, &self.policy);
        let nested_budget = budget
            .remaining()
            .filter(|_| compare)
            .map(|left| budget.capped(left * self.params.nested_share));
        let cfg = Config {
            ee: problem.pusher.unwrap_or(home),
            state: problem.start.clone(),
        };
        let mut search = Search {
            pusher: Pusher {
                task,
                params: &self.params,
                policy: &self.policy,
                world: &self.world,
                goals,
                variant: self.variant,
                budget: nested_budget.as_ref().unwrap_or(budget),
                rng: stream_with(problem.seed, Stream::Planner, problem.cycle),
                counters,
                seed: problem.seed,
                restart: 0,
                // a replan starts from where a plan's execution left the objects, most of
                // them placed: one that finds no full plan should not hold the loop back
                max_restarts: if problem.cycle == 0 {
                    self.params.max_restarts
                } else {
                    self.params.replan_restarts
                },
                disturbed: vec![0; task.len()],
                released: Vec::new(),
                memo: RolloutMemo::default(),
            },
            prefix: Segment::default(),
            best: None,
            home,
            packed,
            neighbours,
            sides,
            singles_only: false,
            release: Vec::new(),
            failures: 0,
            at_start: 0,
            settle: None,
        };
        search.at_start = (0..task.len())
            .filter(|&k| search.pusher.at_goal(k, &cfg.state))
            .count();
        // krrt's kinodynamic PUSH is slow: a call that has placed something returns it
        // after `krrt_settle_share` of its budget, so that a closed loop acts and replans
        if self.variant == NrsVariant::Krrt && self.params.krrt_settle_share < 1.0 {
            search.settle = budget
                .remaining()
                .map(|left| budget.capped(left * self.params.krrt_settle_share));
        }
        let all: Vec<usize> = (0..task.len()).collect();
        let mut full = search.search_restarting(&cfg, &all);
        let nested_s = t0.elapsed().as_secs_f64();
        // whether `full` has gone to the observer already
        let mut reported = false;
        // `compare_singles`: a plan with nested pushes against one of single pushes only,
        // searched as mono-NRS searches (the same random streams), with the budget left;
        // a first plan without nested pushes is already one of single pushes. With a plan
        // in hand, the singles search only competes with it: it may take
        // `singles_time_factor` × the nested search's time, not the rest of the budget
        let singles_budget = match &full {
            Some(_) => budget.capped(t0.elapsed().as_secs_f64() * self.params.singles_time_factor),
            None => budget.clone(),
        };
        search.pusher.budget = &singles_budget;
        if compare
            && full.as_ref().is_none_or(|f| f.nested > 0)
            && !budget.exhausted(&search.pusher.counters)
        {
            if let Some(first) = &full {
                // reported the moment it is found, as every planner does
                let plan = Plan {
                    steps: first.steps.clone(),
                };
                let end = plan.final_prediction().unwrap_or(problem.start);
                observer.solution_found(&plan, task.goal.heuristic(task, end));
                reported = true;
            }
            search.singles_only = true;
            search.pusher.rng = stream_with(problem.seed, Stream::Planner, problem.cycle);
            search.pusher.restart = 0;
            search.prefix = Segment::default();
            let alone = search.search_restarting(&cfg, &all);
            trace(format_args!(
                "nested search: {} in {:.1} s; singles search: {} in {:.1} s",
                full.as_ref().map_or("no plan".to_string(), |f| format!(
                    "{} nested pushes, {:.2} m",
                    f.nested, f.cost
                )),
                nested_s,
                alone
                    .as_ref()
                    .map_or("no plan".to_string(), |a| format!("{:.2} m", a.cost)),
                t0.elapsed().as_secs_f64() - nested_s,
            ));
            if let Some(alone) = alone {
                if full.as_ref().is_none_or(|f| alone.cost < f.cost) {
                    full = Some(alone);
                    reported = false;
                }
            }
        }
        if compare && full.as_ref().is_some_and(|f| f.nested == 0) {
            trace(format_args!(
                "nested search: a plan without nested pushes in {nested_s:.1} s"
            ));
        }
        search.pusher.budget = budget;
        // nested pushes in place of single ones of the plan kept, its order kept; goals
        // spread out only (a packed layout's order keeps its slots open, which a pair moved
        // forward can break)
        if compare
            && !packed
            && self.params.nest_tries > 0
            && !budget.exhausted(&search.pusher.counters)
        {
            if let Some(f) = full.take() {
                let cost = f.cost;
                let nested = search.nest_singles(f);
                if nested.cost < cost {
                    reported = false;
                }
                full = Some(nested);
            }
        }
        // a search that places nothing beyond what is at its goal already: release the
        // placements its pushes kept disturbing, one at a time
        let at_start = search.at_start;
        if full.is_none() && search.placed_nothing(at_start) {
            search.singles_only = false;
            full = search.search_releasing(&cfg, &all);
        }
        // still nothing placed: the fence may be boxed in by the loose objects; push one
        // aside to open room, and search again
        if full.is_none() && search.placed_nothing(at_start) {
            search.singles_only = false;
            full = search.search_opening(&cfg, &all);
        }
        let timed_out = budget.exhausted(&search.pusher.counters);
        let (status, seg) = match full {
            Some(seg) => (PlanStatus::Exact, seg),
            None => match search.best.take() {
                Some((_, _, seg)) if timed_out => (PlanStatus::Timeout, seg),
                Some((_, _, seg)) => (PlanStatus::Approximate, seg),
                None if budget.aborted() => (PlanStatus::Aborted, Segment::default()),
                None if timed_out => (PlanStatus::Timeout, Segment::default()),
                None => (PlanStatus::Infeasible, Segment::default()),
            },
        };
        let plan = Plan { steps: seg.steps };
        let end = plan.final_prediction().unwrap_or(problem.start);
        let h = task.goal.heuristic(task, end);
        if !plan.is_empty() && !reported {
            observer.solution_found(&plan, h);
        }
        let message = (status == PlanStatus::Infeasible).then(|| {
            "no order of (nested) pushes places every object: each candidate failed in the model (RRT*, transit or policy)".to_string()
        });
        PlanOutcome::timed(status, plan, h, search.pusher.counters, t0, message)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    #[test]
    fn a_segments_placements_follow_its_steps_and_travel_when_joined_and_cut() {
        let cfg = |x: f64| Config {
            ee: Pose2::new(x, 0.0, 0.0),
            state: State::new(Vec::new()),
        };
        let step = || PlannedStep {
            step: PlanStep::Transit(Transit {
                path: vec![Pose2::new(0.0, 0.0, 0.0)],
                lifted: false,
            }),
            predicted: None,
        };
        let one = |k: usize, x: f64, cost: f64| {
            Segment {
                steps: vec![step(), step()],
                cost,
                ..Segment::default()
            }
            .placing(&[k], &cfg(x))
        };
        let joined = one(3, 0.0, 1.5)
            .then(one(5, 1.0, 2.0))
            .then(one(7, 2.0, 0.5));
        let at: Vec<(usize, usize, f64)> = joined
            .placements
            .iter()
            .map(|p| (p.objects[0], p.step, p.cost_before))
            .collect();
        assert_eq!(at, vec![(3, 0, 0.0), (5, 2, 1.5), (7, 4, 3.5)]);
        assert_eq!(joined.placements[1].start.ee.x, 1.0);
        let p = &joined.placements[2];
        let head = joined.truncated(p.step, p.cost_before);
        assert_eq!(head.steps.len(), 4);
        assert_eq!(head.cost, 3.5);
        assert_eq!(head.placements.len(), 2);
    }

    #[test]
    fn the_restart_cutoff_doubles_from_run_to_run_and_the_last_run_has_none() {
        assert_eq!(restart_cutoff(40, 0, 8), Some(40));
        assert_eq!(restart_cutoff(40, 1, 8), Some(80));
        assert_eq!(restart_cutoff(40, 7, 8), Some(40 << 7));
        assert_eq!(
            restart_cutoff(40, 8, 8),
            None,
            "the last run searches to the end"
        );
        assert_eq!(restart_cutoff(40, 0, 0), None, "no restarts: no cutoff");
        assert_eq!(restart_cutoff(0, 3, 8), None, "0 turns the cutoff off");
        assert_eq!(restart_cutoff(usize::MAX / 2, 5, 10_000), Some(usize::MAX));
        assert_eq!(restart_cutoff(1, 200, 10_000), Some(usize::MAX));
    }

    fn goals_at(poses: &[Pose2]) -> Vec<PoseGoal> {
        poses
            .iter()
            .map(|p| PoseGoal {
                pose: *p,
                position_tolerance: 0.01,
                rotation_tolerance: 10f64.to_radians(),
                symmetry: 2,
            })
            .collect()
    }

    #[test]
    fn only_nrs_searches_singles_again_krrt_runs_alg_1_as_written() {
        let policy = crate::registry::nrs_setup(&[]).unwrap().1;
        let params = NrsParams::default();
        assert!(compares_singles(NrsVariant::Nrs, &params, &policy));
        for v in [NrsVariant::Krrt, NrsVariant::MonoNrs, NrsVariant::Plrs] {
            assert!(!compares_singles(v, &params, &policy), "{v:?}");
        }
        let off = NrsParams {
            compare_singles: false,
            ..NrsParams::default()
        };
        assert!(!compares_singles(NrsVariant::Nrs, &off, &policy));
    }

    #[test]
    fn a_pair_whose_rear_object_must_go_back_from_behind_the_front_one_saves_nothing() {
        let task = Task::load("test/nrs-2", Some(0)).unwrap();
        let mut s = task.initial.clone();
        // front 0 pushed along +x from (−0.3, 0) to (0.3, 0); rear 1 beside its path
        s.poses[0] = Pose2::new(-0.3, 0.0, 0.0);
        s.poses[1] = Pose2::new(-0.1, 0.12, 0.0);
        // the rear's goal right behind the front's: the chain leaves it there
        let behind = goals_at(&[Pose2::new(0.3, 0.0, 0.0), Pose2::new(0.2, 0.0, 0.0)]);
        assert!(expected_saving(&task, &s, &behind, 1, 0) > 0.05);
        // the rear's goal 40 cm back and to the side: it would be pushed back from against
        // the placed front object
        let back = goals_at(&[Pose2::new(0.3, 0.0, 0.0), Pose2::new(-0.1, -0.15, 0.0)]);
        assert_eq!(expected_saving(&task, &s, &back, 1, 0), f64::NEG_INFINITY);
        // regression: the chain arrives along the goal's body axis (here 40° up from its
        // straight way), and a rear goal 30 cm below the front's lies behind that, though
        // not behind the straight line the rule used to measure along
        let turned = goals_at(&[Pose2::new(0.3, 0.0, 0.7), Pose2::new(0.3, -0.3, 0.7)]);
        assert_eq!(expected_saving(&task, &s, &turned, 1, 0), f64::NEG_INFINITY);
        // the same goal straight beside the chain's arrival is fine
        let beside = goals_at(&[Pose2::new(0.3, 0.0, 0.7), Pose2::new(0.41, -0.18, 0.7)]);
        assert!(expected_saving(&task, &s, &beside, 1, 0) > 0.05);
    }

    #[test]
    fn a_chain_turns_as_far_as_the_front_objects_axes_are_from_its_way() {
        let task = Task::load("test/nrs-2", Some(0)).unwrap();
        let mut s = task.initial.clone();
        s.poses[0] = Pose2::new(-0.3, 0.0, 0.0);
        // a cuboid's half-turn is the same pose: arriving turned by π is no turn
        let aligned = goals_at(&[Pose2::new(0.3, 0.0, PI), Pose2::default()]);
        assert!(chain_turn(&task, &s, &aligned, 0) < 1e-9);
        let turned = goals_at(&[Pose2::new(0.3, 0.0, 0.6), Pose2::default()]);
        assert!((chain_turn(&task, &s, &turned, 0) - 0.6).abs() < 1e-9);
        s.poses[0].theta = -0.3;
        assert!((chain_turn(&task, &s, &aligned, 0) - 0.3).abs() < 1e-9);
        // regression: the chain is lined up along the objects' x axes, so a goal turned a
        // right angle must be reached turning a right angle, though the goal's y axis points
        // along the way (the nearest axis at each end was measured alone: 0)
        s.poses[0].theta = 0.0;
        let across = goals_at(&[Pose2::new(0.3, 0.0, FRAC_PI_2), Pose2::default()]);
        assert!((chain_turn(&task, &s, &across, 0) - FRAC_PI_2).abs() < 1e-9);
    }

    #[test]
    fn packed_goal_layouts_are_told_from_spread_out_ones() {
        for (name, packed) in [
            ("nrs/tabletop-6", true),
            ("nrs/inside-box-4", true),
            ("nrs/open-space-6", false),
            ("test/nrs-2", false),
        ] {
            let task = Task::load(name, Some(1)).unwrap();
            let goals = pose_goals(&task).unwrap();
            assert_eq!(packed_goals(&task, &goals), packed, "{name}");
        }
    }

    #[test]
    fn a_turning_push_never_slides_the_fence_through_a_bins_wall() {
        // regression (`corral run --task nrs/inside-box-7 --planner nrs --seed
        // 2964602967131240`): the turning push of object 0, standing on end in the bin's
        // left corner, slid the fence 6 cm straight into the left wall, which the kinematic
        // fence passes through in the physics; it ended with its centre inside the wall,
        // where no later transit or slide could start
        let scene = [
            (-0.191277, -0.060937, -0.966981),
            (0.15114, -0.132497, -0.0),
            (0.051471, -0.12875, -0.081309),
            (-0.099641, 0.125781, -0.018194),
            (0.09583, 0.127189, 3.072953),
            (-0.094922, -0.111018, -1.325471),
            (-0.001688, 0.130189, -0.046878),
        ];
        let ee = Pose2::new(0.015123, -0.085698, -1.375244);
        with_scene(
            "nrs/inside-box-7",
            2964602967131240,
            &scene,
            Some(ee),
            |p, cfg, placed, rem| {
                assert_eq!(rem, [0, 5], "the scene is the run's");
                let (seg, _) = p.turning_push(cfg, rem, placed).expect("a turning push");
                let Some(PlanStep::Push(push)) = seg.steps.last().map(|s| &s.step) else {
                    panic!("a robot push");
                };
                let end = push.path[0];
                let d = end.position() - push.start.position();
                assert!(
                    slide_clear(p.task, &push.start, d.normalized(), d.norm()),
                    "{:?} -> {end:?}",
                    push.start
                );
            },
        );
    }

    #[test]
    fn a_turning_push_does_not_shove_its_object_past_its_slot_against_a_wall() {
        // regression (`corral run --task nrs/inside-box-6 --planner nrs --seed
        // 4606579465978459`): object 4, standing on end beside its slot, was turned by the
        // push that turned it most, which also shoved it 3.5 cm right of its slot, 1.3 cm
        // from the bin's wall; no fence gets between them to push it back, and the run
        // ended "stuck" at 5 of 6
        let scene = [
            (-0.053686, -0.130039, 0.047571),
            (0.046923, -0.132144, 0.00693),
            (-0.10258, 0.129035, 0.001079),
            (-0.152018, -0.125782, 0.14581),
            (0.154614, -0.117022, 1.585495),
            (-0.002552, 0.1325, PI),
        ];
        with_scene(
            "nrs/inside-box-6",
            4606579465978459,
            &scene,
            None,
            |p, cfg, placed, rem| {
                assert_eq!(rem, [4], "the scene is the run's");
                let (_, next) = p.turning_push(cfg, rem, placed).expect("a turning push");
                let goal = p.goals[4].pose.position();
                let drift = next.state.position(4).dist(goal) - cfg.state.position(4).dist(goal);
                assert!(
                    drift <= TURN_MAX_DRIFT || p.dockable(&next, 4),
                    "{:.1} cm farther from its slot, where the fence cannot dock: {:?}",
                    drift * 100.0,
                    next.state.poses[4]
                );
            },
        );
    }

    #[test]
    fn a_turning_push_does_not_turn_its_object_into_a_corner_it_cannot_be_pushed_out_of() {
        // regression (`corral run --task nrs/inside-box-7 --planner nrs --seed
        // 2072141870805148`): object 6, 2.9 cm from its slot and turned 26 deg, was turned
        // square by a push that also carried it 1.6 cm farther, into the corner of the
        // bin's bottom and right walls. A docking pose was free there (a slanted push into
        // the bottom wall), but no push moves the object out of the corner, and the run
        // ended "stuck" at 6 of 7
        let scene = [
            (-0.142397, -0.126163, 0.062819),
            (0.050278, -0.126611, 3.137391),
            (-0.045034, -0.125926, 3.128843),
            (0.099385, 0.123556, -3.094570),
            (-0.094824, 0.127483, -3.050750),
            (0.001527, 0.130264, -3.093795),
            (0.176150, -0.114893, 0.456378),
        ];
        let ee = Pose2::new(0.210271, -0.060601, -2.731053);
        with_scene(
            "nrs/inside-box-7",
            2072141870805148,
            &scene,
            Some(ee),
            |p, cfg, placed, rem| {
                assert_eq!(rem, [6], "the scene is the run's");
                if let Some((_, next)) = p.turning_push(cfg, rem, placed) {
                    let off = next.state.position(6).dist(p.goals[6].pose.position());
                    assert!(
                        p.heading_error(6, &next.state) >= TURN_MIN_ERROR
                            || off <= WORK_NEAR
                            || (p.way_back_clear(&next, 6) && p.dockable(&next, 6)),
                        "no push moves object 6 toward its slot after the turning push: {:?}",
                        next.state.poses[6]
                    );
                }
            },
        );
    }

    #[test]
    fn an_object_wedged_in_its_slot_turned_just_past_its_tolerance_is_settled_by_a_short_push() {
        // regression (`corral run --task nrs/tabletop-10 --planner mono-nrs --seed
        // 1755632562409634`): object 0 came to rest in its near-column slot between placed
        // objects 7 and 1, 6 mm off and turned 10.2 deg (the tolerance is 10). No object path
        // leaves the slot and comes back, the only free dock is on its open side, and it is
        // turned too little for a pivot: the run ended "stuck" at 9 of 10
        let scene = [
            (0.199297, 0.081065, -0.178752),
            (0.202724, 0.006709, 2.972676),
            (0.305676, -0.147445, 3.093088),
            (0.204779, -0.080677, 0.046485),
            (0.304297, 0.146368, -3.103153),
            (0.301555, -0.078677, -0.005156),
            (0.302130, 0.076662, 3.135791),
            (0.198468, 0.153637, -0.002405),
            (0.301870, 0.004640, 3.114285),
            (0.197657, -0.147409, -3.066582),
        ];
        with_scene(
            "nrs/tabletop-10",
            1755632562409634,
            &scene,
            None,
            |p, cfg, placed, rem| {
                assert_eq!(rem, [0], "the scene is the run's");
                assert!(p.heading_error(0, &cfg.state) < TURN_MIN_ERROR);
                let (seg, next) = p.turning_push(cfg, rem, placed).expect("a settling push");
                assert!(
                    matches!(seg.steps.last().map(|s| &s.step), Some(PlanStep::Push(_))),
                    "a robot push"
                );
                assert!(
                    p.at_goal(0, &next.state),
                    "object 0 left off its goal: {:?}",
                    next.state.poses[0]
                );
                for &j in placed {
                    assert!(p.at_goal(j, &next.state), "placed object {j} knocked off");
                }
            },
        );
    }

    #[test]
    fn a_bin_row_shifted_along_its_wall_is_settled_by_a_slid_fence() {
        // regression (`corral run --task nrs/inside-box-6 --planner nrs --seed
        // 4524540930312494`, the 6b000ec sweep's trial 19): objects 0 and 3 came to rest in
        // the far row, square to their slots but 4.6 and 4.9 cm along the wall from them,
        // touching. The fence centred on 3's far face overlaps the wall, a fence slid
        // farther than the policy's grid reaches cannot dock for a policy push, and nothing
        // fits between 0 and 3: the run ended "stuck" at 4 of 6
        let scene = [
            (-0.046079, 0.131054, 0.030625),
            (0.046199, -0.132477, 0.000184),
            (-0.048945, -0.133391, 3.137926),
            (0.049041, 0.131049, 0.030877),
            (-0.147791, -0.121970, -0.023324),
            (0.150046, -0.127905, 0.096427),
        ];
        with_scene(
            "nrs/inside-box-6",
            4524540930312494,
            &scene,
            None,
            |p, cfg, placed, rem| {
                assert_eq!(rem, [0, 3], "the scene is the run's");
                let off = cfg.state.position(3).dist(p.goals[3].pose.position());
                assert!(off > WORK_NEAR, "3 is {off} m off its goal");
                let (seg, next) = p.turning_push(cfg, rem, placed).expect("a settling push");
                assert!(
                    matches!(seg.steps.last().map(|s| &s.step), Some(PlanStep::Push(_))),
                    "a robot push"
                );
                // 3 pushed along the wall to its slot shoves 0 ahead of it into its own
                for k in [0, 3] {
                    assert!(
                        p.at_goal(k, &next.state),
                        "object {k} left off its goal: {:?}",
                        next.state.poses[k]
                    );
                }
                for &j in placed {
                    assert!(p.at_goal(j, &next.state), "placed object {j} knocked off");
                }
            },
        );
    }

    /// `f` on the pusher of a [`test_search`] of `task` by NRS with its defaults and the
    /// bundled policy, without a time limit.
    fn with_pusher<R>(task: &Task, f: impl FnOnce(&mut Pusher<'_>) -> R) -> R {
        let planner = NrsPlanner::new(
            NrsVariant::Nrs,
            NrsParams::default(),
            Arc::new(corral_mdp::bundled().unwrap()),
        );
        let goals = pose_goals(task).unwrap();
        let budget = Budget::unlimited();
        let mut search = test_search(task, &planner, &budget, goals);
        f(&mut search.pusher)
    }

    /// `f` on the pusher of [`with_pusher`] for catalog task `name` (seed `seed`) with its
    /// objects at the (x, y, θ) poses `scene` and the end-effector at `ee` (default: the
    /// home pose), given that configuration, the objects at their goals and the others.
    fn with_scene<R>(
        name: &str,
        seed: u64,
        scene: &[(f64, f64, f64)],
        ee: Option<Pose2>,
        f: impl FnOnce(&mut Pusher<'_>, &Config, &[usize], &[usize]) -> R,
    ) -> R {
        let task = Task::load(name, Some(seed)).unwrap();
        let mut state = task.initial.clone();
        state.poses = poses(scene);
        with_pusher(&task, |p| {
            let cfg = Config {
                ee: ee.unwrap_or_else(|| home_pose(&task)),
                state,
            };
            let (placed, rem): (Vec<usize>, Vec<usize>) =
                (0..task.len()).partition(|&j| p.at_goal(j, &cfg.state));
            f(p, &cfg, &placed, &rem)
        })
    }

    /// Poses from (x, y, θ) triples.
    fn poses(list: &[(f64, f64, f64)]) -> Vec<Pose2> {
        list.iter()
            .map(|&(x, y, th)| Pose2::new(x, y, th))
            .collect()
    }

    /// A mono-NRS search of `task` from its start, for the tests of its candidate order.
    fn test_search<'a>(
        task: &'a Task,
        planner: &'a NrsPlanner,
        budget: &'a Budget,
        goals: Vec<PoseGoal>,
    ) -> Search<'a> {
        Search {
            packed: packed_goals(task, &goals),
            neighbours: goal_neighbours(task, &goals),
            sides: goal_sides(task, &goals),
            pusher: Pusher {
                task,
                params: &planner.params,
                policy: &planner.policy,
                world: &planner.world,
                goals,
                variant: NrsVariant::MonoNrs,
                budget,
                rng: stream_with(0, Stream::Planner, 0),
                counters: Counters::default(),
                seed: 0,
                restart: 0,
                max_restarts: NrsParams::default().max_restarts,
                disturbed: vec![0; task.len()],
                released: Vec::new(),
                memo: RolloutMemo::default(),
            },
            prefix: Segment::default(),
            best: None,
            home: home_pose(task),
            singles_only: false,
            release: Vec::new(),
            failures: 0,
            at_start: 0,
            settle: None,
        }
    }

    fn mono_nrs() -> NrsPlanner {
        NrsPlanner::new(
            NrsVariant::MonoNrs,
            NrsParams::default(),
            Arc::new(corral_mdp::bundled().unwrap()),
        )
    }

    /// Regression (`corral run --task nrs/inside-box-7 --planner nrs --seed
    /// 1179680774479056` ended "stuck" at 6/7 after 33 cycles): Γ left the last object
    /// standing on end beside its slot, 88° from its goal heading, between two placed
    /// neighbours (the arrangement read from the run's trace). No object path turns it into
    /// the slot, so every search failed; a turning push pivots it toward its goal heading
    /// with the placed objects left at their goals.
    #[test]
    fn an_object_standing_on_end_beside_its_slot_is_pivoted_toward_its_goal_heading() {
        let task = Task::load("nrs/inside-box-7", Some(1179680774479056)).unwrap();
        let mut stuck = task.initial.clone();
        stuck.poses = vec![
            Pose2::new(0.029065, -0.108497, -1.610970),
            Pose2::new(-0.147752, -0.132386, 3.139361),
            Pose2::new(-0.094473, 0.126247, -0.126356),
            Pose2::new(0.149287, -0.125327, 3.069352),
            Pose2::new(-0.052765, -0.132395, -0.002212),
            Pose2::new(0.101526, 0.124618, 0.003053),
            Pose2::new(0.006457, 0.132478, -3.141132),
        ];
        with_pusher(&task, |p| {
            let cfg = Config {
                ee: home_pose(&task),
                state: stuck,
            };
            let placed: Vec<usize> = (1..7).collect();
            assert!(placed.iter().all(|&j| p.at_goal(j, &cfg.state)));
            // the premise: no push gets it into its slot from there
            let goal = p.goals[0].pose;
            assert!(p.push(&cfg, &[0], &goal, &placed).is_none());
            let before = p.heading_error(0, &cfg.state);
            let (seg, next) = p.turning_push(&cfg, &[0], &placed).expect("a turning push");
            let after = p.heading_error(0, &next.state);
            assert!(
                after <= before - TURN_MIN_GAIN,
                "{:.1}° -> {:.1}°",
                before.to_degrees(),
                after.to_degrees()
            );
            assert!(placed.iter().all(|&j| p.at_goal(j, &next.state)));
            assert!(matches!(
                seg.steps.last().map(|s| &s.step),
                Some(PlanStep::Push(RobotPush {
                    object: Some(_),
                    ..
                }))
            ));
            assert!(seg.cost > 0.0);
        });
    }

    /// krrt's tree on test/nrs-2 (seed 0) for object 0, docked for a push toward the
    /// origin, its random draws from `seed`: the tree's outcome for a target `dist` that
    /// way, turned by `turn`, and the object's distance to the target before and after.
    fn krrt_tree(
        params: NrsParams,
        seed: u64,
        dist: f64,
        turn: f64,
    ) -> (Option<KrrtPath>, f64, f64) {
        let task = Task::load("test/nrs-2", Some(0)).unwrap();
        let goals = pose_goals(&task).unwrap();
        let budget = Budget::unlimited();
        let start = task.initial.poses[0];
        let dir = (Vec2::new(0.0, 0.0) - start.position()).normalized();
        let target = Pose2::from_parts(start.position() + dir * dist, start.theta + turn);
        let dock = corral_mdp::bundled()
            .unwrap()
            .dock_pose(&start, dock_heading(&start, dir, 1));
        let cfg = Config {
            ee: dock,
            state: task.initial.clone(),
        };
        let planner = NrsPlanner::new(
            NrsVariant::Krrt,
            params,
            Arc::new(corral_mdp::bundled().unwrap()),
        );
        let mut search = test_search(&task, &planner, &budget, goals);
        search.pusher.variant = NrsVariant::Krrt;
        search.pusher.rng = stream_with(seed, Stream::Planner, 0);
        let mut w = search.pusher.docked_world(&cfg, &dock).unwrap();
        let out = search.pusher.krrt(&mut w, &[0], &target);
        let after = w.true_state().poses[0].position().dist(target.position());
        (out, start.position().dist(target.position()), after)
    }

    /// krrt's tree, too small to reach a target half a metre away, ends the push at its node
    /// nearest the target (which PUSH docks again from) when that gained
    /// `krrt_min_progress`, and fails the push when the progress asked for is more than the
    /// table.
    #[test]
    fn a_krrt_tree_that_misses_its_target_ends_at_its_nearest_node_when_that_gained_enough() {
        for progress in [0.05, 100.0] {
            let params = NrsParams {
                krrt_nodes: 40,
                krrt_min_progress: progress,
                ..NrsParams::default()
            };
            let (out, before, after) = krrt_tree(params, 0, 0.5, 0.0);
            if progress > 1.0 {
                assert!(out.is_none(), "progress {progress}");
                continue;
            }
            let out = out.expect("a partial push");
            assert!(!out.reached && !out.path.is_empty());
            assert!(after < before - 0.04, "{before} -> {after}");
        }
    }

    /// A krrt search past its settling time stops at its best partial plan only when that
    /// places more objects than were at their goals at the start.
    #[test]
    fn a_search_settles_past_its_time_only_with_a_plan_that_places_something() {
        let task = Task::load("test/nrs-2", Some(0)).unwrap();
        let planner = mono_nrs();
        let goals = pose_goals(&task).unwrap();
        let budget = Budget::unlimited();
        let mut search = test_search(&task, &planner, &budget, goals);
        search.at_start = 1;
        let partial = |placed| Some((placed, 1.0, Segment::default()));
        for (settle, best, settled) in [
            (None, partial(2), false),
            (Some(0.0), None, false),
            (Some(0.0), partial(1), false),
            (Some(0.0), partial(2), true),
            (Some(3600.0), partial(2), false),
        ] {
            search.settle = settle.map(Budget::seconds);
            search.best = best;
            assert_eq!(search.settled(), settled, "{settle:?}");
        }
    }

    /// krrt's steering control turns the fence toward a far target (pure pursuit) and the
    /// tree runs greedily for the target while it gains: a 30 cm push that also turns its
    /// object by 45° is reached from most seeds, where the rule before (turn by the missing
    /// heading only, no greedy expansion) reached it from none of them.
    #[test]
    fn krrt_steers_by_pure_pursuit_and_runs_greedily_for_its_target() {
        let reached = |params: &NrsParams| {
            (0..8)
                .filter(|&seed| {
                    let (out, _, _) = krrt_tree(params.clone(), seed, 0.3, 45f64.to_radians());
                    out.is_some_and(|o| o.reached)
                })
                .count()
        };
        let now = reached(&NrsParams::default());
        let before = reached(&NrsParams {
            krrt_pursuit: 0.0,
            krrt_greedy: false,
            ..NrsParams::default()
        });
        assert!(
            now >= 4 && before <= 1,
            "reached {now} of 8 (before: {before})"
        );
    }

    #[test]
    fn a_packed_layout_is_filled_from_the_slot_farthest_from_home() {
        let task = Task::load("nrs/tabletop-6", Some(1)).unwrap();
        let planner = mono_nrs();
        let goals = pose_goals(&task).unwrap();
        let home = home_pose(&task);
        let budget = Budget::unlimited();
        let search = test_search(&task, &planner, &budget, goals.clone());
        assert!(search.packed);
        let cfg = Config {
            ee: home,
            state: task.initial.clone(),
        };
        let all: Vec<usize> = (0..task.len()).collect();
        let order: Vec<f64> = search
            .candidates(&cfg, &all)
            .iter()
            .map(|c| goals[c[0]].pose.position().dist(home.position()))
            .collect();
        let farthest = order.iter().cloned().fold(0.0, f64::max);
        assert_eq!(order[0], farthest, "{order:?}");
    }

    /// The objects of `task` whose goals are the slots at `xs` along the row at `y`.
    fn slots_at(goals: &[PoseGoal], y: f64, xs: &[f64]) -> Vec<usize> {
        xs.iter()
            .map(|&x| {
                let at = Vec2::new(x, y);
                (0..goals.len())
                    .find(|&k| goals[k].pose.position().dist(at) < 1e-9)
                    .expect("a goal slot there")
            })
            .collect()
    }

    #[test]
    fn a_bins_goal_slots_neighbour_the_slots_beside_them_in_their_row() {
        let task = Task::load("nrs/inside-box-7", Some(1)).unwrap();
        let goals = pose_goals(&task).unwrap();
        let bottom = slots_at(&goals, -0.1275, &[-0.15, -0.05, 0.05, 0.15]);
        let top = slots_at(&goals, 0.1275, &[-0.10, 0.0, 0.10]);
        let n = goal_neighbours(&task, &goals);
        let sorted = |mut v: Vec<usize>| {
            v.sort_unstable();
            v
        };
        assert_eq!(n[bottom[0]], vec![bottom[1]]);
        assert_eq!(n[bottom[1]], sorted(vec![bottom[0], bottom[2]]));
        assert_eq!(n[bottom[3]], vec![bottom[2]]);
        assert_eq!(
            n[top[1]],
            sorted(vec![top[0], top[2]]),
            "19 cm between the rows"
        );
    }

    #[test]
    fn a_slot_between_two_filled_neighbours_is_shut_in_and_a_row_filled_at_both_ends_walls_in_its_middle(
    ) {
        let task = Task::load("nrs/inside-box-4", Some(1)).unwrap();
        let goals = pose_goals(&task).unwrap();
        let s = slots_at(&goals, -0.1275, &[-0.15, -0.05, 0.05, 0.15]);
        let n = goal_neighbours(&task, &goals);
        let of = |filled: Vec<usize>| move |j: usize| filled.contains(&j);
        assert!(shut_in(&goals, &n, s[1], &of(vec![s[0], s[2]])));
        assert!(!shut_in(&goals, &n, s[1], &of(vec![s[0]])));
        assert!(!shut_in(&goals, &n, s[0], &of(vec![s[1], s[2], s[3]])));
        assert!(walled_in(&goals, &n, s[1], &of(vec![s[0], s[3]])));
        assert!(walled_in(&goals, &n, s[2], &of(vec![s[0], s[3]])));
        assert!(!walled_in(&goals, &n, s[1], &of(vec![s[0]])));
        assert!(!walled_in(&goals, &n, s[2], &of(vec![s[1]])));
        assert!(!walled_in(&goals, &n, s[0], &of(vec![s[1], s[3]])));
    }

    #[test]
    fn a_tabletop_slot_is_not_enclosed_by_its_neighbours_and_the_edge_of_the_reach() {
        // `corral run --task nrs/tabletop-10 --seed 7192712553939205`: the search placed the
        // grid's far middle slot's two column neighbours and then the slot in front of it;
        // the reach ends 7 cm beyond the far column, so no push could bring an object into
        // that slot any more, and the search tried other orders below it until the budget
        // ran out
        let task = Task::load("nrs/tabletop-10", Some(7192712553939205)).unwrap();
        let planner = mono_nrs();
        let goals = pose_goals(&task).unwrap();
        let budget = Budget::unlimited();
        let search = test_search(&task, &planner, &budget, goals.clone());
        let far = slots_at(&goals, 0.0, &[0.3025])[0];
        let [up, down] = [
            slots_at(&goals, 0.075, &[0.3025])[0],
            slots_at(&goals, -0.075, &[0.3025])[0],
        ];
        let front = slots_at(&goals, 0.0, &[0.1975])[0];
        // open toward the front and along its column, not from beyond the reach
        let sides = &search.sides[far];
        assert_eq!(sides.len(), 3, "{sides:?}");
        assert!(sides.iter().all(|d| d.dir.x < 0.5), "{sides:?}");
        let far_enclosed = |filled: &[usize]| {
            enclosed(&goals, &search.neighbours, &search.sides, far, &|j| {
                filled.contains(&j)
            })
        };
        assert!(!far_enclosed(&[up, down]));
        assert!(far_enclosed(&[up, down, front]));
        // the front slot is not a candidate while the far one is empty between its two
        // placed neighbours; the others are
        let rem: Vec<usize> = (0..task.len()).filter(|&k| k != up && k != down).collect();
        assert!(search.encloses_a_slot(&rem, &[front]));
        let mut state = task.initial.clone();
        state.poses[up] = goals[up].pose;
        state.poses[down] = goals[down].pose;
        let cfg = Config {
            ee: search.home,
            state,
        };
        let tried: Vec<usize> = search.candidates(&cfg, &rem).iter().map(|c| c[0]).collect();
        assert!(!tried.contains(&front), "{tried:?}");
        assert!(tried.contains(&far), "{tried:?}");
        // a bin's slot against its wall is not open from the wall
        let bin = Task::load("nrs/inside-box-4", Some(1)).unwrap();
        let bin_goals = pose_goals(&bin).unwrap();
        let corner = slots_at(&bin_goals, -0.1275, &[-0.15])[0];
        let bin_sides = goal_sides(&bin, &bin_goals);
        assert_eq!(bin_sides[corner].len(), 2, "{:?}", bin_sides[corner]);
        // the fence is wider than a bin's slot, but it pushes the last centimetres in from
        // the bin's inside beyond the row, and along the row only the neighbour that way
        // stands in its way (which closes that side already): the fence's way closes no
        // side of a bin's slot that was open
        let mut along = 0;
        for (k, sides) in bin_sides.iter().enumerate() {
            for side in sides {
                for &j in &side.fence_blockers {
                    let to =
                        (bin_goals[j].pose.position() - bin_goals[k].pose.position()).normalized();
                    assert!(to.dot(side.dir) > SAME_WAY_COS, "slot {k} side {side:?}");
                    along += 1;
                }
            }
        }
        assert!(along > 0);
    }

    #[test]
    fn a_tabletop_far_slot_is_enclosed_once_a_near_slot_diagonal_to_it_is_filled() {
        // `corral run --task nrs/tabletop-10 --seed 416803478966969` with the placed-object
        // watch: the far column's slot below the middle stayed empty with the near column's
        // middle slot filled; the 12 cm fence behind an object going in from the front
        // overlaps that near slot's object (slots are 7.5 cm apart), no object path into it
        // was found, and every cycle of the run planned nothing ("stuck" at 7 of 10)
        let task = Task::load("nrs/tabletop-10", Some(416803478966969)).unwrap();
        let planner = mono_nrs();
        let goals = pose_goals(&task).unwrap();
        let budget = Budget::unlimited();
        let search = test_search(&task, &planner, &budget, goals.clone());
        let far = slots_at(&goals, -0.075, &[0.3025])[0];
        let [up, down] = [
            slots_at(&goals, 0.0, &[0.3025])[0],
            slots_at(&goals, -0.15, &[0.3025])[0],
        ];
        let [front, near_up, near_down] = [
            slots_at(&goals, -0.075, &[0.1975])[0],
            slots_at(&goals, 0.0, &[0.1975])[0],
            slots_at(&goals, -0.15, &[0.1975])[0],
        ];
        // from the front, the fence passes over the near slot in front of it and both near
        // slots diagonal to it
        let front_side = search.sides[far]
            .iter()
            .find(|s| s.dir.x < -0.5)
            .expect("open from the front");
        let mut blockers = front_side.fence_blockers.clone();
        blockers.sort_unstable();
        let mut near = vec![front, near_up, near_down];
        near.sort_unstable();
        assert_eq!(blockers, near);
        let far_enclosed = |filled: &[usize]| {
            enclosed(&goals, &search.neighbours, &search.sides, far, &|j| {
                filled.contains(&j)
            })
        };
        assert!(!far_enclosed(&[up, down]));
        assert!(far_enclosed(&[up, down, near_up]));
        // the slot in front of it is entered from the front, past nothing
        let front_open = search.sides[front]
            .iter()
            .find(|s| s.dir.x < -0.5)
            .expect("open from the front");
        assert!(front_open.fence_blockers.is_empty(), "{front_open:?}");
        // so with the far slot's column neighbours placed, the near slot diagonal to it is
        // not a candidate, and the far slot's object is
        let rem: Vec<usize> = (0..task.len()).filter(|&k| k != up && k != down).collect();
        assert!(search.encloses_a_slot(&rem, &[near_up]));
        assert!(!search.encloses_a_slot(&rem, &[far]));
    }

    #[test]
    fn an_object_carried_past_the_tabletops_reach_cannot_be_pushed_back_toward_its_goal() {
        // `corral run --task nrs/tabletop-8 --seed 3306932916761368`: a push of object 2
        // carried object 3 ahead of it to x = 0.38 m, beyond the far column, and later pushes
        // to x = 0.43 m; the fence's centre may not pass x = 0.42 m, so nothing could push
        // it back, and the run ended stuck at 7 of 8. Such a push is now rejected in the
        // model (at 0.38 m pushes at a slant could still work it back)
        let task = Task::load("nrs/tabletop-8", Some(3306932916761368)).unwrap();
        // without `strand_margin` first (the check as it was found)
        let mut planner = mono_nrs();
        planner.params.strand_margin = 0.0;
        let goals = pose_goals(&task).unwrap();
        let budget = Budget::unlimited();
        let search = test_search(&task, &planner, &budget, goals.clone());
        let mut state = task.initial.clone();
        let beyond = Pose2::new(0.43, 0.127, 0.0);
        state.poses[3] = beyond;
        assert!(
            goals[3].pose.position().x < beyond.x,
            "its goal lies back toward the robot"
        );
        assert!(search.pusher.room(3, &state) < 0.0);
        // where it was first carried to, pushes at a slant still work it back
        state.poses[3] = Pose2::new(0.378, 0.066, 0.0);
        assert!(search.pusher.room(3, &state) >= 0.0);
        state.poses[3] = Pose2::new(0.1, 0.066, 0.0);
        assert!(search.pusher.room(3, &state) >= 0.0);
        // a push that carries it there strands it; with the default margin (3 cm), one
        // that leaves it at 0.378 m strands it too, unless it had less room before
        let mut after = state.clone();
        after.poses[3] = beyond;
        assert!(search.pusher.strands(3, &state, &after));
        after.poses[3] = Pose2::new(0.378, 0.066, 0.0);
        assert!(!search.pusher.strands(3, &state, &after));
        let room = search.pusher.room(3, &after);
        assert!(room > 0.0 && room < 0.03, "{room}");
        let default = mono_nrs();
        assert_eq!(default.params.strand_margin, 0.03);
        let search = test_search(&task, &default, &budget, goals.clone());
        assert!(search.pusher.strands(3, &state, &after));
        let mut nearer_edge = after.clone();
        nearer_edge.poses[3].x = 0.39;
        assert!(!search.pusher.strands(3, &nearer_edge, &after));
    }

    #[test]
    fn a_bins_row_is_not_filled_so_that_a_slot_gets_shut_in() {
        let task = Task::load("nrs/inside-box-4", Some(1)).unwrap();
        let planner = mono_nrs();
        let goals = pose_goals(&task).unwrap();
        let budget = Budget::unlimited();
        let search = test_search(&task, &planner, &budget, goals.clone());
        let mut s = slots_at(&goals, -0.1275, &[-0.15, -0.05, 0.05, 0.15]);
        // the farthest slot from home is tried first: make it the one that would shut a
        // slot in (the row's far end, with the second slot from the near end filled)
        if search.home.position().x > 0.0 {
            s.reverse();
        }
        let mut state = task.initial.clone();
        state.poses[s[1]] = goals[s[1]].pose;
        let rem = vec![s[0], s[2], s[3]];
        assert!(search.keeps_slots_open(&rem, &[s[0]]));
        assert!(search.keeps_slots_open(&rem, &[s[2]]));
        assert!(
            !search.keeps_slots_open(&rem, &[s[3]]),
            "walls in the slot between"
        );
        assert!(
            !search.keeps_slots_open(&rem, &[s[2], s[3]]),
            "shuts the rear one in"
        );
        let cfg = Config {
            ee: search.home,
            state,
        };
        let order: Vec<usize> = search.candidates(&cfg, &rem).iter().map(|c| c[0]).collect();
        assert_eq!(order.last(), Some(&s[3]), "{order:?} of {s:?}");
    }
}
