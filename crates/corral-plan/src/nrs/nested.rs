//! NESTED-PUSH (Alg. 3) with RDV-POSE and NEAREST-POSE (Alg. 4, 5), and the expected
//! saving and chain-turn filters that order and prune Alg. 1's pairs.

use super::*;

impl Pusher<'_> {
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
}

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
