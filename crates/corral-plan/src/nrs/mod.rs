//! NRS: the nested rearrangement search of Song and Boularias, "Object Rearrangement with
//! Nested Nonprehensile Manipulation Actions" (paper 000, Alg. 1–6), with its variants
//! `mono-nrs` and `krrt` (Sec. V-A).
//!
//! NRS plans open-loop in its model — the execution world with the pushing policy's fitted
//! friction and mass and exact observations — and every push in it is a policy push: the
//! end-effector docks behind a chain of objects and the MDP policy of Sec. IV-C drives it so
//! that the chain's front object follows an RRT* path ([`crate::paths`]).
//!
//! The code follows the paper, one file per part: `search.rs` (Alg. 1 and corral's
//! restarts, releases and nesting into the plan kept), `nested.rs` (NESTED-PUSH with
//! RDV-POSE and NEAREST-POSE, Alg. 3–5, and the pairs' expected saving), `push.rs` (PUSH,
//! Alg. 6: docking, transit, the policy along the object path), `krrt.rs` (krrt's
//! kinodynamic RRT in place of the policy), `recovery.rs` (corral's preparatory, escape,
//! turning and settling pushes), `layout.rs` (packed goal layouts) and `tests.rs`; this file
//! holds the planner and the types they share ([`Config`], `Segment`, `Pusher`).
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
//!   - A pair that failed `max_pair_failures` times as a nested push in the planning call
//!     (in any branch or restart) is not tried again in it, and its place goes to a
//!     singleton: in a packed layout one pair can otherwise fail hundreds of times, each
//!     also keeping a singleton out of the level.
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
//! * **A packed layout's replans search single pushes first** (corral's,
//!   `replan_singles_first`): a replan starts from where a plan's execution left the
//!   objects, most of them placed in a bin or the tabletop's grid, and there the nested
//!   search rarely finds a plan; run first, its failure took half of each replan's time.
//!   So a replanning call (`Problem::cycle` > 0) of a packed layout searches as mono-NRS
//!   does first, with the whole budget, and keeps its plan; only when it finds none does
//!   the nested search run, with the rest of the budget (its pairs may move what no single
//!   push does). In the traced replans where the singles search found a plan, a nested
//!   search run after it found a cheaper one in none of eight. A first planning call,
//!   where nesting pays, searches nested first as above.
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
//!   rotation tolerance, provided each has a path back to its goal and a dock. A loose
//!   object within 6 cm of its goal (a neighbour the observation has just off its slot)
//!   must not be knocked more than 1 mm farther from it, off its goal, to where no dock is
//!   free (pressed against a placed neighbour short of its slot). Then the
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
//!   within its position tolerance, else within 67.5° of the way to its goal. The fence
//!   is also put behind a placed neighbour that touches the object from behind (its
//!   centre 3 cm or more behind it along the push), so that it pushes the two as a chain:
//!   a tabletop object pressed against a neighbour a centimetre or two short of its slot,
//!   where the fence cannot get between them, is settled through the neighbour, which
//!   moves as far and must stay placed or be nudged as for turning pushes (a loose
//!   neighbour shoved along would be checked less). The push that leaves it nearest its
//!   goal, at it and with the placed objects kept as for turning pushes, is taken when no
//!   turning push is. They are simulated only when no pivot is taken.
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

mod krrt;
mod layout;
mod nested;
mod push;
mod recovery;
mod search;
#[cfg(test)]
mod tests;

pub(crate) use layout::*;
pub(crate) use nested::*;
pub(crate) use search::*;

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

/// How much farther from its goal a turning or settling push may move a loose object
/// near its slot (m) where the fence cannot get behind it afterwards: a few millimetres
/// press a neighbour just off its slot against a placed one ([`Pusher::turning_push`]).
const KNOCK_SLIP: f64 = 0.001;

/// How far the first push of a search may move a released placement (m): far enough to
/// drag a neighbour it rests against, not so far that the plan carries it away.
const RELEASE_NUDGE: f64 = 0.03;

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

/// Reports a complete plan found before the planning call ends (the first of
/// `compare_singles`' two searches), the moment it is found, as every planner does.
fn report_solution(observer: &mut dyn PlanObserver, task: &Task, start: &State, seg: &Segment) {
    let plan = Plan {
        steps: seg.steps.clone(),
    };
    let end = plan.final_prediction().unwrap_or(start);
    observer.solution_found(&plan, task.goal.heuristic(task, end));
}

/// A nested search's outcome for the trace: its nested pushes and travel, or "no plan".
fn nested_outcome(plan: Option<&Segment>) -> String {
    plan.map_or("no plan".to_string(), |f| {
        format!("{} nested pushes, {:.2} m", f.nested, f.cost)
    })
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
            pair_failures: Default::default(),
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
        // whether the plan kept has gone to the observer already
        let mut reported = false;
        let stream = || stream_with(problem.seed, Stream::Planner, problem.cycle);
        // `replan_singles_first`: a replan of a packed layout searches with single pushes
        // first, and with nested pushes only when that finds no plan
        let singles_first =
            compare && packed && problem.cycle > 0 && self.params.replan_singles_first;
        // the budget of the singles search after a nested search run first:
        // `singles_time_factor` × the nested search's time against a nested plan in hand,
        // the budget left when there is none
        let second_budget;
        let mut full = if singles_first {
            search.singles_only = true;
            search.pusher.budget = budget;
            let alone = search.search_restarting(&cfg, &all);
            let singles_s = t0.elapsed().as_secs_f64();
            match alone {
                Some(alone) => {
                    trace(format_args!(
                        "replan, singles search first: {:.2} m in {singles_s:.1} s",
                        alone.cost
                    ));
                    Some(alone)
                }
                // no singles plan: the nested search has the budget left (its pairs may
                // move what no single push does), as the singles search has when a
                // nested search first finds none
                None if !budget.exhausted(&search.pusher.counters) => {
                    let nested = search.search_again(&cfg, &all, false, stream());
                    trace(format_args!(
                        "replan, singles search first: no plan in {singles_s:.1} s; nested search: {} in {:.1} s",
                        nested_outcome(nested.as_ref()),
                        t0.elapsed().as_secs_f64() - singles_s,
                    ));
                    nested
                }
                alone => alone,
            }
        } else {
            let nested = search.search_restarting(&cfg, &all);
            let nested_s = t0.elapsed().as_secs_f64();
            // the nested search's own plan has no nested push (read before the singles
            // search may replace it, so that the trace does not credit the nested search
            // with its plan)
            let nested_plain = nested.as_ref().is_some_and(|f| f.nested == 0);
            // `compare_singles`: a plan with nested pushes against one of single pushes
            // only, searched as mono-NRS searches (the same random streams), with the
            // budget left; a first plan without nested pushes is already one of single
            // pushes. With a plan in hand, the singles search only competes with it
            second_budget = match &nested {
                Some(_) => budget.capped(nested_s * self.params.singles_time_factor),
                None => budget.clone(),
            };
            search.pusher.budget = &second_budget;
            let mut full = nested;
            if compare
                && full.as_ref().is_none_or(|f| f.nested > 0)
                && !budget.exhausted(&search.pusher.counters)
            {
                if let Some(first) = &full {
                    report_solution(observer, task, problem.start, first);
                    reported = true;
                }
                let alone = search.search_again(&cfg, &all, true, stream());
                trace(format_args!(
                    "nested search: {} in {:.1} s; singles search: {} in {:.1} s",
                    nested_outcome(full.as_ref()),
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
            if compare && nested_plain {
                trace(format_args!(
                    "nested search: a plan without nested pushes in {nested_s:.1} s"
                ));
            }
            full
        };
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
