//! Forward kinematics: joint and body placement, velocities, centre of mass and heading.
//!
//! [`WorldPose::update`] writes into buffers allocated once for the skeleton, so it can run every
//! control step. Joint `j`'s world rotation is `R_parent · q_local`, its origin
//! `p_parent + R_parent · attach`; body centres are `p_j + R_j · body.attach`. Velocities follow
//! the tree: `ω_j = ω_parent + R_j · ω_local`, `v_j = v_parent + ω_parent × (p_j − p_parent)`, and a
//! body centre moves at `v_j + ω_j × (c − p_j)`.

use std::sync::Arc;

use glam::{Mat3A, Quat, Vec3, Vec3A};

use crate::math::world_to_heading_of;
use crate::pose::{Pose, PoseVelocity};
use crate::skeleton::Skeleton;

/// The numbers FK reads per joint, packed once per skeleton so the hot loop touches nothing else.
#[derive(Clone, Debug, PartialEq)]
struct FkJoint {
    /// Parent index; the root points at itself and is handled first.
    parent: usize,
    attach_m: Vec3A,
    body_attach_m: Vec3A,
    mass_kg: f32,
}

/// A character placed in the world: everything the reward and the state encoding read.
///
/// Built for one skeleton ([`WorldPose::new`]); its buffers and the packed joint table are reused by
/// every update.
#[derive(Clone, Debug, PartialEq)]
pub struct WorldPose {
    /// Joint origins (m), world frame.
    pub joint_pos_world_m: Vec<Vec3A>,
    /// Joint (= body) frames, world.
    pub joint_rot_world: Vec<Quat>,
    /// Joint angular velocities = body angular velocities (rad/s), world.
    pub joint_angvel_world_rad_per_s: Vec<Vec3A>,
    /// Velocities of the joint origins (m/s), world.
    pub joint_linvel_world_m_per_s: Vec<Vec3A>,
    /// Body centres of mass (m), world.
    pub body_pos_world_m: Vec<Vec3A>,
    /// Body centre velocities (m/s), world.
    pub body_linvel_world_m_per_s: Vec<Vec3A>,
    /// Whole-character centre of mass (m), world.
    pub com_world_m: Vec3A,
    /// Centre-of-mass velocity (m/s), world.
    pub com_linvel_world_m_per_s: Vec3A,
    /// World → heading-frame rotation (about +y by minus the root heading; see
    /// [`WorldPose::heading_rad`]).
    pub world_to_heading: Quat,
    /// Height of the ground under this character (m). Heights in the reward are measured from it.
    pub ground_height_m: f32,
    rot_mat_world: Vec<Mat3A>,
    world_to_heading_mat: Mat3A,
    tree: Arc<[FkJoint]>,
    inv_total_mass: f32,
}

impl WorldPose {
    /// Buffers for `skeleton`, all zero.
    #[must_use]
    pub fn new(skeleton: &Skeleton) -> Self {
        let n = skeleton.num_joints();
        let tree: Arc<[FkJoint]> = skeleton
            .joints
            .iter()
            .zip(&skeleton.bodies)
            .enumerate()
            .map(|(i, (j, b))| FkJoint {
                parent: j.parent.map_or(i, |p| p.0),
                attach_m: j.attach_m.into(),
                body_attach_m: b.attach_m.into(),
                mass_kg: b.mass_kg,
            })
            .collect();
        WorldPose {
            joint_pos_world_m: vec![Vec3A::ZERO; n],
            joint_rot_world: vec![Quat::IDENTITY; n],
            joint_angvel_world_rad_per_s: vec![Vec3A::ZERO; n],
            joint_linvel_world_m_per_s: vec![Vec3A::ZERO; n],
            body_pos_world_m: vec![Vec3A::ZERO; n],
            body_linvel_world_m_per_s: vec![Vec3A::ZERO; n],
            com_world_m: Vec3A::ZERO,
            com_linvel_world_m_per_s: Vec3A::ZERO,
            rot_mat_world: vec![Mat3A::IDENTITY; n],
            world_to_heading_mat: Mat3A::IDENTITY,
            world_to_heading: Quat::IDENTITY,
            ground_height_m: 0.0,
            tree,
            inv_total_mass: 1.0 / skeleton.total_mass_kg(),
        }
    }

    /// Number of joints this pose was built for.
    #[must_use]
    pub fn num_joints(&self) -> usize {
        self.tree.len()
    }

    /// Positions only (velocities untouched): joints, bodies, COM, heading.
    ///
    /// # Panics
    /// If `pose` belongs to a skeleton with a different joint count.
    pub fn update_positions(&mut self, pose: &Pose) {
        self.update_inner::<false>(pose, None);
    }

    /// Positions and velocities.
    ///
    /// # Panics
    /// If `pose` or `velocity` belongs to a skeleton with a different joint count.
    pub fn update(&mut self, pose: &Pose, velocity: &PoseVelocity) {
        self.update_inner::<true>(pose, Some(velocity));
    }

    /// One pass down the tree. World rotations are kept as quaternions (the state reads them) and as
    /// matrices (each rotates three vectors: a child's attach, the body centre, the local angular
    /// velocity; a matrix-vector product is a third of a quaternion rotation's work).
    fn update_inner<const VEL: bool>(&mut self, pose: &Pose, velocity: Option<&PoseVelocity>) {
        let n = self.tree.len();
        assert_eq!(
            pose.joint_rot_local.len(),
            n,
            "pose and world pose are for different skeletons"
        );
        let zero = [];
        let local_w: &[Vec3] = match velocity {
            Some(v) => {
                assert_eq!(
                    v.joint_angvel_local_rad_per_s.len(),
                    n,
                    "velocity and world pose are for different skeletons"
                );
                &v.joint_angvel_local_rad_per_s[..n]
            }
            None => &zero,
        };
        let tree = &self.tree[..n];
        let local = &pose.joint_rot_local[..n];
        let pos = &mut self.joint_pos_world_m[..n];
        let rot = &mut self.joint_rot_world[..n];
        let mat = &mut self.rot_mat_world[..n];
        let body = &mut self.body_pos_world_m[..n];
        let lin = &mut self.joint_linvel_world_m_per_s[..n];
        let ang = &mut self.joint_angvel_world_rad_per_s[..n];
        let body_lin = &mut self.body_linvel_world_m_per_s[..n];

        pos[0] = pose.root_pos_world_m.into();
        rot[0] = pose.root_rot_world;
        mat[0] = Mat3A::from_quat(rot[0]);
        body[0] = pos[0] + mat[0] * tree[0].body_attach_m;
        let mut mass_pos = tree[0].mass_kg * body[0];
        let mut mass_vel = Vec3A::ZERO;
        if let (true, Some(v)) = (VEL, velocity) {
            lin[0] = v.root_linvel_world_m_per_s.into();
            ang[0] = v.root_angvel_world_rad_per_s.into();
            body_lin[0] = lin[0] + ang[0].cross(body[0] - pos[0]);
            mass_vel = tree[0].mass_kg * body_lin[0];
        }
        for j in 1..n {
            let t = &tree[j];
            let p_idx = t.parent;
            let q = rot[p_idx] * local[j];
            let m = Mat3A::from_quat(q);
            let p = pos[p_idx] + mat[p_idx] * t.attach_m;
            let arm = m * t.body_attach_m;
            let c = p + arm;
            rot[j] = q;
            mat[j] = m;
            pos[j] = p;
            body[j] = c;
            mass_pos += t.mass_kg * c;
            if VEL {
                let wp = ang[p_idx];
                let v = lin[p_idx] + wp.cross(p - pos[p_idx]);
                let w = wp + m * Vec3A::from(local_w[j]);
                let vb = v + w.cross(arm);
                lin[j] = v;
                ang[j] = w;
                body_lin[j] = vb;
                mass_vel += t.mass_kg * vb;
            }
        }
        self.com_world_m = mass_pos * self.inv_total_mass;
        if VEL {
            self.com_linvel_world_m_per_s = mass_vel * self.inv_total_mass;
        }
        self.world_to_heading = world_to_heading_of(pose.root_rot_world);
        self.world_to_heading_mat = Mat3A::from_quat(self.world_to_heading);
    }

    /// Rotates a world direction into the heading frame (about +y by minus the heading).
    #[inline]
    #[must_use]
    pub fn rotate_to_heading(&self, v_world: Vec3A) -> Vec3A {
        self.world_to_heading_mat * v_world
    }

    /// Root heading: yaw of the pelvis x axis about +y (rad), as [`crate::math::heading_rad`].
    #[must_use]
    pub fn heading_rad(&self) -> f32 {
        // world_to_heading is a rotation by -heading about y: (0, -sin(h/2), 0, cos(h/2)).
        -2.0 * self.world_to_heading.y.atan2(self.world_to_heading.w)
    }

    /// A world point in this character's heading frame, relative to its root joint: horizontal
    /// offset rotated by `-heading`, vertical offset from the root kept.
    #[inline]
    #[must_use]
    pub fn to_heading_frame(&self, p_world: Vec3A) -> Vec3A {
        self.world_to_heading_mat * (p_world - self.joint_pos_world_m[0])
    }

    /// Mean distance between this pose's joint origins and `other`'s (m, world frame): the joint
    /// position error reported by evaluation and the viewer.
    #[must_use]
    pub fn mean_joint_distance_m(&self, other: &WorldPose) -> f32 {
        let n = self.joint_pos_world_m.len().min(other.joint_pos_world_m.len());
        let sum: f32 = (0..n)
            .map(|j| (self.joint_pos_world_m[j] - other.joint_pos_world_m[j]).length())
            .sum();
        sum / n.max(1) as f32
    }

    /// Lowest point of any body shape (m, world y): where the character meets or enters the ground.
    #[must_use]
    pub fn lowest_point_m(&self, skeleton: &Skeleton) -> f32 {
        skeleton
            .bodies
            .iter()
            .enumerate()
            .map(|(j, b)| self.body_pos_world_m[j].y - b.shape.support_below(self.joint_rot_world[j]))
            .fold(f32::INFINITY, f32::min)
    }
}

/// A character's full kinematic state: generalised coordinates plus their world placement.
///
/// This is what the reward compares; simulation and reference both produce one.
#[derive(Clone, Debug, PartialEq)]
pub struct CharacterState {
    /// Generalised positions.
    pub pose: Pose,
    /// Generalised velocities.
    pub velocity: PoseVelocity,
    /// FK of the two; refresh with [`CharacterState::update_world`] after changing them.
    pub world: WorldPose,
}

impl CharacterState {
    /// Rest pose, zero velocity.
    #[must_use]
    pub fn new(skeleton: &Skeleton) -> Self {
        let mut s = CharacterState {
            pose: Pose::identity(skeleton.num_joints()),
            velocity: PoseVelocity::zero(skeleton.num_joints()),
            world: WorldPose::new(skeleton),
        };
        s.update_world();
        s
    }

    /// Recomputes [`CharacterState::world`] from pose and velocity.
    pub fn update_world(&mut self) {
        self.world.update(&self.pose, &self.velocity);
    }

    /// Samples `clip` at `t_s` and updates the world placement.
    pub fn set_from_clip(&mut self, clip: &crate::Clip, t_s: f64, skeleton: &Skeleton) {
        clip.sample(t_s, skeleton, &mut self.pose, &mut self.velocity);
        self.update_world();
    }
}
