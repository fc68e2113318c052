//! DeepMimic's `humanoid3d` as Rust data: 15 joints and bodies, 34 DoF, 45 kg, 1.62 m.
//!
//! Numbers come from DeepMimic's `data/characters/humanoid3d.txt` (joints, limits, torque limits,
//! end effectors, DiffWeights, bodies), `data/controllers/humanoid3d_ctrl.txt` (PD gains) and the
//! training arguments (`--fall_contact_bodies`: every body but the two feet). The loader in
//! [`crate::character_file`] reads the original files into the same [`Skeleton`]; a test checks the
//! two agree exactly.

use glam::Vec3;

use crate::skeleton::{AxisLimit, Body, Joint, JointId, JointKind, PdGains, Shape, Skeleton};

/// Bodies whose ground contact ends an episode in DeepMimic's training arguments
/// (`--fall_contact_bodies 0 1 2 3 4 6 7 8 9 10 12 13 14`): all but the feet (5 and 11).
pub const FALL_CONTACT_BODIES: [usize; 13] = [0, 1, 2, 3, 4, 6, 7, 8, 9, 10, 12, 13, 14];

/// Joint ids by name, for code that addresses humanoid3d joints directly.
#[allow(missing_docs)]
pub mod joint {
    use crate::skeleton::JointId;
    pub const ROOT: JointId = JointId(0);
    pub const CHEST: JointId = JointId(1);
    pub const NECK: JointId = JointId(2);
    pub const RIGHT_HIP: JointId = JointId(3);
    pub const RIGHT_KNEE: JointId = JointId(4);
    pub const RIGHT_ANKLE: JointId = JointId(5);
    pub const RIGHT_SHOULDER: JointId = JointId(6);
    pub const RIGHT_ELBOW: JointId = JointId(7);
    pub const RIGHT_WRIST: JointId = JointId(8);
    pub const LEFT_HIP: JointId = JointId(9);
    pub const LEFT_KNEE: JointId = JointId(10);
    pub const LEFT_ANKLE: JointId = JointId(11);
    pub const LEFT_SHOULDER: JointId = JointId(12);
    pub const LEFT_ELBOW: JointId = JointId(13);
    pub const LEFT_WRIST: JointId = JointId(14);
}

struct J {
    name: &'static str,
    kind: JointKind,
    parent: Option<usize>,
    attach: [f32; 3],
    limits: [(f32, f32); 3],
    torque: f32,
    ee: bool,
    weight: f32,
    kp: f32,
}

const N: (f32, f32) = (1.0, 0.0); // no limit

// DeepMimic writes its joint limits as 3.14, not π; we keep its numbers exactly.
#[allow(clippy::approx_constant)]
const JOINTS: [J; 15] = [
    J {
        name: "root",
        kind: JointKind::Root,
        parent: None,
        attach: [0.0, 0.0, 0.0],
        limits: [N, N, N],
        torque: 0.0,
        ee: false,
        weight: 1.0,
        kp: 0.0,
    },
    J {
        name: "chest",
        kind: JointKind::Spherical,
        parent: Some(0),
        attach: [0.0, 0.236151, 0.0],
        limits: [(-1.2, 1.2), (-1.2, 1.2), (-1.2, 1.2)],
        torque: 200.0,
        ee: false,
        weight: 0.5,
        kp: 1000.0,
    },
    J {
        name: "neck",
        kind: JointKind::Spherical,
        parent: Some(1),
        attach: [0.0, 0.223894, 0.0],
        limits: [(-1.0, 1.0), (-1.0, 1.0), (-1.0, 1.0)],
        torque: 50.0,
        ee: false,
        weight: 0.3,
        kp: 100.0,
    },
    J {
        name: "right_hip",
        kind: JointKind::Spherical,
        parent: Some(0),
        attach: [0.0, 0.0, 0.084887],
        limits: [(-1.2, 1.2), (-1.0, 1.0), (-1.57, 2.57)],
        torque: 200.0,
        ee: false,
        weight: 0.5,
        kp: 500.0,
    },
    J {
        name: "right_knee",
        kind: JointKind::Revolute,
        parent: Some(3),
        attach: [0.0, -0.421546, 0.0],
        limits: [(-3.14, 0.0), N, N],
        torque: 150.0,
        ee: false,
        weight: 0.3,
        kp: 500.0,
    },
    J {
        name: "right_ankle",
        kind: JointKind::Spherical,
        parent: Some(4),
        attach: [0.0, -0.409870, 0.0],
        limits: [(-1.0, 1.0), (-1.0, 1.0), (-1.57, 1.57)],
        torque: 90.0,
        ee: true,
        weight: 0.2,
        kp: 400.0,
    },
    J {
        name: "right_shoulder",
        kind: JointKind::Spherical,
        parent: Some(1),
        attach: [-0.02405, 0.24350, 0.18311],
        limits: [(-3.14, 0.5), (-1.5, 1.5), (-0.7, 3.14)],
        torque: 100.0,
        ee: false,
        weight: 0.3,
        kp: 400.0,
    },
    J {
        name: "right_elbow",
        kind: JointKind::Revolute,
        parent: Some(6),
        attach: [0.0, -0.274788, 0.0],
        limits: [(0.0, 3.14), N, N],
        torque: 60.0,
        ee: false,
        weight: 0.2,
        kp: 300.0,
    },
    J {
        name: "right_wrist",
        kind: JointKind::Fixed,
        parent: Some(7),
        attach: [0.0, -0.258947, 0.0],
        limits: [N, N, N],
        torque: f32::INFINITY,
        ee: true,
        weight: 0.0,
        kp: 0.0,
    },
    J {
        name: "left_hip",
        kind: JointKind::Spherical,
        parent: Some(0),
        attach: [0.0, 0.0, -0.084887],
        limits: [(-1.2, 1.2), (-1.0, 1.0), (-1.57, 2.57)],
        torque: 200.0,
        ee: false,
        weight: 0.5,
        kp: 500.0,
    },
    J {
        name: "left_knee",
        kind: JointKind::Revolute,
        parent: Some(9),
        attach: [0.0, -0.421546, 0.0],
        limits: [(-3.14, 0.0), N, N],
        torque: 150.0,
        ee: false,
        weight: 0.3,
        kp: 500.0,
    },
    J {
        name: "left_ankle",
        kind: JointKind::Spherical,
        parent: Some(10),
        attach: [0.0, -0.409870, 0.0],
        limits: [(-1.0, 1.0), (-1.0, 1.0), (-1.57, 1.57)],
        torque: 90.0,
        ee: true,
        weight: 0.2,
        kp: 400.0,
    },
    J {
        name: "left_shoulder",
        kind: JointKind::Spherical,
        parent: Some(1),
        attach: [-0.02405, 0.24350, -0.18311],
        limits: [(-0.5, 3.14), (-1.5, 1.5), (-0.7, 3.14)],
        torque: 100.0,
        ee: false,
        weight: 0.3,
        kp: 400.0,
    },
    J {
        name: "left_elbow",
        kind: JointKind::Revolute,
        parent: Some(12),
        attach: [0.0, -0.274788, 0.0],
        limits: [(0.0, 3.14), N, N],
        torque: 60.0,
        ee: false,
        weight: 0.2,
        kp: 300.0,
    },
    J {
        name: "left_wrist",
        kind: JointKind::Fixed,
        parent: Some(13),
        attach: [0.0, -0.258947, 0.0],
        limits: [N, N, N],
        torque: f32::INFINITY,
        ee: true,
        weight: 0.0,
        kp: 0.0,
    },
];

/// `(shape, mass kg, centre offset)` per body, in joint order. Shapes take DeepMimic's diameters and
/// full extents already halved.
fn bodies() -> [(Shape, f32, [f32; 3]); 15] {
    let sphere = |d: f32| Shape::Sphere { radius_m: 0.5 * d };
    let capsule = |d: f32, l: f32| Shape::Capsule {
        radius_m: 0.5 * d,
        cylinder_length_m: l,
    };
    let foot = Shape::Box {
        half_extents_m: Vec3::new(0.5 * 0.177, 0.5 * 0.055, 0.5 * 0.09),
    };
    [
        (sphere(0.18), 6.0, [0.0, 0.07, 0.0]),
        (sphere(0.22), 14.0, [0.0, 0.12, 0.0]),
        (sphere(0.205), 2.0, [0.0, 0.175, 0.0]),
        (capsule(0.11, 0.3), 4.5, [0.0, -0.21, 0.0]),
        (capsule(0.1, 0.31), 3.0, [0.0, -0.2, 0.0]),
        (foot, 1.0, [0.045, -0.0225, 0.0]),
        (capsule(0.09, 0.18), 1.5, [0.0, -0.14, 0.0]),
        (capsule(0.08, 0.135), 1.0, [0.0, -0.12, 0.0]),
        (sphere(0.08), 0.5, [0.0, 0.0, 0.0]),
        (capsule(0.11, 0.3), 4.5, [0.0, -0.21, 0.0]),
        (capsule(0.1, 0.31), 3.0, [0.0, -0.2, 0.0]),
        (foot, 1.0, [0.045, -0.0225, 0.0]),
        (capsule(0.09, 0.18), 1.5, [0.0, -0.14, 0.0]),
        (capsule(0.08, 0.135), 1.0, [0.0, -0.12, 0.0]),
        (sphere(0.08), 0.5, [0.0, 0.0, 0.0]),
    ]
}

/// DeepMimic's humanoid3d. Kd is Kp/10 for every joint, as in `humanoid3d_ctrl.txt`.
#[must_use]
pub fn humanoid3d() -> Skeleton {
    let joints = JOINTS
        .iter()
        .map(|j| Joint {
            name: j.name.to_owned(),
            kind: j.kind,
            parent: j.parent.map(JointId),
            attach_m: Vec3::from_array(j.attach),
            limits_rad: j.limits.map(|(lo, hi)| AxisLimit::new(lo, hi)),
            torque_limit_nm: j.torque,
            is_end_effector: j.ee,
            diff_weight: j.weight,
            gains: PdGains {
                kp_nm_per_rad: j.kp,
                kd_nm_s_per_rad: j.kp / 10.0,
            },
        })
        .collect();
    let bodies = bodies()
        .into_iter()
        .enumerate()
        .map(|(i, (shape, mass_kg, attach))| Body {
            name: JOINTS[i].name.to_owned(),
            shape,
            mass_kg,
            attach_m: Vec3::from_array(attach),
            fall_contact: FALL_CONTACT_BODIES.contains(&i),
        })
        .collect();
    Skeleton { joints, bodies }
}
