//! [`ArmTracker`]: the arm state the executor drives every control tick — moves between
//! pusher poses by IK, follows pushes with the Eq. 8 controller, and stops and returns to the
//! configuration the push started from when a monitor fires.

use crate::control::ControlParams;
use crate::ik::{ArmError, IkParams};
#[cfg(test)]
use crate::kinematics::pose_error;
use crate::kinematics::{down_rotation, pusher_pose_of, rot_log, KinConsts, Trig};
use crate::model::{panda_ready, ArmModel, BasePose, Joints, Tool, N_JOINTS};
use crate::monitor::{MonitorEvent, MonitorParams};
use crate::step::{self, collision_reach, CollisionGuard, Config};
use corral_core::math::Pose2;
use nalgebra::{Matrix3, Rotation3, Vector3, Vector6};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Inner radius (m, horizontal distance from the base axis) of the annulus the default
/// pusher reaches pointing down at push and transit height: IK from the ready pose succeeds
/// from 0.265–0.285 m (depending on the direction) outwards; closer in the elbow runs into its
/// limit (q4 → −3.07). 1–2 cm kept as margin.
pub const REACH_MIN: f64 = 0.29;
/// Outer radius (m) of that annulus: the tool tip reaches 0.79–0.805 m (push and transit
/// height, all directions) before the arm stretches out; 1 cm kept as margin.
pub const REACH_MAX: f64 = 0.78;

/// A base pose behind the middle of the −x edge of a `width` (x extent) × `depth` (y
/// extent) table centred at the origin — the order of a task file's `size = [x, y]` —
/// facing +x, mounted on the table plane: `(−width/2 − gap, 0, 0)`,
/// yaw 0.
///
/// The gap puts the table inside the reachable annulus [`REACH_MIN`, `REACH_MAX`] with the
/// slack split evenly between the near edge and the far corners:
/// `gap = (REACH_MIN + √(REACH_MAX² − (depth/2)²) − width) / 2`, but at least 0.2 m (the
/// base housing). When the table is too large the near strip and the far corners lose
/// equally.
///
/// Measured with `examples/survey.rs` (IK on a 2 cm grid over the whole table, tool tip at
/// 1 cm and 10 cm, yaws 0, ±π/2, π; default tool, IK and monitors), share of grid poses
/// unreachable:
///
/// | table (x × y, m) | base x (m) | unreachable |
/// |---|---|---|
/// | 0.40 × 0.40, 0.42 × 0.42, 0.45 × 0.42, 0.45 × 0.45, 0.40 × 0.60 | −0.52 … −0.505 | 0 (fully reachable) |
/// | 0.50 × 0.50 | −0.514 | 0.1 % (the far corners at transit height) |
/// | 0.514 × 0.45 | −0.518 | 0.5 % (far corners, two near-edge points) |
/// | 0.59 × 0.43 | −0.520 | 7.7 % (near edge and far corners) |
/// | 0.60 × 0.60 | −0.505 | 8.8 % |
///
/// So a table is fully reachable from the middle of one edge up to about 0.45 m × 0.45 m
/// (or 0.40 m along x × 0.60 m along y); a 0.6 m table is not — the Panda's annulus with a
/// vertical pusher (0.27–0.80 m) is only 0.53 m deep.
pub fn default_base_for(width: f64, depth: f64) -> BasePose {
    let half_d = (0.5 * depth).min(REACH_MAX);
    let far = (REACH_MAX * REACH_MAX - half_d * half_d).sqrt();
    let gap = (0.5 * (REACH_MIN + far - width)).max(0.2);
    BasePose {
        x: -0.5 * width - gap,
        y: 0.0,
        z: 0.0,
        yaw: 0.0,
    }
}

/// Longest `dt` (s) one [`ArmTracker::track`] call accepts (a minute of control steps).
pub const MAX_TRACK_DT: f64 = 60.0;

/// Everything the tracker needs: where the robot stands, its tool, the controller, IK and
/// monitor settings, and the heights of the pusher.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ArmParams {
    /// The base in the table frame. Default: [`default_base_for`]`(0.5, 0.5)`.
    pub base: BasePose,
    /// The pusher. Default [`Tool::default`].
    pub tool: Tool,
    /// Eq. 8 gains.
    pub control: ControlParams,
    /// IK settings for [`ArmTracker::move_to`] and [`ArmTracker::can_reach`].
    pub ik: IkParams,
    /// Monitor thresholds.
    pub monitor: MonitorParams,
    /// Control rate (Hz). Default 1000 (the Panda's FCI rate). Values outside (0, 100 kHz]
    /// are replaced by 1000.
    pub rate_hz: f64,
    /// Tool-tip height above the table while pushing (m). Default 0.01.
    pub push_height: f64,
    /// Tool-tip height for transit moves (m). Default 0.10 (clears objects up to ≈ 9 cm).
    pub transit_height: f64,
    /// Largest tool-tip position error (m) tolerated at the end of a [`ArmTracker::track`]
    /// call before it reports [`MonitorEvent::Unreachable`]. Default 0.01.
    pub max_tracking_error: f64,
}

impl Default for ArmParams {
    fn default() -> Self {
        Self {
            base: default_base_for(0.5, 0.5),
            tool: Tool::default(),
            control: ControlParams::default(),
            ik: IkParams::default(),
            monitor: MonitorParams::default(),
            rate_hz: 1000.0,
            push_height: 0.01,
            transit_height: 0.10,
            max_tracking_error: 0.01,
        }
    }
}

/// Monitor events counted by kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct EventCounts {
    /// [`MonitorEvent::JointLimit`].
    pub joint_limit: u32,
    /// [`MonitorEvent::Singularity`].
    pub singularity: u32,
    /// [`MonitorEvent::SelfCollision`].
    pub self_collision: u32,
    /// [`MonitorEvent::Unreachable`].
    pub unreachable: u32,
}

impl EventCounts {
    /// Adds one event.
    pub fn count(&mut self, e: &MonitorEvent) {
        let c = match e {
            MonitorEvent::JointLimit { .. } => &mut self.joint_limit,
            MonitorEvent::Singularity { .. } => &mut self.singularity,
            MonitorEvent::SelfCollision { .. } => &mut self.self_collision,
            MonitorEvent::Unreachable => &mut self.unreachable,
        };
        *c = c.saturating_add(1);
    }

    /// All events.
    pub fn total(&self) -> u32 {
        self.joint_limit + self.singularity + self.self_collision + self.unreachable
    }
}

/// What the arm did, kept apart from the control logic.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ArmStats {
    /// Joint-space path length: Σ ‖Δq‖₂ over moves, control steps and returns (rad).
    pub joint_path_rad: f64,
    /// Control steps run by [`ArmTracker::track`] (including one that raised an event).
    pub control_steps: u64,
    /// Events raised by `move_to` / `track`.
    pub events: EventCounts,
    /// Wall time spent inside `move_to` and `track` (s), measured with `Instant`.
    pub control_time_s: f64,
}

/// The arm as the executor drives it.
///
/// A push: [`move_to`](Self::move_to) the start at transit height, lower with `move_to` at
/// push height, [`begin_push`](Self::begin_push), then [`track`](Self::track) each waypoint;
/// on an event the arm is back where the push began and the error says why.
///
/// ```
/// use corral_arm::{default_base_for, ArmParams, ArmTracker};
/// use corral_core::math::Pose2;
///
/// let params = ArmParams { base: default_base_for(0.5, 0.5), ..ArmParams::default() };
/// let (transit, push) = (params.transit_height, params.push_height);
/// let mut arm = ArmTracker::new(params);
/// let start = Pose2::new(-0.05, 0.0, 0.0);
/// arm.move_to(&start, transit)?;
/// arm.move_to(&start, push)?;
/// arm.begin_push();
/// // 10 cm along +x at 0.1 m/s, one call per 10 ms
/// let mut reached = start;
/// for i in 1..=100 {
///     let target = Pose2::new(-0.05 + 0.001 * i as f64, 0.0, 0.0);
///     reached = arm.track(&target, 0.01)?;
/// }
/// assert!((reached.x - 0.05).abs() < 1e-3 && reached.y.abs() < 1e-3);
/// assert_eq!(arm.stats().control_steps, 1000);
/// // far outside the reach: refused, nothing moved
/// let q = arm.q();
/// assert!(arm.move_to(&Pose2::new(1.5, 0.0, 0.0), transit).is_err());
/// assert_eq!(arm.q(), q);
/// assert_eq!(arm.stats().events.unreachable, 1);
/// # Ok::<(), corral_arm::MonitorEvent>(())
/// ```
#[derive(Debug, Clone)]
pub struct ArmTracker {
    params: ArmParams,
    model: ArmModel,
    q: Joints,
    previous: Joints,
    reference_r: Matrix3<f64>,
    reference_p: Vector3<f64>,
    stats: ArmStats,
    last_ik_error: Option<ArmError>,
    /// The model's configuration-independent trig.
    consts: KinConsts,
    /// [`collision_reach`] of the model.
    reach: [f64; N_JOINTS],
    cache: StepCache,
}

impl ArmTracker {
    /// A tracker at [`crate::PANDA_READY`].
    pub fn new(params: ArmParams) -> Self {
        let model = ArmModel::panda_with_tool(params.base, params.tool);
        let q = panda_ready();
        let k = model.kin(&q);
        let consts = KinConsts::of(&model);
        Self {
            params,
            q,
            previous: q,
            reference_r: *k.tip_r(),
            reference_p: *k.tip_p(),
            stats: ArmStats::default(),
            last_ik_error: None,
            consts,
            reach: collision_reach(&model),
            cache: StepCache::new(&model, &consts, q, params.control.damping),
            model,
        }
    }

    /// Current configuration.
    pub fn q(&self) -> Joints {
        self.q
    }

    /// Statistics so far.
    pub fn stats(&self) -> &ArmStats {
        &self.stats
    }

    /// The kinematic model.
    pub fn model(&self) -> &ArmModel {
        &self.model
    }

    /// The parameters.
    pub fn params(&self) -> &ArmParams {
        &self.params
    }

    /// Planar pose of the pusher now ([`ArmModel::pusher_pose`] of [`Self::q`]).
    pub fn pusher_pose(&self) -> Pose2 {
        self.model.pusher_pose(&self.q)
    }

    /// The IK error of the last failed [`Self::move_to`] (for messages).
    pub fn last_ik_error(&self) -> Option<&ArmError> {
        self.last_ik_error.as_ref()
    }

    /// Puts the arm at `q` (no motion counted), which also becomes the previous
    /// configuration and the reference.
    pub fn reset(&mut self, q: Joints) {
        self.q = q;
        self.previous = q;
        self.set_reference_from_q();
    }

    /// Marks the current configuration as the one to return to if a monitor fires.
    pub fn begin_push(&mut self) {
        self.previous = self.q;
    }

    /// Whether IK from the current configuration finds an admissible configuration for the
    /// pusher at `pose` and `height` (a clean refusal before a push starts).
    pub fn can_reach(&self, pose: &Pose2, height: f64) -> bool {
        if !(pose.is_finite() && height.is_finite()) {
            return false;
        }
        let target = self.model.pusher_target(pose, height);
        self.model
            .ik_with(&target, &self.q, &self.params.ik, &self.params.monitor)
            .is_ok()
    }

    /// Moves the pusher to `pose` at `height` (IK seeded from the current q; the motion
    /// itself is not simulated). On success the new configuration is also the previous
    /// configuration for a following push; on failure q is unchanged, the event is counted
    /// and [`Self::last_ik_error`] says why.
    pub fn move_to(&mut self, pose: &Pose2, height: f64) -> Result<(), MonitorEvent> {
        let t0 = Instant::now();
        let r = self.move_to_inner(pose, height);
        self.stats.control_time_s += t0.elapsed().as_secs_f64();
        r
    }

    fn move_to_inner(&mut self, pose: &Pose2, height: f64) -> Result<(), MonitorEvent> {
        if !(pose.is_finite() && height.is_finite()) {
            self.last_ik_error = Some(ArmError::NonFinite {
                what: "move_to pose",
            });
            return Err(self.refuse(MonitorEvent::Unreachable));
        }
        let target = self.model.pusher_target(pose, height);
        match self
            .model
            .ik_with(&target, &self.q, &self.params.ik, &self.params.monitor)
        {
            Ok(q) => {
                self.stats.joint_path_rad += (q - self.q).norm();
                self.q = q;
                self.previous = q;
                self.reference_r = down_rotation(pose.theta);
                self.reference_p = Vector3::new(pose.x, pose.y, height);
                self.last_ik_error = None;
                Ok(())
            }
            Err(e) => {
                self.last_ik_error = Some(e);
                Err(self.refuse(MonitorEvent::Unreachable))
            }
        }
    }

    /// Follows the pusher target `target` at push height for `dt` seconds:
    /// `ceil(dt · rate_hz)` control steps. The reference moves uniformly from the previous
    /// reference (last target or `move_to` pose) to `target` (position linearly, yaw along
    /// the shortest rotation); each step commands the twist `v_ff + K · (reference ⊖ tool)`
    /// with `v_ff = (target − previous reference)/dt`, turns it into q̇ by Eq. 8, integrates
    /// and checks the monitors on the new q before accepting it. On an event the arm returns
    /// to the configuration of [`Self::begin_push`] (or of the last `move_to`), the event is
    /// counted and returned. After the steps, a tool-tip error above
    /// [`ArmParams::max_tracking_error`] is reported as [`MonitorEvent::Unreachable`] the same
    /// way. Returns the pusher pose reached. A non-finite target, or `dt` negative, NaN or
    /// above [`MAX_TRACK_DT`], is refused as [`MonitorEvent::Unreachable`] without moving.
    ///
    /// # Cost
    ///
    /// A control step costs ≈ 0.3 µs (`cargo bench -p corral-arm`; ≈ 1.9 µs when everything
    /// was recomputed every step), with the same monitor guarantees:
    ///
    /// * each new configuration is evaluated once (frames, Jacobian, `J Jᵀ` and the
    ///   `L D Lᵀ` factors of `J Jᵀ` and `J Jᵀ + δ² I`); the singularity monitor takes
    ///   `√det(J Jᵀ)` from that factor and the next step's Eq. 8 reuses all of it, also
    ///   across calls while the arm stays where the last call left it;
    /// * joint sines and cosines are advanced by angle addition (resynchronised every call);
    /// * the null-space gradient is held for [`ControlParams::nullspace_period`] steps
    ///   (projected with the current J every step, so it never moves the tool);
    /// * the self-collision capsule test is skipped while a bound on how far any capsule can
    ///   have moved relative to another since the last full test (`Σ_i R_i |q_i − q_{c,i}|`,
    ///   `R_i` bounding the distance from joint `i`'s axis to the capsules it moves, from the
    ///   model) is below the clearance found there minus the margin: the monitor then cannot
    ///   fire, so it fires at exactly the step, with the pair and clearance, of a test every
    ///   step (on a table push ≈ 1 full test per 100 steps).
    ///
    /// Joint limits and the singularity are checked on every step's configuration.
    pub fn track(&mut self, target: &Pose2, dt: f64) -> Result<Pose2, MonitorEvent> {
        let t0 = Instant::now();
        let r = self.track_inner(target, dt);
        self.stats.control_time_s += t0.elapsed().as_secs_f64();
        r
    }

    /// The reference interpolation of one `track` call: `n` steps of `h` seconds, the
    /// per-step reference increments and the feed-forward twist. `Err` when the request is
    /// refused, `Ok(None)` for `dt = 0`.
    fn segment(&self, target: &Pose2, dt: f64) -> Result<Option<Segment>, ()> {
        if !(target.is_finite() && (0.0..=MAX_TRACK_DT).contains(&dt)) {
            return Err(());
        }
        if dt == 0.0 {
            return Ok(None);
        }
        let rate = if self.params.rate_hz > 0.0 && self.params.rate_hz <= 1e5 {
            self.params.rate_hz
        } else {
            1000.0
        };
        let n = (dt * rate).ceil().max(1.0) as u64;
        let goal_r = down_rotation(target.theta);
        let goal_p = Vector3::new(target.x, target.y, self.params.push_height);
        let dp_total = goal_p - self.reference_p;
        let w_total = rot_log(&(goal_r * self.reference_r.transpose()));
        Ok(Some(Segment {
            n,
            h: dt / n as f64,
            goal_r,
            goal_p,
            step_rot: (w_total != Vector3::zeros())
                .then(|| Rotation3::new(w_total / n as f64).into_inner()),
            dp_step: dp_total / n as f64,
            v_ff: Vector6::new(
                dp_total.x / dt,
                dp_total.y / dt,
                dp_total.z / dt,
                w_total.x / dt,
                w_total.y / dt,
                w_total.z / dt,
            ),
        }))
    }

    fn track_inner(&mut self, target: &Pose2, dt: f64) -> Result<Pose2, MonitorEvent> {
        let seg = match self.segment(target, dt) {
            Err(()) => return Err(self.refuse(MonitorEvent::Unreachable)),
            Ok(None) => return Ok(self.pusher_pose()),
            Ok(Some(seg)) => seg,
        };
        let cp = self.params.control;
        let mp = self.params.monitor;
        let period = cp.nullspace_period.max(1);
        let nullspace = cp.nullspace_gain != 0.0;
        let c = &mut self.cache;
        if c.cfg[c.cur].q != self.q {
            c.cfg[c.cur] = Config::new(&self.model, &self.consts, self.q, cp.damping);
            c.grad_age = u32::MAX;
        } else {
            // keep the angle-addition drift bounded to one call
            c.cfg[c.cur].trig = Trig::of(&self.q);
        }
        let (mut ref_r, mut ref_p) = (self.reference_r, self.reference_p);
        let mut event = None;
        for step in 1..=seg.n {
            seg.advance(step, &mut ref_r, &mut ref_p);
            let (cur, next) = pair(&mut c.cfg, c.cur);
            let e = step::pose_error(&ref_r, &ref_p, cur.kin.tip_r(), cur.kin.tip_p());
            let twist = seg.twist(&e, &cp);
            let grad = if nullspace {
                if c.grad_age >= period {
                    c.grad = cur.nullspace_gradient(&self.model, &cp);
                    c.grad_age = 0;
                }
                c.grad_age += 1;
                Some(&c.grad)
            } else {
                None
            };
            let qd = self.model.scale_to_limits(cur.eq8(&twist, grad, &cp));
            let qn = cur.q + qd * seg.h;
            self.stats.control_steps += 1;
            if let Some(ev) = self.model.check_limits(&qn, &mp) {
                event = Some(ev);
                break;
            }
            next.trig = cur.trig.advance(&cur.q, &qn);
            next.q = qn;
            next.evaluate(&self.model, &self.consts, cp.damping);
            let m = next.manipulability();
            if m.is_nan() || m < mp.manipulability_min {
                event = Some(MonitorEvent::Singularity { manipulability: m });
                break;
            }
            let hit = c
                .guard
                .check(&self.model, &self.reach, next, mp.self_collision_margin);
            if let Some((distance, links)) = hit {
                event = Some(MonitorEvent::SelfCollision { links, distance });
                break;
            }
            self.stats.joint_path_rad += (qn - cur.q).norm();
            c.cur ^= 1;
        }
        let cur = &c.cfg[c.cur];
        let q = cur.q;
        if let Some(ev) = event {
            return Err(self.abort(&q, ev));
        }
        let err = (seg.goal_p - cur.kin.tip_p()).norm();
        if err.is_nan() || err > self.params.max_tracking_error {
            return Err(self.abort(&q, MonitorEvent::Unreachable));
        }
        let reached = pusher_pose_of(&cur.kin);
        self.q = q;
        self.reference_r = seg.goal_r;
        self.reference_p = seg.goal_p;
        Ok(reached)
    }

    /// [`Self::track`] the straightforward way, for the tests: every step recomputes the
    /// kinematics, Eq. 8 with its null-space gradient ([`ArmModel::eq8`]) and all three
    /// monitors from scratch.
    #[cfg(test)]
    fn track_reference(&mut self, target: &Pose2, dt: f64) -> Result<Pose2, MonitorEvent> {
        let seg = match self.segment(target, dt) {
            Err(()) => return Err(self.refuse(MonitorEvent::Unreachable)),
            Ok(None) => return Ok(self.pusher_pose()),
            Ok(Some(seg)) => seg,
        };
        let cp = self.params.control;
        let mp = self.params.monitor;
        let (mut ref_r, mut ref_p) = (self.reference_r, self.reference_p);
        let mut q = self.q;
        let mut k = self.model.kin(&q);
        for step in 1..=seg.n {
            seg.advance(step, &mut ref_r, &mut ref_p);
            let e = pose_error(&ref_r, &ref_p, k.tip_r(), k.tip_p());
            let twist = seg.twist(&e, &cp);
            let qd = self
                .model
                .scale_to_limits(self.model.eq8(&q, &k, &twist, &cp));
            let qn = q + qd * seg.h;
            self.stats.control_steps += 1;
            if let Some(ev) = self.model.check(&qn, &mp) {
                return Err(self.abort(&q, ev));
            }
            self.stats.joint_path_rad += (qn - q).norm();
            q = qn;
            k = self.model.kin(&q);
        }
        let err = (seg.goal_p - k.tip_p()).norm();
        if err.is_nan() || err > self.params.max_tracking_error {
            return Err(self.abort(&q, MonitorEvent::Unreachable));
        }
        self.q = q;
        self.reference_r = seg.goal_r;
        self.reference_p = seg.goal_p;
        Ok(pusher_pose_of(&k))
    }

    /// Stops at `at` and returns to the previous configuration: counts the return motion
    /// and the event.
    fn abort(&mut self, at: &Joints, ev: MonitorEvent) -> MonitorEvent {
        self.stats.joint_path_rad += (at - self.previous).norm();
        self.q = self.previous;
        self.set_reference_from_q();
        self.refuse(ev)
    }

    /// Counts a refusal (q unchanged).
    fn refuse(&mut self, ev: MonitorEvent) -> MonitorEvent {
        self.stats.events.count(&ev);
        ev
    }

    /// Full self-collision tests run by the fast path so far.
    #[cfg(test)]
    pub(crate) fn full_collision_tests(&self) -> u64 {
        self.cache.guard.full_tests
    }

    fn set_reference_from_q(&mut self) {
        let k = self.model.kin(&self.q);
        self.reference_r = *k.tip_r();
        self.reference_p = *k.tip_p();
    }
}

/// One `track` call's reference motion (see [`ArmTracker::track`]).
struct Segment {
    n: u64,
    h: f64,
    goal_r: Matrix3<f64>,
    goal_p: Vector3<f64>,
    /// Per-step rotation of the reference (`None`: the yaw is held).
    step_rot: Option<Matrix3<f64>>,
    dp_step: Vector3<f64>,
    v_ff: Vector6<f64>,
}

impl Segment {
    /// Moves the reference to step `step` of `1..=n` (the goal itself at the last).
    #[inline]
    fn advance(&self, step: u64, r: &mut Matrix3<f64>, p: &mut Vector3<f64>) {
        if step == self.n {
            *r = self.goal_r;
            *p = self.goal_p;
        } else {
            if let Some(s) = &self.step_rot {
                *r = s * *r;
            }
            *p += self.dp_step;
        }
    }

    /// The commanded twist `v_ff + K · e`.
    #[inline]
    fn twist(&self, e: &Vector6<f64>, cp: &ControlParams) -> Vector6<f64> {
        let v = &self.v_ff;
        Vector6::new(
            v[0] + cp.position_gain * e[0],
            v[1] + cp.position_gain * e[1],
            v[2] + cp.position_gain * e[2],
            v[3] + cp.orientation_gain * e[3],
            v[4] + cp.orientation_gain * e[4],
            v[5] + cp.orientation_gain * e[5],
        )
    }
}

/// What [`ArmTracker::track`] carries from one control step (and call) to the next: the
/// evaluated current configuration and a buffer for the next one, the held null-space
/// gradient and the self-collision skip state.
#[derive(Debug, Clone)]
struct StepCache {
    cfg: [Config; 2],
    /// Index of the current configuration in `cfg`; valid when its `q` is the tracker's.
    cur: usize,
    grad: Joints,
    /// Control steps since `grad` was computed (`u32::MAX`: never).
    grad_age: u32,
    guard: CollisionGuard,
}

impl StepCache {
    fn new(model: &ArmModel, consts: &KinConsts, q: Joints, damping: f64) -> Self {
        let c = Config::new(model, consts, q, damping);
        Self {
            cfg: [c, c],
            cur: 0,
            grad: Joints::zeros(),
            grad_age: u32::MAX,
            guard: CollisionGuard::new(),
        }
    }
}

/// The current configuration `cfg[cur]` and the other one, to write the next into.
#[inline]
fn pair(cfg: &mut [Config; 2], cur: usize) -> (&Config, &mut Config) {
    let [a, b] = cfg;
    if cur == 0 {
        (a, b)
    } else {
        (b, a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::control::ControlParams;
    use std::f64::consts::PI;

    /// Pushes across a 0.4 m table: (start x, start y, direction, length).
    const TABLE_PUSHES: [(f64, f64, f64, f64); 6] = [
        (-0.15, -0.10, 0.0, 0.20),
        (0.10, 0.12, PI, 0.18),
        (-0.05, -0.15, 0.5 * PI, 0.15),
        (0.05, 0.15, -0.5 * PI, 0.20),
        (-0.12, 0.12, -0.25 * PI, 0.15),
        (0.12, -0.12, 0.75 * PI, 0.16),
    ];

    fn table_params(nullspace_period: u32) -> ArmParams {
        let mut p = ArmParams {
            base: default_base_for(0.56, 0.56),
            ..ArmParams::default()
        };
        p.control.nullspace_period = nullspace_period;
        p
    }

    /// Runs [`TABLE_PUSHES`] (0.05 m/s, one call per 1/60 s, the yaw held) on `fast` with
    /// `track` and on `reference` with `track_reference`; returns the largest differences
    /// of the pusher poses returned (m) and of the joints after each call (rad).
    fn compare_on_table_pushes(fast: &mut ArmTracker, reference: &mut ArmTracker) -> (f64, f64) {
        let (mut dp, mut dq) = (0.0f64, 0.0f64);
        let dt = 1.0 / 60.0;
        for &(x, y, dir, len) in &TABLE_PUSHES {
            let yaw = fast.pusher_pose().theta;
            let start = Pose2::new(x, y, yaw);
            for arm in [&mut *fast, &mut *reference] {
                arm.move_to(&start, arm.params.transit_height)
                    .expect("transit");
                arm.move_to(&start, arm.params.push_height).expect("lower");
                arm.begin_push();
            }
            let n = (len / (0.05 * dt)).round() as usize;
            for i in 1..=n {
                let d = len * i as f64 / n as f64;
                let target = Pose2::new(x + dir.cos() * d, y + dir.sin() * d, yaw);
                let a = fast.track(&target, dt).expect("fast");
                let b = reference.track_reference(&target, dt).expect("reference");
                dp = dp.max(a.position().dist(b.position()));
                dp = dp.max(corral_core::math::wrap_angle(a.theta - b.theta).abs() * 0.1);
                dq = dq.max((fast.q() - reference.q()).amax());
            }
        }
        assert_eq!(fast.stats().control_steps, reference.stats().control_steps);
        assert_eq!(fast.stats().events, reference.stats().events);
        assert_eq!(fast.stats().events.total(), 0);
        (dp, dq)
    }

    #[test]
    fn fast_track_agrees_with_the_every_step_reference_on_table_pushes() {
        // the gradient refreshed every step: the same computation up to rounding
        // (measured: 1e-15 m, 2e-15 rad)
        let mut fast = ArmTracker::new(table_params(1));
        let mut reference = fast.clone();
        let (dp, dq) = compare_on_table_pushes(&mut fast, &mut reference);
        println!("nullspace_period 1: pose {dp:.2e}, joints {dq:.2e}");
        assert!(dp < 1e-10 && dq < 1e-10, "{dp} {dq}");
        // the default period: the null-space motion lags by ≤ 10 ms, the tool does not
        // (measured: 3e-11 m, 7e-6 rad)
        let period = ControlParams::default().nullspace_period;
        let mut fast = ArmTracker::new(table_params(period));
        let mut reference = ArmTracker::new(table_params(1));
        let (dp, dq) = compare_on_table_pushes(&mut fast, &mut reference);
        println!("nullspace_period {period}: pose {dp:.2e}, joints {dq:.2e}");
        assert!(dp < 1e-8 && dq < 1e-4, "{dp} {dq}");
        let (a, b) = (
            fast.stats().joint_path_rad,
            reference.stats().joint_path_rad,
        );
        assert!((a / b - 1.0).abs() < 1e-3, "{a} {b}");
    }

    #[test]
    fn table_pushes_skip_most_capsule_tests() {
        let params = table_params(ControlParams::default().nullspace_period);
        let mut arm = ArmTracker::new(params);
        let mut reference = arm.clone();
        compare_on_table_pushes(&mut arm, &mut reference);
        let (full, steps) = (arm.full_collision_tests(), arm.stats().control_steps);
        // measured: ≈ 1 full test per 100 steps (the closest pair stays ≈ 3.4 cm apart)
        println!("{full} full capsule tests in {steps} control steps");
        assert!(full * 20 < steps, "{full} {steps}");
    }

    /// Pushes the pusher towards the base until a monitor stops it, with `track` or
    /// `track_reference`; returns the event and the control steps run.
    fn fold_towards_the_base(nullspace_period: u32, reference: bool) -> (MonitorEvent, u64) {
        // a short tool turned backwards (yaw 3): the arm folds until the hand meets the base
        let mut params = ArmParams {
            base: default_base_for(0.45, 0.42),
            tool: Tool {
                length: 0.1,
                radius: 0.01,
            },
            ..ArmParams::default()
        };
        params.control.nullspace_period = nullspace_period;
        let mut arm = ArmTracker::new(params);
        let bx = params.base.x;
        let start = Pose2::new(bx + 0.45, 0.0, 3.0);
        arm.move_to(&start, params.transit_height).expect("transit");
        arm.move_to(&start, params.push_height).expect("lower");
        arm.begin_push();
        let q0 = arm.q();
        let mut x = start.x;
        while x > bx + 0.05 {
            x -= 0.001;
            let target = Pose2::new(x, 0.0, 3.0);
            let r = if reference {
                arm.track_reference(&target, 0.01)
            } else {
                arm.track(&target, 0.01)
            };
            if let Err(e) = r {
                assert_eq!(arm.q(), q0, "back at the push start");
                return (e, arm.stats().control_steps);
            }
        }
        panic!("the fold was not stopped");
    }

    #[test]
    fn a_folding_push_stops_at_the_same_step_as_the_every_step_reference() {
        let (expected, at) = fold_towards_the_base(1, true);
        match expected {
            MonitorEvent::SelfCollision { links, distance } => {
                assert_eq!(links, (0, crate::model::FLANGE));
                assert!(distance < 0.005);
            }
            e => panic!("expected a self-collision, got {e}"),
        }
        // the same step and pair; the clearance agrees to rounding
        let (got, at_fast) = fold_towards_the_base(1, false);
        assert_eq!(at_fast, at);
        let (
            MonitorEvent::SelfCollision { links, distance },
            MonitorEvent::SelfCollision {
                links: l0,
                distance: d0,
            },
        ) = (got, expected)
        else {
            panic!("{got}")
        };
        assert_eq!(links, l0);
        assert!((distance - d0).abs() < 1e-12, "{distance} {d0}");
        // with the held gradient the arm takes a slightly different null-space path, but
        // is stopped by the same monitor at the same place
        // (measured: the same step)
        let (got, at_held) =
            fold_towards_the_base(ControlParams::default().nullspace_period, false);
        println!("fold: {expected} after {at} steps; held gradient: {got} after {at_held}");
        assert!(matches!(got, MonitorEvent::SelfCollision { links, .. } if links == l0));
        assert!(at_held.abs_diff(at) <= 10, "{at_held} {at}");
    }

    #[test]
    fn default_base_sits_behind_the_minus_x_edge() {
        for (w, d) in [(0.3, 0.3), (0.45, 0.42), (0.6, 0.6), (1.5, 1.5)] {
            let b = default_base_for(w, d);
            let gap = -0.5 * w - b.x;
            assert!(gap >= 0.2 - 1e-12, "{w} x {d}: gap {gap}");
            assert_eq!((b.y, b.z, b.yaw), (0.0, 0.0, 0.0));
        }
        // a table that fits: near edge and far corners inside the annulus
        let b = default_base_for(0.45, 0.42);
        let near = -0.225 - b.x;
        let far = ((0.225 - b.x).powi(2) + 0.21f64.powi(2)).sqrt();
        assert!(near >= REACH_MIN && far <= REACH_MAX, "{near} {far}");
        assert!(((near - REACH_MIN) - (REACH_MAX - far)).abs() < 0.02);
    }

    #[test]
    fn event_counts_add_up() {
        let mut c = EventCounts::default();
        c.count(&MonitorEvent::Unreachable);
        c.count(&MonitorEvent::Singularity {
            manipulability: 0.0,
        });
        c.count(&MonitorEvent::JointLimit {
            joint: 1,
            value: 0.0,
        });
        c.count(&MonitorEvent::SelfCollision {
            links: (0, 9),
            distance: -0.1,
        });
        c.count(&MonitorEvent::Unreachable);
        assert_eq!(
            c,
            EventCounts {
                joint_limit: 1,
                singularity: 1,
                self_collision: 1,
                unreachable: 2
            }
        );
        assert_eq!(c.total(), 5);
    }
}
