//! plRS, the piecewise-linear non-monotone rearrangement search of Krontiris and Bekris
//! (\[2\] in paper 000), extended to pushing as paper 000 Sec. V-A does: the same tree search
//! with backtracking over the order of the objects as NRS ([`crate::nrs`]), but every object
//! moves alone along a **collision-free** path, one that avoids every other object as well
//! as the static obstacles.
//!
//! When no such path exists, the objects blocking the object's path (the one that ignores
//! movable objects) are first pushed off the way, each to the nearest free pose: the first
//! pose, on rings of growing radius around the blocker, that is clear of everything, keeps
//! one object size from the blocked path and covers no unplaced object's goal. Then the
//! object is pushed along its now collision-free path. The moved blockers stay unplaced and
//! are rearranged later (the non-monotone part). Every push is a policy push, as in NRS.

use crate::nrs::{Config, Search, Segment};
use crate::paths::{object_path, Blockers};
use corral_core::geometry::point_segment_distance;
use corral_core::math::{Pose2, Vec2};

impl Search<'_> {
    /// Places object `o` the plRS way: along a collision-free path, after moving the objects
    /// that block it. Returns the pushes and the configuration after them.
    pub(crate) fn plrs_place(
        &mut self,
        cfg: &Config,
        o: usize,
        rem: &[usize],
        placed: &[usize],
    ) -> Option<(Segment, Config)> {
        let p = &mut self.pusher;
        let goal = p.goals[o].pose;
        let others: Vec<usize> = rem.iter().copied().filter(|&k| k != o).collect();
        let mut all_obstacles = placed.to_vec();
        all_obstacles.extend(&others);
        let free = Blockers {
            task: p.task,
            state: &cfg.state,
            objects: &all_obstacles,
        };
        let rrt = p.rrt();
        if object_path(&free, o, &goal, &rrt, &mut p.rng, p.budget).is_some() {
            return p.push_avoiding(cfg, &[o], &goal, placed, &others);
        }
        // the path among the static obstacles and placed objects only, and what is on it
        let static_only = Blockers {
            task: p.task,
            state: &cfg.state,
            objects: placed,
        };
        let path = object_path(&static_only, o, &goal, &rrt, &mut p.rng, p.budget)?;
        let size = p.task.objects[o].shape.size();
        let corridor = |q: Vec2| {
            path.windows(2)
                .map(|w| point_segment_distance(q, w[0].position(), w[1].position()))
                .fold(f64::INFINITY, f64::min)
        };
        let reach = |k: usize| {
            p.task.objects[k].shape.bounding_radius() + p.task.objects[o].shape.bounding_radius()
        };
        let mut blocking: Vec<(f64, usize)> = others
            .iter()
            .copied()
            .filter(|&k| corridor(cfg.state.position(k)) < reach(k))
            .map(|k| (cfg.state.position(o).dist(cfg.state.position(k)), k))
            .collect();
        blocking.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let mut seg = Segment::default();
        let mut cur = cfg.clone();
        for (_, b) in blocking {
            let target = {
                let mut obst = placed.to_vec();
                obst.extend(rem.iter().copied().filter(|&k| k != b));
                let bl = Blockers {
                    task: p.task,
                    state: &cur.state,
                    objects: &obst,
                };
                let c = cur.state.poses[b];
                let goals_in_use: Vec<Vec2> =
                    rem.iter().map(|&k| p.goals[k].pose.position()).collect();
                let mut found = None;
                'rings: for ring in 1..=8 {
                    let r = size * (0.6 + 0.4 * ring as f64);
                    for k in 0..16 {
                        let a = k as f64 * std::f64::consts::TAU / 16.0;
                        let q = Pose2::from_parts(c.position() + Vec2::from_angle(a) * r, c.theta);
                        if bl.object_free(b, &q, 0.005)
                            && corridor(q.position()) >= reach(b) + 0.01
                            && goals_in_use.iter().all(|g| g.dist(q.position()) > size)
                        {
                            found = Some(q);
                            break 'rings;
                        }
                    }
                }
                found?
            };
            let (s, c) = p.push(&cur, &[b], &target, placed)?;
            seg = seg.then(s);
            cur = c;
        }
        let others_now: Vec<usize> = rem.iter().copied().filter(|&k| k != o).collect();
        let (s, c) = p.push_avoiding(&cur, &[o], &goal, placed, &others_now)?;
        Some((seg.then(s), c))
    }
}
