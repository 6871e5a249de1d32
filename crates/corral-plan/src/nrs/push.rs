//! PUSH (Alg. 6): docking poses, the transit to them, the policy along the object path,
//! and the checks on where a push leaves the objects.

use super::*;

impl Pusher<'_> {
    pub(crate) fn at_goal(&self, i: usize, s: &State) -> bool {
        self.within(i, s, 1.0)
    }

    /// Whether object `i` is within `goal_margin` of its goal tolerances (a placement that
    /// needs no further push).
    pub(super) fn well_placed(&self, i: usize, s: &State) -> bool {
        self.within(i, s, self.params.goal_margin)
    }

    /// Whether placed object `j` is still placed after a push from `before` to `after`: at
    /// its goal, and moved by at most [`PLACED_SLIP`].
    pub(super) fn stays_placed(&self, j: usize, before: &State, after: &State) -> bool {
        after.poses[j].position().dist(before.poses[j].position()) <= PLACED_SLIP
            && self.at_goal(j, after)
    }

    /// The fence's room to work object `j` at its pose in `s` back toward its goal
    /// ([`reach_slack`], m; negative: stranded beyond the reach).
    pub(super) fn room(&self, j: usize, s: &State) -> f64 {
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
    pub(super) fn strands(&self, j: usize, before: &State, after: &State) -> bool {
        if after.poses[j].position().dist(before.poses[j].position()) <= PLACED_SLIP
            || self.at_goal(j, after)
        {
            return false;
        }
        let room = self.room(j, after);
        room < 0.0 || (room < self.params.strand_margin && room < self.room(j, before))
    }

    /// Whether object `i` is within `share` of its goal's position and rotation tolerances.
    pub(super) fn within(&self, i: usize, s: &State, share: f64) -> bool {
        let g = &self.goals[i];
        let p = s.poses[i];
        p.position().dist(g.pose.position()) <= share * g.position_tolerance
            && self.heading_error(i, s) <= share * g.rotation_tolerance
    }

    /// The expected saving of the ordered pair (rear `b`, front `a`) in `s`
    /// ([`expected_saving`]) when it is worth trying as a nested push: the front object's
    /// chain turns at most `max_chain_turn_deg` ([`chain_turn`]) and the saving exceeds
    /// `min_saving`; else `None`.
    pub(super) fn pair_saving(&self, s: &State, b: usize, a: usize) -> Option<f64> {
        let max_turn = self.params.max_chain_turn_deg.to_radians();
        if chain_turn(self.task, s, &self.goals, a) > max_turn {
            return None;
        }
        let saving = expected_saving(self.task, s, &self.goals, b, a);
        (saving > self.params.min_saving).then_some(saving)
    }

    /// Whether this variant pushes chains ([`pushes_chains`]).
    pub(super) fn nests(&self) -> bool {
        pushes_chains(self.variant, self.params, self.policy)
    }

    pub(super) fn planar(&self) -> bool {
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
    pub(super) fn transit_clear(
        &self,
        cfg: &Config,
        transit: &[Pose2],
        dock: &Pose2,
    ) -> Option<(f64, u64)> {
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
    pub(super) fn docked_world(&self, cfg: &Config, dock: &Pose2) -> Option<ExecutionWorld> {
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
    pub(super) fn dock(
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
    pub(super) fn push_join(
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

    /// A robot push's plan steps: the transit to its start, then the push, which the model
    /// predicts ends at `after`.
    pub(super) fn robot_push_steps(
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
}
