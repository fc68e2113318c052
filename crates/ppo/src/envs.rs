//! What the trainer needs from a batch of environments ([`VecEnvironment`]), and its implementation
//! for mimic's imitation environments ([`ImitationVecEnv`]).

use std::sync::Arc;

use kinematics::{Clip, Skeleton};
use sim::{EnvConfig, StepOutcome, VecEnv};

use crate::gae::Ending;

/// How a training segment (the part of an episode inside one iteration) ended.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum SegmentEnd {
    /// The character fell (terminal).
    Fell,
    /// The simulation blew up (terminal, counted apart from falls).
    Diverged,
    /// A one-shot clip ended (terminal).
    ClipEnded,
    /// The episode's time limit (bootstrapped).
    TimeLimit,
    /// Still running when the iteration's rollout ended (bootstrapped; every iteration starts from
    /// fresh resets, so this is where a good policy's episodes end).
    #[default]
    Truncated,
}

impl SegmentEnd {
    /// The ending of a step outcome, `None` while the episode runs.
    #[must_use]
    pub fn of(outcome: StepOutcome) -> Option<SegmentEnd> {
        match outcome {
            StepOutcome::Running => None,
            StepOutcome::Fell => Some(SegmentEnd::Fell),
            StepOutcome::Diverged => Some(SegmentEnd::Diverged),
            StepOutcome::ClipEnded => Some(SegmentEnd::ClipEnded),
            StepOutcome::TimeLimit => Some(SegmentEnd::TimeLimit),
        }
    }
}

/// Statistics of one training segment: an episode, or the part of one that an iteration's rollout
/// held (every segment counts, so statistics describe all of the policy's behaviour, not only the
/// episodes that ended).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EpisodeStats {
    /// Sum of rewards.
    pub return_: f32,
    /// Control steps.
    pub length: usize,
    /// How it ended.
    pub end: SegmentEnd,
}

/// Mean reward terms over a stretch of steps: DeepMimic's five and the motion term, each `NaN`
/// where it was never computed (the motion term while it is off).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct TermMeans {
    /// Pose term.
    pub pose: f32,
    /// Velocity term.
    pub velocity: f32,
    /// End-effector term.
    pub end_effector: f32,
    /// Root term.
    pub root: f32,
    /// Centre-of-mass term.
    pub com: f32,
    /// Motion-encoding term.
    pub motion: f32,
}

impl Default for TermMeans {
    /// No term computed.
    fn default() -> Self {
        TermMeans::NAN
    }
}

impl TermMeans {
    /// No term computed.
    pub const NAN: TermMeans = TermMeans::from_array([f32::NAN; 6]);

    /// The terms in the order pose, velocity, end effector, root, COM, motion (a checkpoint's
    /// pending rollout stores them so).
    #[must_use]
    pub const fn to_array(self) -> [f32; 6] {
        [
            self.pose,
            self.velocity,
            self.end_effector,
            self.root,
            self.com,
            self.motion,
        ]
    }

    /// From [`TermMeans::to_array`]'s order.
    #[must_use]
    pub const fn from_array(t: [f32; 6]) -> TermMeans {
        TermMeans {
            pose: t[0],
            velocity: t[1],
            end_effector: t[2],
            root: t[3],
            com: t[4],
            motion: t[5],
        }
    }
}

/// N environments stepped together with flat `[num_envs, …]` buffers.
pub trait VecEnvironment: Send {
    /// Number of environments.
    fn num_envs(&self) -> usize;
    /// Observation width.
    fn observation_len(&self) -> usize;
    /// Action width.
    fn action_len(&self) -> usize;
    /// Normalised action bounds `(low, high)`, `[action_len]` each, for the bound loss.
    fn action_bounds(&self) -> (Vec<f32>, Vec<f32>);
    /// Observation dimensions with a fixed normalisation `(index, offset, scale)` (the phase).
    fn fixed_normalization(&self) -> Vec<(usize, f32, f32)>;
    /// Starts a fresh episode in every environment.
    fn reset_all(&mut self);
    /// Current observations `[num_envs, observation_len]`.
    fn observations(&self) -> &[f32];
    /// Steps every environment; finished ones reset. Fills the accessors below.
    fn step(&mut self, actions: &[f32]) -> anyhow::Result<()>;
    /// Rewards of the last step.
    fn rewards(&self) -> &[f32];
    /// Endings of the last step.
    fn endings(&self) -> &[Ending];
    /// Observations that ended the last step's episodes (valid where the ending is not `None`).
    fn final_observations(&self) -> &[f32];
    /// Episodes finished since the last call.
    fn drain_episodes(&mut self) -> Vec<EpisodeStats>;
    /// The segments still running, as [`SegmentEnd::Truncated`]; their counts restart (the trainer
    /// calls this when a rollout ends).
    fn close_segments(&mut self) -> Vec<EpisodeStats>;
    /// Seconds of simulated time per step (the control period).
    fn control_period_s(&self) -> f64;
    /// Per-environment RNG positions (saved in checkpoints).
    fn rng_positions(&self) -> Vec<u128>;
    /// Restores RNG positions.
    fn set_rng_positions(&mut self, positions: &[u128]);
    /// Mean reward terms (pose, velocity, end effector, root, COM, motion) since the last call, for
    /// environments that report them.
    fn drain_reward_terms(&mut self) -> Option<TermMeans> {
        None
    }
    /// Sets every environment's episode time limit (s), for a curriculum.
    fn set_time_limit_s(&mut self, _limit_s: f64) {}
}

/// mimic's [`VecEnv`] with episode bookkeeping.
pub struct ImitationVecEnv {
    inner: VecEnv,
    endings: Vec<Ending>,
    running_return: Vec<f32>,
    running_len: Vec<usize>,
    finished: Vec<EpisodeStats>,
    /// Reward terms of the last step.
    pub last_terms: Vec<reward::RewardTerms>,
    term_sums: [f64; 6],
    term_count: [u64; 6],
}

impl ImitationVecEnv {
    /// `num_envs` environments on `clip`.
    pub fn new(
        skeleton: Arc<Skeleton>,
        clip: Arc<Clip>,
        config: &EnvConfig,
        num_envs: usize,
        seed: u64,
    ) -> anyhow::Result<Self> {
        let inner = VecEnv::new(skeleton, clip, config, num_envs, seed)?;
        Ok(ImitationVecEnv {
            inner,
            endings: vec![Ending::None; num_envs],
            running_return: vec![0.0; num_envs],
            running_len: vec![0; num_envs],
            finished: Vec::new(),
            last_terms: vec![reward::RewardTerms::default(); num_envs],
            term_sums: [0.0; 6],
            term_count: [0; 6],
        })
    }

    /// The wrapped environments.
    pub fn inner_mut(&mut self) -> &mut VecEnv {
        &mut self.inner
    }
}

impl VecEnvironment for ImitationVecEnv {
    fn num_envs(&self) -> usize {
        self.inner.len()
    }
    fn observation_len(&self) -> usize {
        self.inner.observation_len()
    }
    fn action_len(&self) -> usize {
        self.inner.action_len()
    }
    fn action_bounds(&self) -> (Vec<f32>, Vec<f32>) {
        let dims = &self.inner.envs()[0].action_space().dims;
        (
            dims.iter().map(|d| d.low).collect(),
            dims.iter().map(|d| d.high).collect(),
        )
    }
    fn fixed_normalization(&self) -> Vec<(usize, f32, f32)> {
        vec![(0, 0.5, 2.0)]
    }
    fn reset_all(&mut self) {
        self.inner.reset_all();
        self.running_return.fill(0.0);
        self.running_len.fill(0);
    }
    fn observations(&self) -> &[f32] {
        &self.inner.observations
    }
    fn step(&mut self, actions: &[f32]) -> anyhow::Result<()> {
        self.inner.step(actions)?;
        for i in 0..self.inner.len() {
            let o = self.inner.outcomes[i];
            self.endings[i] = match o {
                StepOutcome::Running => Ending::None,
                StepOutcome::TimeLimit => Ending::Truncated,
                StepOutcome::Fell | StepOutcome::ClipEnded | StepOutcome::Diverged => Ending::Terminal,
            };
            self.running_return[i] += self.inner.rewards[i];
            self.running_len[i] += 1;
            if let Some(end) = SegmentEnd::of(o) {
                self.finished.push(EpisodeStats {
                    return_: self.running_return[i],
                    length: self.running_len[i],
                    end,
                });
                self.running_return[i] = 0.0;
                self.running_len[i] = 0;
            }
        }
        self.last_terms.copy_from_slice(&self.inner.terms);
        for t in &self.inner.terms {
            for (k, v) in [
                Some(t.pose),
                Some(t.velocity),
                Some(t.end_effector),
                Some(t.root),
                Some(t.com),
                t.motion,
            ]
            .into_iter()
            .enumerate()
            {
                if let Some(v) = v {
                    self.term_sums[k] += f64::from(v);
                    self.term_count[k] += 1;
                }
            }
        }
        Ok(())
    }
    fn rewards(&self) -> &[f32] {
        &self.inner.rewards
    }
    fn endings(&self) -> &[Ending] {
        &self.endings
    }
    fn final_observations(&self) -> &[f32] {
        &self.inner.final_observations
    }
    fn drain_episodes(&mut self) -> Vec<EpisodeStats> {
        std::mem::take(&mut self.finished)
    }
    fn close_segments(&mut self) -> Vec<EpisodeStats> {
        let open = (0..self.inner.len())
            .filter(|&i| self.running_len[i] > 0)
            .map(|i| EpisodeStats {
                return_: self.running_return[i],
                length: self.running_len[i],
                end: SegmentEnd::Truncated,
            })
            .collect();
        self.running_return.fill(0.0);
        self.running_len.fill(0);
        open
    }
    fn control_period_s(&self) -> f64 {
        1.0 / self.inner.envs()[0].config().sim.control_hz
    }
    fn rng_positions(&self) -> Vec<u128> {
        self.inner.envs().iter().map(sim::ImitationEnv::rng_word_pos).collect()
    }
    fn set_rng_positions(&mut self, positions: &[u128]) {
        for (e, &p) in self.inner.envs_mut().iter_mut().zip(positions) {
            e.set_rng_word_pos(p);
        }
    }
    fn drain_reward_terms(&mut self) -> Option<TermMeans> {
        let mut out = [f32::NAN; 6];
        for ((o, &sum), &count) in out.iter_mut().zip(&self.term_sums).zip(&self.term_count) {
            if count > 0 {
                *o = (sum / count as f64) as f32;
            }
        }
        self.term_sums = [0.0; 6];
        self.term_count = [0; 6];
        Some(TermMeans::from_array(out))
    }
    fn set_time_limit_s(&mut self, limit_s: f64) {
        for e in self.inner.envs_mut() {
            e.set_time_limit_s(limit_s);
        }
    }
}
