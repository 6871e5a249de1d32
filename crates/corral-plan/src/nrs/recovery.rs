//! corral's pushes for a search that places nothing: preparatory (opening), escape,
//! turning and settling pushes (module docs of `nrs`).

use super::*;

impl Pusher<'_> {
    /// Whether the fence, from `cfg`, reaches a free docking pose for pushing object `j`
    /// to its goal along the straight line there (the docking poses PUSH tries first:
    /// path-oriented, flush, then random within ±45°, each centred and slid).
    pub(super) fn dockable(&mut self, cfg: &Config, j: usize) -> bool {
        let waypoints = resample(
            &[cfg.state.poses[j], self.goals[j].pose],
            self.params.horizon_length,
        );
        waypoints.is_empty() || self.dock(cfg, &[j], &waypoints).is_some()
    }

    /// Whether a push from `before` to `after` knocks loose object `j` near its slot
    /// (within [`SETTLE_NEAR`] of its goal) more than [`KNOCK_SLIP`] farther from it, off
    /// its goal, to where the fence cannot get behind it ([`Self::dockable`]).
    pub(super) fn knocks(&mut self, before: &Config, after: &Config, j: usize) -> bool {
        let goal = self.goals[j].pose.position();
        let off0 = before.state.position(j).dist(goal);
        let off1 = after.state.position(j).dist(goal);
        off0 <= SETTLE_NEAR
            && off1 > off0 + KNOCK_SLIP
            && !self.at_goal(j, &after.state)
            && !self.dockable(after, j)
    }

    /// Whether the fence can push object `j` at `cfg` back toward its goal, as far as the
    /// static obstacles and the other objects tell without a transit: for some push heading
    /// within 45° of the way to its goal, the fence docked behind the object (centred or
    /// slid along the face) is clear, and the object moved [`WORK_SHIFT`] that way stays
    /// clear of the static obstacles. What [`Self::dockable`] misses against a wall: a
    /// docking pose may be free there for a push at a slant into the wall, which does not
    /// move the object.
    pub(super) fn way_back_clear(&self, cfg: &Config, j: usize) -> bool {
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
    pub(super) fn opening_push(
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
    pub(super) fn escape_push(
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
    pub(super) fn heading_error(&self, k: usize, s: &State) -> f64 {
        let g = &self.goals[k];
        symmetric_angle_diff(s.poses[k].theta, g.pose.theta, g.symmetry).abs()
    }

    /// A turning push (corral's, see the module docs): of the objects in `rem` turned at
    /// least [`TURN_MIN_ERROR`] from their goals, one is pushed straight by the fence
    /// against one end of a face, so that it pivots. The fence is put against the object
    /// in [`TURN_HEADINGS`] directions from its body axis, slid toward either end of the
    /// face so that it covers [`TURN_COVER`] shares of it, and pushed [`TURN_STEPS`]
    /// straight ahead, each simulated in the model. Of the pushes after which the object is
    /// at least [`TURN_MIN_GAIN`] nearer its goal heading, `placed` undisturbed, no loose
    /// object near its slot knocked where the fence cannot get behind it ([`Self::knocks`]),
    /// and that the fence reaches by a clear transit, the one of the largest gain is
    /// returned (the shortest on a tie).
    ///
    /// An object less turned, within [`SETTLE_NEAR`] of its goal but not at it (wedged in
    /// its slot between placed neighbours, turned or shifted just past its tolerance, where
    /// no object path leads out and back in; or square to its slot but shifted along a
    /// bin's wall, where the fence centred on its face overlaps the wall), gets a *settling
    /// push* instead: the fence square to one of the goal's faces or at a multiple of 22.5°
    /// from them, centred or slid by [`SETTLE_LATERALS`], pushed [`SETTLE_STEPS`] (and the
    /// rest of the way plus [`SETTLE_BEYOND`] from farther off); in any direction when the
    /// object is within its position tolerance (a flat fence presses it square as it moves
    /// it), otherwise within [`SETTLE_MAX_ANGLE`] of the way to its goal. The fence is
    /// also put, the same ways, behind each placed neighbour touching the object from
    /// behind (its centre [`SETTLE_CHAIN_BEHIND`] or more behind the object's along the
    /// push), which pushes the object through it: an object pressed against a neighbour
    /// short of its slot, where the fence cannot get between them. One that leaves the
    /// object at its goal is taken when no pivot is, the one that leaves it nearest first;
    /// the settling pushes are simulated only when no pivot passes its checks.
    ///
    /// Both are robot pushes (the pusher's path executed as planned), not policy pushes:
    /// the policy drives an object along a path, and these have none.
    pub(super) fn turning_push(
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
                match turn.through {
                    Some(j) => format!("settling push of {k} through {j}: at its goal"),
                    None => format!("settling push of {k}: at its goal"),
                }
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
                if settle && e0 < TURN_MIN_ERROR && off0 > SETTLE_NEAR {
                    trace(format_args!(
                        "settling push of {k}: {off0:.3} m off its goal, farther than {SETTLE_NEAR} m"
                    ));
                }
                continue;
            }
            let (pos_tol, rot_tol) = (g.position_tolerance, g.rotation_tolerance);
            // a pivot's fence is flush on a face of the object and covers one end of it; a
            // settling push's fence is square to the goal's faces, so that it presses the
            // object square as it moves it
            let base = if settle { g.pose.theta } else { p.theta };
            // the placed neighbours it touches (a loose one shoved along is not checked as a
            // placed one is, and may be turned where no push works it any more)
            let touching: Vec<usize> = if settle {
                Blockers {
                    task: self.task,
                    state: &cfg.state,
                    objects: placed,
                }
                .touching(k)
            } else {
                Vec::new()
            };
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
                // the fence behind the object, and for a settling push also behind a placed
                // neighbour that touches it from behind, pushing the two as a chain: an
                // object pressed against a neighbour short of its slot, where the fence
                // cannot get between them (the tabletop's grid)
                let rears: Vec<usize> = std::iter::once(k)
                    .chain(touching.iter().copied().filter(|&j| {
                        (p.position() - cfg.state.position(j)).dot(dir) > SETTLE_CHAIN_BEHIND
                    }))
                    .collect();
                let mut docks = Vec::with_capacity(rears.len() * laterals.len());
                for &rear in &rears {
                    for &lateral in &laterals {
                        let dock =
                            self.policy
                                .slid_dock_pose(&cfg.state.poses[rear], heading, lateral);
                        docks.push(((rear != k).then_some(rear), dock));
                    }
                }
                for (through, start) in docks {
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
                                through,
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
    /// every nudged placement one that can be pushed back, no loose object near its slot
    /// knocked where the fence cannot get behind it, and a clear transit.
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
        // nor a loose object near its slot (a neighbour just off it, as the observation
        // has it) knocked farther from it where the fence cannot get behind it: pressed
        // against a placed neighbour short of its slot, it is lost for good
        let knocked = (0..self.task.len())
            .find(|&j| j != k && !placed.contains(&j) && self.knocks(cfg, &t.end, j));
        if let Some(j) = knocked {
            trace(format_args!(
                "turning push of {k}: knocks object {j} where the fence cannot get behind it"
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
    /// The neighbour the fence pushes it through, if any (a settling push's chain).
    through: Option<usize>,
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
pub(super) const TURN_MIN_ERROR: f64 = 20.0 * std::f64::consts::PI / 180.0;

/// How much farther from its goal a turning push may leave the object it turns (m)
/// without the fence docking for its push back ([`Pusher::turning_push`]).
pub(super) const TURN_MAX_DRIFT: f64 = 0.015;
/// How far [`Pusher::way_back_clear`] moves an object toward its goal for its clearance
/// test (m).
const WORK_SHIFT: f64 = 0.02;
/// How near its goal position an object left square to its goal by a turning push is at its
/// slot, so that the fence need not push it back (m): twice the tasks' 1 cm position
/// tolerance.
pub(super) const WORK_NEAR: f64 = 0.02;

/// Least turn toward its goal heading that a turning push must give (rad): 10°.
pub(super) const TURN_MIN_GAIN: f64 = 10.0 * std::f64::consts::PI / 180.0;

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

/// How far behind a settling push's object, along the push, a neighbour touching it must
/// have its centre for the fence to push the object through it (m): one behind it, not
/// beside it.
const SETTLE_CHAIN_BEHIND: f64 = 0.03;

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
pub(super) fn slide_clear(task: &Task, from: &Pose2, u: Vec2, d: f64) -> bool {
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
