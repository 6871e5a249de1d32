//! [`ArmTracker`]: the arm state the executor drives every control tick — moves between
//! pusher poses by IK, follows pushes with the Eq. 8 controller, and stops and returns to the
//! configuration the push started from when a monitor fires.

use crate::control::ControlParams;
use crate::ik::{ArmError, IkParams};
use crate::kinematics::{down_rotation, pose_error, pusher_pose_of, rot_log};
use crate::model::{panda_ready, ArmModel, BasePose, Joints, Tool};
use crate::monitor::{MonitorEvent, MonitorParams};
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
}

impl ArmTracker {
    /// A tracker at [`crate::PANDA_READY`].
    pub fn new(params: ArmParams) -> Self {
        let model = ArmModel::panda_with_tool(params.base, params.tool);
        let q = panda_ready();
        let k = model.kin(&q);
        Self {
            params,
            q,
            previous: q,
            reference_r: *k.tip_r(),
            reference_p: *k.tip_p(),
            model,
            stats: ArmStats::default(),
            last_ik_error: None,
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
    pub fn track(&mut self, target: &Pose2, dt: f64) -> Result<Pose2, MonitorEvent> {
        let t0 = Instant::now();
        let r = self.track_inner(target, dt);
        self.stats.control_time_s += t0.elapsed().as_secs_f64();
        r
    }

    fn track_inner(&mut self, target: &Pose2, dt: f64) -> Result<Pose2, MonitorEvent> {
        if !(target.is_finite() && (0.0..=MAX_TRACK_DT).contains(&dt)) {
            return Err(self.refuse(MonitorEvent::Unreachable));
        }
        if dt == 0.0 {
            return Ok(self.pusher_pose());
        }
        let rate = if self.params.rate_hz > 0.0 && self.params.rate_hz <= 1e5 {
            self.params.rate_hz
        } else {
            1000.0
        };
        let n = (dt * rate).ceil().max(1.0) as u64;
        let h = dt / n as f64;
        let goal_r = down_rotation(target.theta);
        let goal_p = Vector3::new(target.x, target.y, self.params.push_height);
        let dp_total = goal_p - self.reference_p;
        let w_total = rot_log(&(goal_r * self.reference_r.transpose()));
        let step_rot = Rotation3::new(w_total / n as f64).into_inner();
        let dp_step = dp_total / n as f64;
        let v_ff = Vector6::new(
            dp_total.x / dt,
            dp_total.y / dt,
            dp_total.z / dt,
            w_total.x / dt,
            w_total.y / dt,
            w_total.z / dt,
        );
        let cp = self.params.control;
        let mp = self.params.monitor;
        let (mut ref_r, mut ref_p) = (self.reference_r, self.reference_p);
        let mut q = self.q;
        let mut k = self.model.kin(&q);
        for step in 1..=n {
            if step == n {
                ref_r = goal_r;
                ref_p = goal_p;
            } else {
                ref_r = step_rot * ref_r;
                ref_p += dp_step;
            }
            let e = pose_error(&ref_r, &ref_p, k.tip_r(), k.tip_p());
            let twist = Vector6::new(
                v_ff[0] + cp.position_gain * e[0],
                v_ff[1] + cp.position_gain * e[1],
                v_ff[2] + cp.position_gain * e[2],
                v_ff[3] + cp.orientation_gain * e[3],
                v_ff[4] + cp.orientation_gain * e[4],
                v_ff[5] + cp.orientation_gain * e[5],
            );
            let qd = self
                .model
                .scale_to_limits(self.model.eq8(&q, &k, &twist, &cp));
            let qn = q + qd * h;
            self.stats.control_steps += 1;
            if let Some(ev) = self.model.check_limits(&qn, &mp) {
                return Err(self.abort(&q, ev));
            }
            let kn = self.model.kin(&qn);
            if let Some(ev) = self.model.check_kin(&kn, &mp) {
                return Err(self.abort(&q, ev));
            }
            self.stats.joint_path_rad += (qn - q).norm();
            q = qn;
            k = kn;
        }
        let err = (goal_p - k.tip_p()).norm();
        if err.is_nan() || err > self.params.max_tracking_error {
            return Err(self.abort(&q, MonitorEvent::Unreachable));
        }
        self.q = q;
        self.reference_r = goal_r;
        self.reference_p = goal_p;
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

    fn set_reference_from_q(&mut self) {
        let k = self.model.kin(&self.q);
        self.reference_r = *k.tip_r();
        self.reference_p = *k.tip_p();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
