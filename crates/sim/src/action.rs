//! DeepMimic's 36-D action: normalised policy outputs → PD targets (reference doc §4.3).
//!
//! Per spherical joint 4 numbers `(θ, aₓ, a_y, a_z)`: the target is a rotation by θ about the
//! normalised axis (a zero axis means ẑ). Per revolute joint 1 number, the hinge angle. The policy
//! works in normalised units `a_norm = (a + offset)·scale`:
//! - revolute: `offset = −(lo+hi)/2`, `scale = 0.5/(hi−lo)` (so 0 means mid-range: knees −1.57,
//!   elbows +1.57);
//! - spherical θ: `lo = min(LimLow0..2, 1)`, `hi = max(LimHigh0..2, 0)`, `offset = 0`,
//!   `scale = 0.5/(hi−lo)`;
//! - axis components: `scale = 1`, offset 0 for x and y and **−0.2 for z** (0 means axis (0, 0, 0.2)).
//!
//! Bounds (normalised): `±1` around the offset point, i.e. raw `mid ± 2·(hi − lo)`. DeepMimic applies
//! actions unclamped and relies on a bound loss; mimic clamps to these bounds (a wild action cannot
//! command 100 rad) and rejects non-finite values with [`ActionError`].

use glam::{Quat, Vec3};
use kinematics::{JointKind, Skeleton};

/// An action that cannot be applied.
#[derive(Debug, thiserror::Error, PartialEq)]
#[non_exhaustive]
pub enum ActionError {
    /// Wrong length.
    #[error("action has {found} values, expected {expected}")]
    Length {
        /// Given.
        found: usize,
        /// Expected.
        expected: usize,
    },
    /// NaN or infinite entry.
    #[error("action[{index}] ({meaning}) is {value}, expected a finite number")]
    NonFinite {
        /// Index.
        index: usize,
        /// Which joint parameter.
        meaning: String,
        /// The value.
        value: f32,
    },
}

/// One action dimension: `raw = a_norm / scale − offset`, with normalised bounds.
#[derive(Clone, Debug, PartialEq)]
pub struct ActionDim {
    /// Joint id.
    pub joint: usize,
    /// 0 = angle, 1..=3 = axis x, y, z.
    pub component: usize,
    /// DeepMimic's offset (raw units).
    pub offset: f32,
    /// DeepMimic's scale (1 / raw unit).
    pub scale: f32,
    /// Normalised lower bound.
    pub low: f32,
    /// Normalised upper bound.
    pub high: f32,
    /// For a revolute angle, the joint's limits `(low, high)` (rad): the decoded hinge target is
    /// clamped to them before it becomes a rotation. The action bounds reach past the limits (by
    /// `1.5·(hi − lo)` each side), and a hinge rotation past ±π wraps to the other side: a knee
    /// target of −4 rad would become +2.28 rad and drive the knee towards extension, where DeepMimic
    /// (which applies the angle itself) drives it into flexion.
    pub limits_rad: Option<(f32, f32)>,
}

/// The action layout of a skeleton (36 dims for humanoid3d).
#[derive(Clone, Debug, PartialEq)]
pub struct ActionSpace {
    /// Every dimension in order.
    pub dims: Vec<ActionDim>,
    names: Vec<String>,
}

/// A hinge's limits kept strictly inside `(−π, π)`: a rotation by exactly ±π reads back as either
/// sign, which would wrap the target again (a limit of −π, clamped to, could come back as +π).
#[must_use]
pub fn hinge_range(low_rad: f32, high_rad: f32) -> (f32, f32) {
    const EDGE: f32 = std::f32::consts::PI - 1e-4;
    (low_rad.max(-EDGE), high_rad.min(EDGE))
}

impl ActionSpace {
    /// DeepMimic's layout for `skeleton`.
    #[must_use]
    pub fn new(skeleton: &Skeleton) -> Self {
        let mut dims = Vec::new();
        let mut names = Vec::new();
        for (j, joint) in skeleton.joints.iter().enumerate() {
            match joint.kind {
                JointKind::Spherical => {
                    let lo = joint.limits_rad.iter().map(|l| l.low_rad).fold(1.0_f32, f32::min);
                    let hi = joint.limits_rad.iter().map(|l| l.high_rad).fold(0.0_f32, f32::max);
                    let scale = 0.5 / (hi - lo);
                    let mid = 0.5 * (lo + hi);
                    dims.push(ActionDim {
                        joint: j,
                        component: 0,
                        offset: 0.0,
                        scale,
                        low: mid * scale - 1.0,
                        high: mid * scale + 1.0,
                        limits_rad: None,
                    });
                    names.push(format!("{} angle", joint.name));
                    for (c, (axis, offset)) in [("x", 0.0), ("y", 0.0), ("z", -0.2)].into_iter().enumerate() {
                        dims.push(ActionDim {
                            joint: j,
                            component: c + 1,
                            offset,
                            scale: 1.0,
                            low: -1.0 + offset,
                            high: 1.0 + offset,
                            limits_rad: None,
                        });
                        names.push(format!("{} axis {axis}", joint.name));
                    }
                }
                JointKind::Revolute => {
                    let l = joint.limits_rad[0];
                    let scale = 0.5 / (l.high_rad - l.low_rad);
                    dims.push(ActionDim {
                        joint: j,
                        component: 0,
                        offset: -0.5 * (l.low_rad + l.high_rad),
                        scale,
                        low: -1.0,
                        high: 1.0,
                        limits_rad: l.is_limited().then(|| hinge_range(l.low_rad, l.high_rad)),
                    });
                    names.push(format!("{} angle", joint.name));
                }
                JointKind::Root | JointKind::Fixed => {}
            }
        }
        ActionSpace { dims, names }
    }

    /// Number of dimensions.
    #[must_use]
    pub fn len(&self) -> usize {
        self.dims.len()
    }

    /// Whether there are none.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.dims.is_empty()
    }

    /// Normalised action whose decoded targets are `targets` (local joint rotations); used to replay
    /// a clip through the action path.
    pub fn encode(&self, targets: &[Quat], out: &mut [f32]) {
        let mut i = 0;
        while i < self.dims.len() {
            let d = &self.dims[i];
            if d.component == 0 && i + 1 < self.dims.len() && self.dims[i + 1].component == 1 {
                let v = kinematics::math::rotation_vector(targets[d.joint]);
                let angle = v.length();
                let axis = if angle > 1e-9 { v / angle } else { Vec3::Z };
                out[i] = angle * d.scale;
                for k in 0..3 {
                    out[i + 1 + k] = axis[k] + self.dims[i + 1 + k].offset;
                }
                i += 4;
            } else {
                let angle = kinematics::math::revolute_angle_rad(targets[d.joint]);
                out[i] = (angle + d.offset) * d.scale;
                i += 1;
            }
        }
    }

    /// Decodes a normalised action into targets (clamped to the bounds; hinge angles also to the
    /// joint limits, see [`ActionDim::limits_rad`]). Allocation-free.
    pub fn decode(&self, action: &[f32], targets: &mut [Quat]) -> Result<(), ActionError> {
        if action.len() != self.dims.len() {
            return Err(ActionError::Length {
                found: action.len(),
                expected: self.dims.len(),
            });
        }
        if let Some(index) = action.iter().position(|a| !a.is_finite()) {
            return Err(ActionError::NonFinite {
                index,
                meaning: self.names[index].clone(),
                value: action[index],
            });
        }
        let raw = |i: usize| {
            let d = &self.dims[i];
            action[i].clamp(d.low, d.high) / d.scale - d.offset
        };
        let mut i = 0;
        while i < self.dims.len() {
            let d = &self.dims[i];
            if d.component == 0 && i + 1 < self.dims.len() && self.dims[i + 1].component == 1 {
                let theta = raw(i);
                let axis = Vec3::new(raw(i + 1), raw(i + 2), raw(i + 3));
                let len = axis.length();
                let axis = if len > 1e-9 { axis / len } else { Vec3::Z };
                targets[d.joint] = Quat::from_axis_angle(axis, theta);
                i += 4;
            } else {
                let angle = match d.limits_rad {
                    Some((lo, hi)) => raw(i).clamp(lo, hi),
                    None => raw(i),
                };
                targets[d.joint] = Quat::from_rotation_z(angle);
                i += 1;
            }
        }
        Ok(())
    }
}
