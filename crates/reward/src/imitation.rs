//! [`ImitationReward`]: DeepMimic's imitation terms plus the motion-encoding term, each reported.

use kinematics::{CharacterState, JointKind, Skeleton};
use serde::Serialize;

use crate::config::{EndEffectorAggregation, JointAggregation, RewardConfig};
use crate::motion_encoding::{MotionEncoding, MotionEncodingError, MotionError, MotionHistory};
use crate::terms::{WeightedJoint, com_error, end_effector_error, pose_error, root_error, velocity_error};

/// Every term of one evaluation. Rewards are in `[0, 1]`; errors are what they exponentiate.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct RewardTerms {
    /// Pose reward.
    pub pose: f32,
    /// Velocity reward.
    pub velocity: f32,
    /// End-effector reward.
    pub end_effector: f32,
    /// Root reward.
    pub root: f32,
    /// COM reward.
    pub com: f32,
    /// Motion-encoding reward; `None` while inactive (before `t >= T`, or switched off).
    pub motion: Option<f32>,
    /// Weighted mean of the active terms.
    pub total: f32,
    /// The errors behind each reward.
    pub errors: TermErrors,
}

/// Errors behind [`RewardTerms`], after aggregation (what is multiplied by the scale).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct TermErrors {
    /// Pose error (rad²).
    pub pose: f32,
    /// Velocity error (rad²/s²).
    pub velocity: f32,
    /// End-effector error (m²).
    pub end_effector: f32,
    /// Root error (mixed units, see [`crate::RootErrorWeights`]).
    pub root: f32,
    /// COM error (m²/s² or m²).
    pub com: f32,
    /// Motion error, when active.
    pub motion: Option<MotionError>,
}

/// A config that does not fit the skeleton.
#[derive(Debug, thiserror::Error, PartialEq)]
#[non_exhaustive]
pub enum RewardError {
    /// The motion term's keypoints or window.
    #[error(transparent)]
    Motion(#[from] MotionEncodingError),
    /// A weight or scale that is negative or not finite, or weights that sum to zero.
    #[error("reward config: {0}")]
    Config(String),
}

/// The imitation reward for one skeleton: configuration plus the per-joint tables it needs.
#[derive(Clone, Debug)]
pub struct ImitationReward {
    config: RewardConfig,
    joints: Vec<WeightedJoint>,
    end_effectors: Vec<usize>,
    motion: MotionEncoding,
}

impl ImitationReward {
    /// Builds the reward for `skeleton`.
    pub fn new(skeleton: &Skeleton, config: RewardConfig) -> Result<Self, RewardError> {
        let w = &config.weights;
        let s = &config.scales;
        let r = &config.root;
        let numbers = [
            ("weights.pose", w.pose),
            ("weights.velocity", w.velocity),
            ("weights.end_effector", w.end_effector),
            ("weights.root", w.root),
            ("weights.com", w.com),
            ("motion.weight", config.motion.weight),
            ("scales.pose", s.pose),
            ("scales.velocity", s.velocity),
            ("scales.end_effector", s.end_effector),
            ("scales.root", s.root),
            ("scales.com", s.com),
            ("motion.scale", config.motion.scale),
            ("root.position", r.position),
            ("root.rotation", r.rotation),
            ("root.linear_velocity", r.linear_velocity),
            ("root.angular_velocity", r.angular_velocity),
        ];
        for (name, v) in numbers {
            if !(v.is_finite() && v >= 0.0) {
                return Err(RewardError::Config(format!(
                    "{name}: expected a finite non-negative number, found {v}"
                )));
            }
        }
        if w.pose + w.velocity + w.end_effector + w.root + w.com <= 0.0 {
            return Err(RewardError::Config(
                "weights: at least one DeepMimic term needs a positive weight".into(),
            ));
        }
        let normalized = skeleton.normalized_diff_weights();
        let joints = skeleton
            .joints
            .iter()
            .enumerate()
            .filter(|(_, j)| j.kind == JointKind::Root || j.kind.is_actuated())
            .map(|(i, _)| WeightedJoint {
                joint: i,
                weight: match config.joint_aggregation {
                    JointAggregation::WeightedMean => normalized[i],
                    JointAggregation::Sum => 1.0,
                },
            })
            .filter(|wj| wj.weight > 0.0)
            .collect();
        let end_effectors = skeleton.end_effectors().into_iter().map(|j| j.0).collect();
        let motion = MotionEncoding::new(skeleton, &config.motion)?;
        Ok(ImitationReward {
            config,
            joints,
            end_effectors,
            motion,
        })
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &RewardConfig {
        &self.config
    }

    /// The motion encoding (keypoints, window, operator), used to build and feed histories.
    #[must_use]
    pub fn motion(&self) -> &MotionEncoding {
        &self.motion
    }

    /// Histories for one episode with records at least `min_dt_s` apart.
    #[must_use]
    pub fn motion_history(&self, min_dt_s: f64) -> MotionHistory {
        self.motion.history(min_dt_s)
    }

    /// Evaluates every term. `motion` is the motion error at this instant (from
    /// [`MotionEncoding::error`]); it enters the total only when the config enables the term.
    /// Both states must have up-to-date [`CharacterState::world`]. Allocation-free.
    #[must_use]
    pub fn evaluate(
        &self,
        sim: &CharacterState,
        reference: &CharacterState,
        motion: Option<MotionError>,
    ) -> RewardTerms {
        let c = &self.config;
        let pose_err = pose_error(sim, reference, &self.joints);
        let vel_err = velocity_error(sim, reference, &self.joints);
        let mut ee_err = end_effector_error(&sim.world, &reference.world, &self.end_effectors);
        if c.end_effector_aggregation == EndEffectorAggregation::Mean && !self.end_effectors.is_empty() {
            ee_err /= self.end_effectors.len() as f32;
        }
        let root_err = root_error(sim, reference, &c.root);
        let com_err = com_error(&sim.world, &reference.world, c.com_quantity);

        let pose = (-c.scales.pose * pose_err).exp();
        let velocity = (-c.scales.velocity * vel_err).exp();
        let end_effector = (-c.scales.end_effector * ee_err).exp();
        let root = (-c.scales.root * root_err).exp();
        let com = (-c.scales.com * com_err).exp();
        let motion_reward = motion.map(|m| (-c.motion.scale * m.mean_squared).exp());

        let w = &c.weights;
        let mut num =
            w.pose * pose + w.velocity * velocity + w.end_effector * end_effector + w.root * root + w.com * com;
        let mut den = w.pose + w.velocity + w.end_effector + w.root + w.com;
        if c.motion.enabled
            && let Some(rm) = motion_reward
        {
            num += c.motion.weight * rm;
            den += c.motion.weight;
        }
        RewardTerms {
            pose,
            velocity,
            end_effector,
            root,
            com,
            motion: motion_reward,
            total: num / den,
            errors: TermErrors {
                pose: pose_err,
                velocity: vel_err,
                end_effector: ee_err,
                root: root_err,
                com: com_err,
                motion,
            },
        }
    }

    /// One step of an episode: records both characters in `history` at `t_s`, then evaluates every
    /// term including the motion term (when the history reaches back `T`). Allocation-free.
    pub fn step(
        &self,
        history: &mut MotionHistory,
        t_s: f64,
        sim: &CharacterState,
        reference: &CharacterState,
    ) -> Result<RewardTerms, MotionEncodingError> {
        self.motion.record(history, t_s, &sim.world, &reference.world)?;
        let m = self.motion.error(history, t_s, &sim.world, &reference.world);
        Ok(self.evaluate(sim, reference, m))
    }
}
