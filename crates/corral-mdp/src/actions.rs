//! End-effector actions: small motions in the end-effector frame.

use corral_core::math::{Pose2, Vec2};
use corral_sim::{ExecutionWorld, PUSH_ANGULAR_SPEED};
use serde::{Deserialize, Serialize};

/// A small end-effector motion in its own frame `E` at the start of the motion: translate by
/// (`forward`, `lateral`) along (`+x`, `+y`) of `E` while turning by `rotation`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EeAction {
    /// Along the pushing direction (m).
    pub forward: f64,
    /// Sideways, `+y` of `E` (m).
    pub lateral: f64,
    /// Turn (rad, counter-clockwise).
    pub rotation: f64,
}

impl EeAction {
    /// An action from centimetres and degrees.
    pub fn cm_deg(forward_cm: f64, lateral_cm: f64, rotation_deg: f64) -> Self {
        Self {
            forward: forward_cm / 100.0,
            lateral: lateral_cm / 100.0,
            rotation: rotation_deg.to_radians(),
        }
    }

    /// Translation length (m).
    pub fn length(&self) -> f64 {
        self.forward.hypot(self.lateral)
    }

    /// The end-effector pose a fraction `s` (0 to 1) of the way through this action from
    /// `ee`, as [`execute_action`] moves it (translation and turn progress together).
    pub fn pose_along(&self, ee: &Pose2, s: f64) -> Pose2 {
        let d = Vec2::new(self.forward, self.lateral).rotated(ee.theta) * s;
        Pose2::from_parts(ee.position() + d, ee.theta + self.rotation * s)
    }
}

/// The 23 actions of the default policy: forward 1 and 2 cm (straight, with lateral shifts of
/// ±1 cm, 2 cm also ±2 cm, and with turns of ±5° and ±10°), turns of ±5° and ±10° in place,
/// lateral slides of ±1 cm, and a 1 cm retreat.
pub fn default_actions() -> Vec<EeAction> {
    let mut a = vec![
        EeAction::cm_deg(1.0, 0.0, 0.0),
        EeAction::cm_deg(2.0, 0.0, 0.0),
    ];
    for s in [1.0, -1.0] {
        a.push(EeAction::cm_deg(1.0, s, 0.0));
        a.push(EeAction::cm_deg(2.0, s, 0.0));
        a.push(EeAction::cm_deg(2.0, 2.0 * s, 0.0));
    }
    for f in [1.0, 2.0, 0.0] {
        for r in [5.0, -5.0, 10.0, -10.0] {
            a.push(EeAction::cm_deg(f, 0.0, r));
        }
    }
    a.push(EeAction::cm_deg(0.0, 1.0, 0.0));
    a.push(EeAction::cm_deg(0.0, -1.0, 0.0));
    a.push(EeAction::cm_deg(-1.0, 0.0, 0.0));
    a
}

/// Executes `a` with the lowered pusher of `world`: one velocity command at the world's push
/// speed (turning no faster than [`PUSH_ANGULAR_SPEED`]), after which the scene settles.
/// Returns the translation length (m); nothing happens while the pusher is lifted.
pub fn execute_action(world: &mut ExecutionWorld, a: &EeAction) -> f64 {
    let ee = world.pusher_pose();
    let d = Vec2::new(a.forward, a.lateral).rotated(ee.theta);
    let speed = world.params().push_speed.max(1e-6);
    let duration = (d.norm() / speed).max(a.rotation.abs() / PUSH_ANGULAR_SPEED);
    if duration.is_nan() || duration <= 0.0 {
        return 0.0;
    }
    world.command_velocity(d / duration, a.rotation / duration, duration)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_action_set() {
        let a = default_actions();
        assert_eq!(a.len(), 23);
        assert!(a.len() < 255);
        // no duplicates
        for i in 0..a.len() {
            for j in 0..i {
                assert_ne!(a[i], a[j]);
            }
        }
    }
}
