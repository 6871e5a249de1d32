//! The closed-loop pushing strategy (paper 002 Sec. III-B, Fig. 3, in the spirit of UNO Push,
//! its ref. \[83\]): a non-parametric estimate of how an object responds to pushes u = (α, β),
//! learned online from the pushes already made on it and starting from the analytic
//! quasi-static prior, and a short-horizon model-predictive choice of the next push toward a
//! waypoint.
//!
//! Response model. A response is the object's body-frame displacement per metre of pusher
//! travel, (Δx, Δy, Δθ)/d. For a push u the estimate is a Nadaraya–Watson kernel average over
//! past pushes on the same object, with a Gaussian kernel on the angular distance between
//! (α, β) pairs (after folding both by the shape's rotational symmetry), mixed with the prior as
//! `prior_weight` pseudo-observations: r̂(u) = (w₀·r_prior(u) + Σ K(u, u_k)·r_k) / (w₀ + Σ K).
//!
//! Prior (quasi-static, before any push was seen): with δ = α − β − π the offset of the contact
//! from the push line through the centre, the object moves along β by `prior_slip`·cos δ per
//! metre and turns by `prior_turn`·sin δ / R rad per metre (R the bounding radius): a push
//! beside the centre of friction turns the object toward the side it is pushed from.
//!
//! Choice. Candidate pushes aim at the waypoint with small direction offsets and a range of
//! contact offsets; the push distance is the remaining distance, at most `push_distance`.
//! Each feasible candidate (its pusher start free, on the table) is scored by the predicted
//! distance to the waypoint after it and after the best follow-up push (horizon 2); the best
//! first push is returned.

use crate::{check_start, Infeasible, PushAction, PushParams};
use corral_core::math::{symmetric_angle_diff, wrap_angle, Pose2, Vec2};
use corral_core::scene::{ObjectId, Shape, State};
use corral_core::task::Task;
use serde::{Deserialize, Serialize};
use std::collections::{HashMap, VecDeque};
use std::f64::consts::{PI, TAU};

/// Parameters of the closed-loop strategy.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StrategyParams {
    /// Longest single push d_push (m).
    pub push_distance: f64,
    /// Shortest push (m).
    pub min_push_distance: f64,
    /// Direction offsets tried on each side of the line to the waypoint (count per side).
    pub direction_steps: usize,
    /// Largest direction offset (rad).
    pub direction_spread: f64,
    /// Contact offsets tried on each side of the centre line (count per side).
    pub contact_steps: usize,
    /// Largest contact offset δ (rad).
    pub contact_spread: f64,
    /// Planning horizon in pushes (1 or 2).
    pub horizon: usize,
    /// Kernel bandwidth over (α, β) (rad).
    pub bandwidth: f64,
    /// Weight of the prior, in pseudo-observations.
    pub prior_weight: f64,
    /// Prior translation efficiency (m of object per m of pusher) for a centred push.
    pub prior_slip: f64,
    /// Prior rotation gain.
    pub prior_turn: f64,
    /// Weight of orientation error (as arc length at the bounding radius) in the cost.
    pub orientation_weight: f64,
    /// Pushes remembered per object.
    pub max_history: usize,
}

impl Default for StrategyParams {
    fn default() -> Self {
        Self {
            push_distance: 0.03,
            min_push_distance: 0.004,
            direction_steps: 2,
            direction_spread: 0.35,
            contact_steps: 3,
            contact_spread: std::f64::consts::FRAC_PI_4,
            horizon: 2,
            bandwidth: 0.3,
            prior_weight: 1.0,
            prior_slip: 0.8,
            prior_turn: 0.5,
            orientation_weight: 0.0,
            max_history: 64,
        }
    }
}

/// One observed response.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PushResponse {
    /// The push, folded by the shape's symmetry.
    pub u: PushAction,
    /// Body-frame displacement per metre of pusher travel, folded likewise.
    pub per_metre: Pose2,
}

/// The learned response model of one object.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ObjectPushModel {
    /// Past responses, oldest first.
    pub history: VecDeque<PushResponse>,
}

/// A push to execute: where to put the pusher, which way to move it and how far.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PushCommand {
    /// The push in the object's body frame.
    pub u: PushAction,
    /// Pusher pose where the push starts (its heading is the push direction).
    pub start: Pose2,
    /// Push direction in the world frame (rad).
    pub direction: f64,
    /// Distance to move the pusher (m).
    pub distance: f64,
    /// Predicted object pose after the push.
    pub predicted: Pose2,
}

fn fold(shape: &Shape, u: PushAction) -> (PushAction, f64) {
    // rotate (α, β) by a multiple of the symmetry period so α lies in [0, period)
    let period = if shape.symmetry == 0 {
        TAU
    } else {
        TAU / shape.symmetry as f64
    };
    let a = u.alpha.rem_euclid(TAU);
    let k = (a / period).floor();
    let rot = -k * period;
    (
        PushAction {
            alpha: wrap_angle(u.alpha + rot),
            beta: wrap_angle(u.beta + rot),
        },
        rot,
    )
}

fn rotate_pose(p: Pose2, a: f64) -> Pose2 {
    let v = Vec2::new(p.x, p.y).rotated(a);
    Pose2::new(v.x, v.y, p.theta)
}

impl ObjectPushModel {
    /// The analytic quasi-static prior response per metre.
    pub fn prior(shape: &Shape, u: PushAction, p: &StrategyParams) -> Pose2 {
        let delta = wrap_angle(u.alpha - u.beta - PI);
        let along = p.prior_slip * delta.cos().max(0.0);
        let d = Vec2::from_angle(u.beta) * along;
        Pose2::new(
            d.x,
            d.y,
            p.prior_turn * delta.sin() / shape.bounding_radius().max(1e-3),
        )
    }

    /// The estimated response per metre to push `u` (body frame).
    pub fn predict(&self, shape: &Shape, u: PushAction, p: &StrategyParams) -> Pose2 {
        let prior = Self::prior(shape, u, p);
        if self.history.is_empty() {
            return prior;
        }
        let (q, rot) = fold(shape, u);
        let inv = 1.0 / (2.0 * p.bandwidth * p.bandwidth);
        let (mut w, mut acc) = (p.prior_weight, rotate_pose(prior, rot));
        acc.x *= p.prior_weight;
        acc.y *= p.prior_weight;
        acc.theta *= p.prior_weight;
        for r in &self.history {
            let da = wrap_angle(r.u.alpha - q.alpha);
            let db = wrap_angle(r.u.beta - q.beta);
            let k = (-(da * da + db * db) * inv).exp();
            if k < 1e-6 {
                continue;
            }
            w += k;
            acc.x += k * r.per_metre.x;
            acc.y += k * r.per_metre.y;
            acc.theta += k * r.per_metre.theta;
        }
        let mean = Pose2::new(acc.x / w, acc.y / w, acc.theta / w);
        rotate_pose(mean, -rot)
    }

    /// Records the response to push `u` of length `distance` that moved the object from
    /// `before` to `after` (observed poses).
    pub fn record(
        &mut self,
        shape: &Shape,
        u: PushAction,
        distance: f64,
        before: &Pose2,
        after: &Pose2,
        max_history: usize,
    ) {
        if distance.is_nan() || distance <= 1e-4 || !before.is_finite() || !after.is_finite() {
            return;
        }
        let rel = before.relative(after);
        let per = Pose2::new(rel.x / distance, rel.y / distance, rel.theta / distance);
        let (q, rot) = fold(shape, u);
        self.history.push_back(PushResponse {
            u: q,
            per_metre: rotate_pose(per, rot),
        });
        while self.history.len() > max_history.max(1) {
            self.history.pop_front();
        }
    }
}

/// Applies a body-frame response per metre over `d` metres to `pose`.
fn apply(pose: &Pose2, per: &Pose2, d: f64) -> Pose2 {
    pose.compose(&Pose2::new(per.x * d, per.y * d, per.theta * d))
}

/// The closed-loop pushing strategy with one learned model per object.
#[derive(Debug, Clone, Default)]
pub struct ClosedLoopPusher {
    /// Strategy parameters.
    pub params: StrategyParams,
    /// Push parameterisation.
    pub push: PushParams,
    /// Models by object id.
    pub models: HashMap<ObjectId, ObjectPushModel>,
}

impl ClosedLoopPusher {
    /// A strategy with the given parameters.
    pub fn new(params: StrategyParams, push: PushParams) -> Self {
        Self {
            params,
            push,
            models: HashMap::new(),
        }
    }

    fn cost(&self, shape: &Shape, pose: &Pose2, target: &Pose2) -> f64 {
        let dp = pose.position().dist2(target.position());
        let dth = symmetric_angle_diff(pose.theta, target.theta, shape.symmetry)
            * shape.bounding_radius();
        dp + self.params.orientation_weight * dth * dth
    }

    fn candidates(&self, pose: &Pose2, target: &Pose2) -> Vec<PushAction> {
        let p = &self.params;
        let d = target.position() - pose.position();
        let base = if d.norm() > 1e-9 {
            d.angle()
        } else {
            pose.theta
        };
        let mut out = Vec::new();
        let nd = p.direction_steps as i64;
        let nc = p.contact_steps as i64;
        for a in -nd..=nd {
            let dir = base
                + if nd > 0 {
                    p.direction_spread * a as f64 / nd as f64
                } else {
                    0.0
                };
            let beta = wrap_angle(dir - pose.theta);
            for c in -nc..=nc {
                let delta = if nc > 0 {
                    p.contact_spread * c as f64 / nc as f64
                } else {
                    0.0
                };
                out.push(PushAction {
                    alpha: wrap_angle(beta + PI + delta),
                    beta,
                });
            }
        }
        out
    }

    /// The next push for object `object` (index) toward `target`, given the observed
    /// arrangement. Fails with the reason when no candidate push can start (OCCLUDED(P₀) for
    /// every candidate, or off the table).
    pub fn next_push(
        &self,
        task: &Task,
        observed: &State,
        object: usize,
        target: &Pose2,
    ) -> Result<PushCommand, Infeasible> {
        let o = &task.objects[object];
        let model = self.models.get(&o.id).cloned().unwrap_or_default();
        let pose = observed.poses[object];
        let p = &self.params;
        let dist = pose.position().dist(target.position());
        let d1 = dist.clamp(p.min_push_distance, p.push_distance);
        let mut scored: Vec<(f64, PushAction, Pose2, Pose2)> = Vec::new();
        let mut first_err = None;
        for u in self.candidates(&pose, target) {
            let start = match check_start(task, observed, object, u, &self.push) {
                Ok(s) => s,
                Err(e) => {
                    first_err.get_or_insert(e);
                    continue;
                }
            };
            let s1 = apply(&pose, &model.predict(&o.shape, u, p), d1);
            scored.push((self.cost(&o.shape, &s1, target), u, s1, start));
        }
        if scored.is_empty() {
            return Err(first_err.unwrap_or(Infeasible::NoContact));
        }
        scored.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut best = scored[0];
        if p.horizon >= 2 {
            let mut best_total = f64::INFINITY;
            for cand in scored.iter().take(6) {
                let s1 = cand.2;
                let d2 = s1
                    .position()
                    .dist(target.position())
                    .clamp(p.min_push_distance, p.push_distance);
                let follow = self
                    .candidates(&s1, target)
                    .into_iter()
                    .map(|u2| {
                        self.cost(
                            &o.shape,
                            &apply(&s1, &model.predict(&o.shape, u2, p), d2),
                            target,
                        )
                    })
                    .fold(f64::INFINITY, f64::min);
                let total = follow + 0.25 * cand.0;
                if total < best_total {
                    best_total = total;
                    best = *cand;
                }
            }
        }
        let (_, u, predicted, start) = best;
        Ok(PushCommand {
            u,
            start,
            direction: wrap_angle(pose.theta + u.beta),
            distance: d1,
            predicted,
        })
    }

    /// Records what a push did to the object (observed poses before and after).
    pub fn record(
        &mut self,
        task: &Task,
        object: usize,
        cmd: &PushCommand,
        before: &Pose2,
        after: &Pose2,
    ) {
        let o = &task.objects[object];
        let max = self.params.max_history;
        self.models.entry(o.id).or_default().record(
            &o.shape,
            cmd.u,
            cmd.distance,
            before,
            after,
            max,
        );
    }

    /// Pushes remembered for an object.
    pub fn history_len(&self, id: ObjectId) -> usize {
        self.models.get(&id).map_or(0, |m| m.history.len())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube() -> Shape {
        Shape::cuboid(0.04, 0.04)
    }

    #[test]
    fn prior_moves_along_the_push_and_turns_with_the_offset() {
        let p = StrategyParams::default();
        let straight = ObjectPushModel::prior(
            &cube(),
            PushAction {
                alpha: PI,
                beta: 0.0,
            },
            &p,
        );
        assert!(
            (straight.x - p.prior_slip).abs() < 1e-12
                && straight.y.abs() < 1e-12
                && straight.theta.abs() < 1e-12
        );
        let left = ObjectPushModel::prior(
            &cube(),
            PushAction {
                alpha: PI + 0.5,
                beta: 0.0,
            },
            &p,
        );
        assert!(left.theta > 0.0 && left.x < straight.x);
    }

    #[test]
    fn learning_replaces_the_prior_near_observed_pushes() {
        let p = StrategyParams::default();
        let mut m = ObjectPushModel::default();
        let u = PushAction {
            alpha: PI,
            beta: 0.0,
        };
        // the object really moves 0.5 m per m and drifts to +y
        for _ in 0..10 {
            m.record(
                &cube(),
                u,
                0.02,
                &Pose2::new(0.0, 0.0, 0.0),
                &Pose2::new(0.01, 0.002, 0.0),
                64,
            );
        }
        let r = m.predict(&cube(), u, &p);
        assert!((r.x - 0.5).abs() < 0.05, "{r:?}");
        assert!((r.y - 0.1).abs() < 0.02, "{r:?}");
        // far from any observation the prior still rules
        let far = PushAction {
            alpha: PI + 0.7,
            beta: PI / 2.0 + 0.4,
        };
        let rp = ObjectPushModel::prior(&cube(), far, &p);
        let rf = m.predict(&cube(), far, &p);
        assert!((rf.x - rp.x).abs() < 0.05 && (rf.y - rp.y).abs() < 0.05);
    }

    #[test]
    fn symmetry_shares_experience_between_faces() {
        let p = StrategyParams::default();
        let mut m = ObjectPushModel::default();
        // pushes toward +x on the −x face
        for _ in 0..10 {
            m.record(
                &cube(),
                PushAction {
                    alpha: PI,
                    beta: 0.0,
                },
                0.02,
                &Pose2::default(),
                &Pose2::new(0.012, 0.0, 0.0),
                64,
            );
        }
        // a push toward +y on the −y face of a square is the same push rotated by 90°
        let r = m.predict(
            &cube(),
            PushAction {
                alpha: -PI / 2.0,
                beta: PI / 2.0,
            },
            &p,
        );
        assert!((r.y - 0.6).abs() < 0.05 && r.x.abs() < 0.02, "{r:?}");
    }

    #[test]
    fn next_push_heads_for_the_target_from_behind() {
        let task = Task::load("test/sort-4", Some(0)).unwrap();
        let s = task.initial.clone();
        let pusher = ClosedLoopPusher::default();
        let i = 0;
        let p = s.poses[i].position();
        let target = Pose2::from_parts(p + (-p).normalized() * 0.05, s.poses[i].theta);
        let cmd = pusher.next_push(&task, &s, i, &target).unwrap();
        let to_target = (target.position() - p).angle();
        assert!(wrap_angle(cmd.direction - to_target).abs() <= 0.36);
        // the pusher starts on the far side of the object from the target
        assert!((p - cmd.start.position()).dot(target.position() - p) > 0.0);
        assert!(cmd.predicted.position().dist(target.position()) < p.dist(target.position()));
        assert!(cmd.distance <= 0.03 + 1e-12);
    }
}
