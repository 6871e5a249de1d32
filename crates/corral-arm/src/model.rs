//! The Panda as data: modified (Craig) DH parameters, joint limits, the pusher tool, the base
//! pose on the table and a coarse capsule model of the links.

use nalgebra::{SMatrix, SVector, Vector3};
use serde::{Deserialize, Serialize};
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

/// A joint configuration (rad), joint 1 first.
pub type Joints = SVector<f64, 7>;

/// A 6 × 7 matrix (nalgebra's aliases stop at 6 × 6): the arm's Jacobian.
pub type Matrix6x7<T> = SMatrix<T, 6, 7>;

/// Number of joints.
pub const N_JOINTS: usize = 7;

/// Index of the flange frame in [`ArmModel::frames`] (and of the hand in [`Capsule::link`]).
pub const FLANGE: usize = 8;
/// Index of the tool-tip frame in [`ArmModel::frames`] (and of the tool in [`Capsule::link`]).
pub const TOOL: usize = 9;

/// One row of a modified (Craig) DH table: the transform from frame `i−1` to frame `i` is
/// `Rot_x(alpha) · Trans_x(a) · Rot_z(q_i) · Trans_z(d)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DhRow {
    /// Link length `a_{i−1}` along the previous x axis (m).
    pub a: f64,
    /// Link offset `d_i` along the joint's z axis (m).
    pub d: f64,
    /// Link twist `α_{i−1}` about the previous x axis (rad).
    pub alpha: f64,
}

/// Position and velocity limits per joint.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct JointLimits {
    /// Lower position limit (rad).
    pub lower: [f64; 7],
    /// Upper position limit (rad).
    pub upper: [f64; 7],
    /// Maximum joint speed (rad/s).
    pub max_velocity: [f64; 7],
}

/// Franka Emika Panda kinematics in modified DH convention, as published by Franka
/// ("Robot and interface specifications", frankaemika.github.io/docs/control_parameters.html).
/// The frames coincide with the URDF link frames of `franka_description`.
pub const PANDA_DH: [DhRow; 7] = [
    DhRow {
        a: 0.0,
        d: 0.333,
        alpha: 0.0,
    },
    DhRow {
        a: 0.0,
        d: 0.0,
        alpha: -FRAC_PI_2,
    },
    DhRow {
        a: 0.0,
        d: 0.316,
        alpha: FRAC_PI_2,
    },
    DhRow {
        a: 0.0825,
        d: 0.0,
        alpha: FRAC_PI_2,
    },
    DhRow {
        a: -0.0825,
        d: 0.384,
        alpha: -FRAC_PI_2,
    },
    DhRow {
        a: 0.0,
        d: 0.0,
        alpha: FRAC_PI_2,
    },
    DhRow {
        a: 0.088,
        d: 0.0,
        alpha: FRAC_PI_2,
    },
];

/// Distance from joint 7's frame to the flange along its z axis (m): `d_F = 0.107`.
pub const PANDA_FLANGE: f64 = 0.107;

/// Panda joint limits (Franka's published values for the Panda, FE-3).
pub const PANDA_LIMITS: JointLimits = JointLimits {
    lower: [
        -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973,
    ],
    upper: [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973],
    max_velocity: [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61],
};

/// The usual "ready" configuration `[0, −π/4, 0, −3π/4, 0, π/2, π/4]`: flange ≈ (0.307, 0,
/// 0.590) m above the base pointing down, flange x axis at yaw −π/4.
pub const PANDA_READY: [f64; 7] = [
    0.0,
    -FRAC_PI_4,
    0.0,
    -3.0 * FRAC_PI_4,
    0.0,
    FRAC_PI_2,
    FRAC_PI_4,
];

/// [`PANDA_READY`] as [`Joints`].
pub fn panda_ready() -> Joints {
    Joints::from(PANDA_READY)
}

/// A cylindrical pusher mounted at the flange along the flange z axis (pointing away from
/// the robot). The tool frame is the flange frame moved by `length` along its z axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Tool {
    /// Flange to tip (m).
    pub length: f64,
    /// Radius of the rod (m).
    pub radius: f64,
}

impl Default for Tool {
    /// 0.20 m × 0.01 m: pushing with the tip 1 cm above the table keeps the flange 21 cm up,
    /// so the hand (8.5 cm deep below the flange) stays 12.5 cm above the table.
    fn default() -> Self {
        Self {
            length: 0.20,
            radius: 0.01,
        }
    }
}

/// The robot base in the table frame (corral's world frame: x/y on the table surface, z up,
/// the surface at z = 0), metres and radians.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct BasePose {
    /// x of the base origin (m).
    pub x: f64,
    /// y of the base origin (m).
    pub y: f64,
    /// Height of the base origin (the robot's mounting plane) above the table surface (m).
    pub z: f64,
    /// Rotation of the base about the vertical (rad); 0 = the robot's x axis along table +x.
    pub yaw: f64,
}

/// A capsule (segment swept by a sphere) fixed to one frame of [`ArmModel::frames`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Capsule {
    /// Frame index: 0 base, 1..=7 links, [`FLANGE`] hand, [`TOOL`] tool.
    pub link: usize,
    /// First segment end in the frame (m).
    pub a: [f64; 3],
    /// Second segment end in the frame (m).
    pub b: [f64; 3],
    /// Radius (m).
    pub radius: f64,
}

const fn cap(link: usize, a: [f64; 3], b: [f64; 3], radius: f64) -> Capsule {
    Capsule { link, a, b, radius }
}

/// Coarse capsule model of the Panda (base, links 1–7, hand), in the modified-DH (= URDF)
/// link frames; sized after the Panda's link geometry, a few millimetres generous. With it
/// the hand meets the forearm for q6 ≲ 0.3 (the real joint-6 stop is at −0.02) and a folded
/// arm brings the hand or tool onto link 1 and the base.
/// The hand is the Franka Hand (mounted −π/4 about the flange z axis, so its long side lies
/// along the flange's (1, 1, 0) diagonal) without fingers. The tool capsule is added by
/// [`ArmModel::set_tool`] from [`Tool`].
pub const PANDA_CAPSULES: [Capsule; 14] = [
    // base: housing on the mounting plane, extended backwards (cable connector)
    cap(0, [-0.10, 0.0, 0.06], [0.0, 0.0, 0.06], 0.09),
    // link 1: column from the base to the shoulder
    cap(1, [0.0, 0.0, -0.19], [0.0, 0.0, 0.0], 0.065),
    // link 2: joint-2 housing (along z2) and the lower half of the upper arm (along −y2)
    cap(2, [0.0, 0.0, -0.06], [0.0, 0.0, 0.06], 0.06),
    cap(2, [0.0, 0.0, 0.0], [0.0, -0.16, 0.0], 0.06),
    // link 3: upper half of the upper arm (along −z3) and the joint-4 housing at x3 = 0.0825
    cap(3, [0.0, 0.0, -0.145], [0.0, 0.0, 0.0], 0.06),
    cap(3, [0.0825, 0.065, 0.0], [0.0825, 0.0, 0.0], 0.055),
    // link 4: elbow housing (along z4) and the start of the forearm (along +y4, x4 = −0.0825)
    cap(4, [0.0, 0.0, 0.06], [0.0, 0.0, -0.03], 0.055),
    cap(4, [-0.0825, 0.0, 0.0], [-0.0825, 0.12, 0.0], 0.055),
    // link 5: forearm body, the slim bar to the wrist, and the joint-6 housing
    cap(5, [0.0, 0.0, -0.26], [0.0, 0.0, -0.18], 0.06),
    cap(5, [0.0, 0.06, -0.18], [0.0, 0.085, -0.07], 0.03),
    cap(5, [0.0, 0.04, 0.0], [0.0, 0.09, 0.0], 0.055),
    // link 6: from the joint-6 axis to the joint-7 housing
    cap(6, [0.0, 0.0, 0.0], [0.088, 0.035, 0.0], 0.05),
    // link 7: down to the flange
    cap(7, [0.0, 0.0, 0.0], [0.0, 0.0, 0.08], 0.05),
    // hand (flange frame): body 0.2 m wide along the (1, 1) diagonal, 8 cm tall
    cap(
        FLANGE,
        [-0.0424, -0.0424, 0.045],
        [0.0424, 0.0424, 0.045],
        0.04,
    ),
];

/// Link pairs never checked for self-collision besides those on the same or neighbouring
/// rigid bodies: link 5's joint-6 housing and link 7 overlap in the capsule model for every
/// q6 (the same filter as Drake's Panda model).
pub const PANDA_IGNORED_LINK_PAIRS: [(usize, usize); 1] = [(5, 7)];

/// The rigid body a capsule frame belongs to: the flange and tool frames are fixed to link 7.
#[inline]
pub fn rigid_body(link: usize) -> usize {
    link.min(7)
}

/// Whether self-collision between two capsule frames is checked: bodies at least two joints
/// apart, and not in [`PANDA_IGNORED_LINK_PAIRS`].
pub fn checked_link_pair(i: usize, j: usize) -> bool {
    let (bi, bj) = (rigid_body(i), rigid_body(j));
    if bi.abs_diff(bj) < 2 {
        return false;
    }
    let (lo, hi) = (i.min(j), i.max(j));
    !PANDA_IGNORED_LINK_PAIRS.contains(&(lo, hi))
}

/// The kinematic model of the arm with its tool, placed on the table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArmModel {
    /// Modified DH rows of joints 1..7.
    pub dh: [DhRow; 7],
    /// Joint-7 frame to flange along z (m).
    pub flange: f64,
    /// Joint limits.
    pub limits: JointLimits,
    /// The pusher at the flange.
    pub tool: Tool,
    /// The base in the table frame.
    pub base: BasePose,
    /// Capsules for self-collision; the last one is the tool's (kept in sync by
    /// [`ArmModel::set_tool`]).
    pub capsules: Vec<Capsule>,
}

impl ArmModel {
    /// The Panda with the default [`Tool`] at `base`.
    pub fn panda(base: BasePose) -> Self {
        Self::panda_with_tool(base, Tool::default())
    }

    /// The Panda with `tool` at `base`.
    pub fn panda_with_tool(base: BasePose, tool: Tool) -> Self {
        let mut m = Self {
            dh: PANDA_DH,
            flange: PANDA_FLANGE,
            limits: PANDA_LIMITS,
            tool,
            base,
            capsules: PANDA_CAPSULES.to_vec(),
        };
        m.set_tool(tool);
        m
    }

    /// Replaces the tool and its capsule (frame [`TOOL`], from the flange to the tip).
    pub fn set_tool(&mut self, tool: Tool) {
        self.tool = tool;
        self.capsules.retain(|c| c.link != TOOL);
        self.capsules.push(Self::tool_capsule(&tool));
    }

    /// The capsule of a tool in the tool-tip frame: from the flange down to `radius` above
    /// the tip, so the rounded end reaches the tip.
    pub fn tool_capsule(tool: &Tool) -> Capsule {
        let r = tool.radius.max(0.0);
        Capsule {
            link: TOOL,
            a: [0.0, 0.0, -tool.length],
            b: [0.0, 0.0, -(r.min(tool.length))],
            radius: r,
        }
    }

    /// Joint lower limits as [`Joints`].
    pub fn lower(&self) -> Joints {
        Joints::from(self.limits.lower)
    }

    /// Joint upper limits as [`Joints`].
    pub fn upper(&self) -> Joints {
        Joints::from(self.limits.upper)
    }

    /// Base position in the table frame.
    pub fn base_position(&self) -> Vector3<f64> {
        Vector3::new(self.base.x, self.base.y, self.base.z)
    }
}

impl Default for ArmModel {
    /// The Panda with the default tool, base at the table origin.
    fn default() -> Self {
        Self::panda(BasePose::default())
    }
}
