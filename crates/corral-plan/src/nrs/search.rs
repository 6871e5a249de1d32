//! Alg. 1's depth-first search with backtracking, restarts with cutoffs, releases, and
//! nesting into the plan kept.

use super::*;
use std::collections::HashMap;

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
    /// How often each ordered pair (rear, front) failed as a nested push in this planning
    /// call; one that failed `max_pair_failures` times is no longer tried.
    pub(crate) pair_failures: HashMap<(usize, usize), usize>,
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

impl Search<'_> {
    /// Whether placing `l` leaves a slot of the objects still to place that was open
    /// enclosed ([`enclosed`]).
    pub(super) fn encloses_a_slot(&self, rem: &[usize], l: &[usize]) -> bool {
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
    pub(super) fn keeps_slots_open(&self, rem: &[usize], l: &[usize]) -> bool {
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
            // a pair that failed `max_pair_failures` times in this call is not tried again:
            // its place goes to a singleton
            pairs.retain(|&(_, b, a)| {
                self.pair_failures.get(&(b, a)).copied().unwrap_or(0) < p.params.max_pair_failures
            });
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

    /// The second search of a planning call (`compare_singles`' singles search, or a packed
    /// replan's nested search under `replan_singles_first`): [`Self::search_restarting`]
    /// from `cfg` again, with single pushes only or not, from the random stream `rng` and
    /// its own restart count, the plan of the first search forgotten.
    pub(super) fn search_again(
        &mut self,
        cfg: &Config,
        all: &[usize],
        singles_only: bool,
        rng: Rng,
    ) -> Option<Segment> {
        self.singles_only = singles_only;
        self.pusher.rng = rng;
        self.pusher.restart = 0;
        self.prefix = Segment::default();
        self.search_restarting(cfg, all)
    }

    /// [`Self::search`] of every object from `cfg`, started over with fresh random draws
    /// after a failure, up to `max_restarts` times within the budget.
    ///
    /// Run *r* of the search gives up after `restart_cutoff` · 2^*r* failed candidates
    /// ([`restart_cutoff`]); the last one allowed (`r = max_restarts`) has no cutoff.
    pub(super) fn search_restarting(&mut self, cfg: &Config, all: &[usize]) -> Option<Segment> {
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
    pub(super) fn cutoff(&self) -> Option<usize> {
        let p = &self.pusher;
        restart_cutoff(p.params.restart_cutoff, p.restart, p.max_restarts)
    }

    /// Whether the search stops here and the planning call returns its best partial plan:
    /// past [`Search::settle`] with a plan that places more objects than were at their
    /// goals at the start (`krrt_settle_share`).
    pub(super) fn settled(&self) -> bool {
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
    pub(super) fn search_releasing(&mut self, cfg: &Config, all: &[usize]) -> Option<Segment> {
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
    pub(super) fn placed_nothing(&self, at_start: usize) -> bool {
        self.best.as_ref().is_none_or(|b| b.0 <= at_start)
            && !self.pusher.budget.exhausted(&self.pusher.counters)
    }

    /// When the search places nothing because the fence is boxed in: up to
    /// `max_opening_pushes` preparatory pushes ([`Pusher::opening_push`]), the search run
    /// again ([`Self::search_restarting`]) after each, until it places something. Returns
    /// the pushes followed by the plan found, or `None` — with [`Self::best`] then holding
    /// the pushes and what the last search placed after them, so that a closed loop
    /// executes them and replans.
    pub(super) fn search_opening(&mut self, cfg: &Config, all: &[usize]) -> Option<Segment> {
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
    pub(super) fn replay(&mut self, cfg: &Config, order: &[Vec<usize>]) -> Option<Segment> {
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
    pub(super) fn nest_singles(&mut self, plan: Segment) -> Segment {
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
            let placed = found
                .as_ref()
                .is_some_and(|(_, next)| l.iter().all(|&k| self.pusher.at_goal(k, &next.state)));
            let Some((seg, next)) = found.filter(|_| placed) else {
                self.failures += 1;
                if let [b, a] = l[..] {
                    *self.pair_failures.entry((b, a)).or_insert(0) += 1;
                }
                continue;
            };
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
