//! [`Humanoid`]: a [`Skeleton`] built in a Rapier world, with the handles to drive and read it.
//!
//! - One dynamic rigid body per joint. Its origin is the **joint** and its frame the joint frame; the
//!   collider sits at the body's centre offset, so Rapier's centre of mass is DeepMimic's body centre.
//! - Mass from the skeleton, inertia from the exact shape (`ColliderBuilder::mass` keeps Rapier's
//!   analytic sphere / capsule / box inertia). This is the convention of DeepMimic's stable-PD model
//!   after its 2019 fix; its Bullet simulation used bounding-box inertia for capsules (thigh Ixx
//!   0.0676 vs exact 0.0563 kg·m²). We take the exact one: it is what the shape is.
//! - Impulse joints: spherical (3 angular motors), revolute about local z (1 motor, limits enforced
//!   as in DeepMimic). A **fixed** joint (the wrists) is not a joint at all here: its body's collider
//!   is attached to the parent's rigid body, which is the same physics with no joint to stretch and
//!   two fewer bodies to solve. Parent-child contacts are disabled on every joint; every other pair
//!   of bodies collides (DeepMimic's self-collision rule). Ground: a half-space at y = 0.
//! - No damping, no restitution, friction `μ` on every collider combined by multiplication.

use glam::{Quat, Vec3};
use kinematics::{JointKind, Pose, PoseVelocity, Shape, Skeleton, WorldPose};
use rapier3d::prelude::{
    CoefficientCombineRule, ColliderBuilder, ColliderHandle, GenericJoint, Group, ImpulseJointHandle,
    InteractionGroups, InteractionTestMode, JointAxis, MotorModel, PhysicsWorld, RevoluteJointBuilder,
    RigidBodyBuilder, RigidBodyHandle, SharedShape, SphericalJointBuilder,
};

use crate::config::SimConfig;

const CHARACTER_GROUP: Group = Group::GROUP_1;
const GROUND_GROUP: Group = Group::GROUP_2;

/// The simulated character: handles into its world.
#[derive(Clone, Debug)]
pub struct Humanoid {
    /// Rigid body of each joint (index = joint id); a fixed joint shares its parent's.
    pub bodies: Vec<RigidBodyHandle>,
    /// Collider of each body.
    pub colliders: Vec<ColliderHandle>,
    /// Joint to the parent (`None` for the root).
    pub joints: Vec<Option<ImpulseJointHandle>>,
    /// The ground collider.
    pub ground: ColliderHandle,
    kinds: Vec<JointKind>,
    parents: Vec<usize>,
    /// For each joint with its own rigid body: (parent's rigid body, anchor in that body's frame).
    anchors: Vec<Option<(RigidBodyHandle, Vec3)>>,
}

/// Rapier shape of a skeleton body.
fn shared_shape(shape: &Shape) -> SharedShape {
    match *shape {
        Shape::Sphere { radius_m } => SharedShape::ball(radius_m),
        Shape::Capsule {
            radius_m,
            cylinder_length_m,
        } => SharedShape::capsule_y(0.5 * cylinder_length_m, radius_m),
        Shape::Box { half_extents_m } => SharedShape::cuboid(half_extents_m.x, half_extents_m.y, half_extents_m.z),
    }
}

impl Humanoid {
    /// Builds `skeleton` in rest pose (root at the origin) and a ground plane into `world`.
    #[must_use]
    pub fn build(world: &mut PhysicsWorld, skeleton: &Skeleton, config: &SimConfig) -> Self {
        let ground = world.insert_collider(
            ColliderBuilder::new(SharedShape::halfspace(Vec3::Y))
                .friction(config.friction)
                .friction_combine_rule(CoefficientCombineRule::Multiply)
                .restitution(0.0)
                .collision_groups(InteractionGroups::new(
                    GROUND_GROUP,
                    CHARACTER_GROUP,
                    InteractionTestMode::And,
                )),
            None,
        );
        let mut rest = WorldPose::new(skeleton);
        rest.update_positions(&Pose::identity(skeleton.num_joints()));
        let n = skeleton.num_joints();
        let mut bodies = Vec::with_capacity(n);
        let mut colliders = Vec::with_capacity(n);
        let mut joints = Vec::with_capacity(n);
        // Offset of each joint from the origin of the rigid body that carries it (non-zero only for
        // fixed joints, which ride on an ancestor's body; frames are parallel).
        let mut offset_in_owner: Vec<Vec3> = Vec::with_capacity(n);
        let mut anchors = Vec::with_capacity(n);
        for (j, (joint, body)) in skeleton.joints.iter().zip(&skeleton.bodies).enumerate() {
            let collider_for = |translation: Vec3| {
                ColliderBuilder::new(shared_shape(&body.shape))
                    .translation(translation)
                    .mass(body.mass_kg)
                    .friction(config.friction)
                    .friction_combine_rule(CoefficientCombineRule::Multiply)
                    .restitution(0.0)
                    .collision_groups(InteractionGroups::new(
                        CHARACTER_GROUP,
                        CHARACTER_GROUP | GROUND_GROUP,
                        InteractionTestMode::And,
                    ))
                    .user_data(j as u128)
            };
            if let (JointKind::Fixed, Some(p)) = (joint.kind, joint.parent) {
                let owner: RigidBodyHandle = bodies[p.0];
                let offset = offset_in_owner[p.0] + joint.attach_m;
                colliders.push(world.insert_collider(collider_for(offset + body.attach_m), Some(owner)));
                bodies.push(owner);
                joints.push(None);
                anchors.push(None);
                offset_in_owner.push(offset);
                continue;
            }
            offset_in_owner.push(Vec3::ZERO);
            // The joint's anchor in its parent's rigid body (a parent riding on an ancestor's body as a
            // fixed joint adds its offset there).
            let anchor_in_parent = joint
                .parent
                .map_or(Vec3::ZERO, |p| offset_in_owner[p.0] + joint.attach_m);
            anchors.push(joint.parent.map(|p| (bodies[p.0], anchor_in_parent)));
            let rb = RigidBodyBuilder::dynamic()
                .translation(rest.joint_pos_world_m[j].into())
                .can_sleep(false)
                .linear_damping(0.0)
                .angular_damping(0.0);
            let handle = world.insert_body(rb);
            colliders.push(world.insert_collider(collider_for(body.attach_m), Some(handle)));
            bodies.push(handle);
            let joint_handle = joint.parent.map(|p| {
                let data: GenericJoint = match joint.kind {
                    JointKind::Spherical => {
                        let mut b = SphericalJointBuilder::new()
                            .local_anchor1(anchor_in_parent)
                            .local_anchor2(Vec3::ZERO)
                            .contacts_enabled(false);
                        for axis in [JointAxis::AngX, JointAxis::AngY, JointAxis::AngZ] {
                            b = b
                                .motor_model(axis, MotorModel::ForceBased)
                                .motor_position(axis, 0.0, joint.gains.kp_nm_per_rad, joint.gains.kd_nm_s_per_rad)
                                .motor_max_force(axis, joint.torque_limit_nm);
                        }
                        b.build().into()
                    }
                    JointKind::Revolute => {
                        let lim = joint.limits_rad[0];
                        let mut b = RevoluteJointBuilder::new(Vec3::Z)
                            .local_anchor1(anchor_in_parent)
                            .local_anchor2(Vec3::ZERO)
                            .contacts_enabled(false)
                            .motor_model(MotorModel::ForceBased)
                            .motor_position(0.0, joint.gains.kp_nm_per_rad, joint.gains.kd_nm_s_per_rad)
                            .motor_max_force(joint.torque_limit_nm);
                        if lim.is_limited() {
                            b = b.limits([lim.low_rad, lim.high_rad]);
                        }
                        b.build().into()
                    }
                    JointKind::Fixed | JointKind::Root => {
                        unreachable!("fixed joints ride on their parent's body; only joint 0 is the root")
                    }
                };
                world.insert_impulse_joint(bodies[p.0], handle, data)
            });
            joints.push(joint_handle);
        }
        world.gravity = Vec3::new(0.0, -config.gravity_m_per_s2, 0.0);
        world.integration_parameters.dt = (1.0 / config.sim_hz) as f32;
        world.integration_parameters.num_solver_iterations = config.substeps.max(1);
        world.integration_parameters.num_internal_pgs_iterations = config.pgs_iterations.max(1);
        world.integration_parameters.num_internal_stabilization_iterations = config.stabilization_iterations.max(1);
        world.integration_parameters.warmstart_joints = config.warmstart_joints;
        Humanoid {
            bodies,
            colliders,
            joints,
            ground,
            kinds: skeleton.joints.iter().map(|j| j.kind).collect(),
            parents: skeleton
                .joints
                .iter()
                .enumerate()
                .map(|(i, j)| j.parent.map_or(i, |p| p.0))
                .collect(),
            anchors,
        }
    }

    /// Joint projection: wherever a child body's origin is more than `tolerance_m` from its parent's
    /// anchor, moves it along the gap until it is `tolerance_m` away (root first, so chains stay
    /// exact). Rotations and all velocities are kept: only the position error the impulse joints left
    /// is removed, and a stretch within the tolerance (a body at rest under gravity) is left to the
    /// solver so resting contacts are not disturbed. Projecting velocities as well, so that the anchor
    /// moves with the parent, discards part of every contact impulse on the feet and was measured to
    /// make a trained walk fall within 2.4 s (`docs/sim.md`). See `SimConfig::joint_projection`.
    ///
    /// Returns the largest gap found before projecting (m): the stretch the solver left.
    pub fn project_joints(&self, world: &mut PhysicsWorld, tolerance_m: f32) -> f32 {
        let mut worst = 0.0_f32;
        for (j, anchor) in self.anchors.iter().enumerate() {
            let Some((parent, anchor_m)) = *anchor else { continue };
            let bp = &world.bodies[parent];
            let target = bp.translation() + *bp.rotation() * anchor_m;
            let child = &mut world.bodies[self.bodies[j]];
            let gap = child.translation() - target;
            let d = gap.length();
            if !d.is_finite() {
                return worst; // a blown-up state is reported by the divergence check, not hidden here
            }
            worst = worst.max(d);
            if d > tolerance_m {
                child.set_translation(target + gap * (tolerance_m / d), false);
            }
        }
        worst
    }

    /// Places every body at `world_pose` (positions, rotations, COM and angular velocities). Used by
    /// reset; `world_pose` must be the FK of a pose *with* velocities.
    pub fn set_state(&self, world: &mut PhysicsWorld, world_pose: &WorldPose) {
        for (j, &h) in self.bodies.iter().enumerate() {
            if self.kinds[j] == JointKind::Fixed {
                continue; // carried by its parent's body
            }
            let rb = &mut world.bodies[h];
            rb.set_translation(world_pose.joint_pos_world_m[j].into(), true);
            rb.set_rotation(world_pose.joint_rot_world[j], true);
            rb.set_linvel(world_pose.body_linvel_world_m_per_s[j].into(), true);
            rb.set_angvel(world_pose.joint_angvel_world_rad_per_s[j].into(), true);
        }
        // Joint impulses from the previous episode would kick the new one.
        for h in self.joints.iter().flatten() {
            if let Some(joint) = world.impulse_joints.get_mut(*h, false) {
                joint.impulses = Default::default();
            }
        }
    }

    /// Reads the simulated character into generalised coordinates. Revolute joints are projected onto
    /// their hinge axis (the impulse joint lets them stray by the solver's tolerance).
    pub fn read(&self, world: &PhysicsWorld, pose: &mut Pose, velocity: &mut PoseVelocity) {
        let root = &world.bodies[self.bodies[0]];
        pose.root_pos_world_m = root.translation();
        pose.root_rot_world = *root.rotation();
        velocity.root_linvel_world_m_per_s = root.velocity_at_point(root.translation());
        velocity.root_angvel_world_rad_per_s = root.angvel();
        for j in 1..self.bodies.len() {
            let child = &world.bodies[self.bodies[j]];
            let parent = &world.bodies[self.bodies[self.parents[j]]];
            let qp = *parent.rotation();
            let qc = *child.rotation();
            let q_local = (qp.conjugate() * qc).normalize();
            let w_local = qc.conjugate() * (child.angvel() - parent.angvel());
            match self.kinds[j] {
                JointKind::Spherical => {
                    pose.joint_rot_local[j] = q_local;
                    velocity.joint_angvel_local_rad_per_s[j] = w_local;
                }
                JointKind::Revolute => {
                    let q = kinematics::math::canonical(q_local);
                    pose.joint_rot_local[j] = Quat::from_rotation_z(2.0 * q.z.atan2(q.w));
                    velocity.joint_angvel_local_rad_per_s[j] = Vec3::new(0.0, 0.0, w_local.z);
                }
                JointKind::Fixed | JointKind::Root => {
                    pose.joint_rot_local[j] = Quat::IDENTITY;
                    velocity.joint_angvel_local_rad_per_s[j] = Vec3::ZERO;
                }
            }
        }
    }

    /// Largest body speed (linear m/s or angular rad/s), `INFINITY` if any state is not finite.
    #[must_use]
    pub fn max_body_speed(&self, world: &PhysicsWorld) -> f32 {
        let mut worst = 0.0_f32;
        for &h in &self.bodies {
            let rb = &world.bodies[h];
            let (t, r, v, w) = (rb.translation(), *rb.rotation(), rb.linvel(), rb.angvel());
            if !(t.is_finite() && r.is_finite() && v.is_finite() && w.is_finite()) {
                return f32::INFINITY;
            }
            worst = worst.max(v.length()).max(w.length());
        }
        worst
    }

    /// Joint ids of the bodies touching the ground within `distance_m`, written into `out`
    /// (cleared first).
    pub fn ground_contacts(&self, world: &PhysicsWorld, distance_m: f32, out: &mut Vec<usize>) {
        out.clear();
        for pair in world.contact_pairs_with(self.ground) {
            let other = if pair.collider1 == self.ground {
                pair.collider2
            } else {
                pair.collider1
            };
            let touching = pair
                .manifolds()
                .iter()
                .any(|m| m.points.iter().any(|p| p.dist <= distance_m));
            if touching && let Some(c) = world.colliders.get(other) {
                out.push(c.user_data as usize);
            }
        }
    }

    /// Largest distance (m) between a joint's anchor on its parent body and the child body's origin:
    /// how far the impulse joints have stretched. Fixed joints share their parent's body and count 0.
    #[must_use]
    pub fn max_joint_separation_m(&self, world: &PhysicsWorld) -> f32 {
        let mut worst = 0.0_f32;
        for (j, anchor) in self.anchors.iter().enumerate() {
            let Some((parent, anchor_m)) = *anchor else { continue };
            let (bp, bc) = (&world.bodies[parent], &world.bodies[self.bodies[j]]);
            worst = worst.max((bp.translation() + *bp.rotation() * anchor_m - bc.translation()).length());
        }
        worst
    }

    /// Joint kinds, by joint id.
    #[must_use]
    pub fn kinds(&self) -> &[JointKind] {
        &self.kinds
    }
}
