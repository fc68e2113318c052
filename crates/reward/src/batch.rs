//! [`RewardBatch`]: N characters and their references evaluated at once into preallocated output.
//!
//! The trainer writes each simulated and reference pose into `sims[i].pose` / `refs[i].pose` (and
//! velocities), then calls [`RewardBatch::evaluate`]: FK of both, the motion history update, and
//! every term, for all N, with no allocation. One thread; the trainer splits batches across its own
//! workers if it wants to.

use kinematics::{CharacterState, Skeleton};

use crate::imitation::{ImitationReward, RewardTerms};
use crate::motion_encoding::{MotionEncodingError, MotionHistory};

/// N (character, reference) pairs with their motion histories and output terms.
#[derive(Clone, Debug)]
pub struct RewardBatch {
    /// Simulated characters, `[num_envs]`.
    pub sims: Vec<CharacterState>,
    /// References, `[num_envs]`.
    pub refs: Vec<CharacterState>,
    /// Motion histories, `[num_envs]`.
    pub histories: Vec<MotionHistory>,
    /// Output, `[num_envs]`.
    pub terms: Vec<RewardTerms>,
}

impl RewardBatch {
    /// `num_envs` rest-pose pairs, histories sized for records `min_dt_s` apart.
    #[must_use]
    pub fn new(skeleton: &Skeleton, reward: &ImitationReward, num_envs: usize, min_dt_s: f64) -> Self {
        RewardBatch {
            sims: vec![CharacterState::new(skeleton); num_envs],
            refs: vec![CharacterState::new(skeleton); num_envs],
            histories: vec![reward.motion_history(min_dt_s); num_envs],
            terms: vec![RewardTerms::default(); num_envs],
        }
    }

    /// Number of pairs.
    #[must_use]
    pub fn len(&self) -> usize {
        self.sims.len()
    }

    /// Whether the batch is empty.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.sims.is_empty()
    }

    /// Runs FK on every pose, records the histories at `t_s[i]` and writes every term into
    /// [`RewardBatch::terms`].
    ///
    /// # Panics
    /// If `t_s.len()` differs from the batch size.
    pub fn evaluate(&mut self, reward: &ImitationReward, t_s: &[f64]) -> Result<(), MotionEncodingError> {
        assert_eq!(t_s.len(), self.sims.len(), "one time per environment");
        let pairs = self
            .sims
            .iter_mut()
            .zip(self.refs.iter_mut())
            .zip(self.histories.iter_mut());
        for ((((sim, reference), history), terms), &t) in pairs.zip(self.terms.iter_mut()).zip(t_s) {
            sim.update_world();
            reference.update_world();
            *terms = reward.step(history, t, sim, reference)?;
        }
        Ok(())
    }
}
