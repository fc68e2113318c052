//! Clip mode: play a motion clip on the kinematic character (play, pause, step, speed, loop, scrub).

use std::sync::Arc;

use kinematics::{CharacterState, Clip, ClipOptions, LoopMode, Skeleton};

/// A clip being played back.
pub struct ClipPlayer {
    /// Name shown in the window (shipped name or file name).
    pub name: String,
    /// The clip.
    pub clip: Arc<Clip>,
    /// Playback time inside `[0, duration]` (s).
    pub time_s: f64,
    /// Whether time advances.
    pub playing: bool,
    /// Playback speed (1 = real time).
    pub speed: f64,
    /// Whether playback restarts at the end (otherwise it stops there).
    pub looping: bool,
    /// The character at `time_s`.
    pub state: CharacterState,
}

impl ClipPlayer {
    /// Loads a shipped clip name or a clip file for `skeleton`.
    pub fn load(name_or_path: &str, skeleton: &Skeleton) -> anyhow::Result<Self> {
        let source = kinematics::catalogue::ClipSource::resolve(name_or_path)?;
        let clip = source.load(skeleton, ClipOptions::default())?;
        let name = match &source {
            kinematics::catalogue::ClipSource::File(path) => path
                .file_name()
                .map_or_else(|| name_or_path.to_owned(), |n| n.to_string_lossy().into_owned()),
            kinematics::catalogue::ClipSource::Shipped(n) => (*n).to_owned(),
        };
        Ok(Self::new(name, Arc::new(clip), skeleton))
    }

    /// Plays `clip` from its start.
    #[must_use]
    pub fn new(name: String, clip: Arc<Clip>, skeleton: &Skeleton) -> Self {
        let mut p = ClipPlayer {
            name,
            looping: clip.loop_mode() == LoopMode::Wrap,
            clip,
            time_s: 0.0,
            playing: true,
            speed: 1.0,
            state: CharacterState::new(skeleton),
        };
        p.seek(0.0, skeleton);
        p
    }

    /// Clip duration (s).
    #[must_use]
    pub fn duration_s(&self) -> f64 {
        self.clip.duration_s()
    }

    /// Jumps to `t_s` (clamped to the clip) and updates the character.
    pub fn seek(&mut self, t_s: f64, skeleton: &Skeleton) {
        self.time_s = t_s.clamp(0.0, self.duration_s());
        self.state.set_from_clip(&self.clip, self.time_s, skeleton);
    }

    /// Advances playback by `dt_s` of wall time.
    pub fn advance(&mut self, dt_s: f64, skeleton: &Skeleton) {
        if !self.playing {
            return;
        }
        let d = self.duration_s();
        let mut t = self.time_s + dt_s * self.speed;
        if t > d {
            if self.looping && d > 0.0 {
                t = t.rem_euclid(d);
            } else {
                t = d;
                self.playing = false;
            }
        }
        self.seek(t, skeleton);
    }

    /// Key frame at or before `time_s` (times are inside `[0, duration]`, so no cycle wrapping).
    fn frame_at(&self, t_s: f64) -> usize {
        self.clip
            .frame_times_s()
            .partition_point(|&f| f <= t_s + 1e-9)
            .saturating_sub(1)
    }

    /// Moves by `frames` key frames (negative = back) and pauses.
    pub fn step_frames(&mut self, frames: i64, skeleton: &Skeleton) {
        self.playing = false;
        let mut frame = self.frame_at(self.time_s) as i64;
        // Between frames, a step back lands on the frame just before.
        if frames < 0 && self.clip.frame_time_s(frame as usize) < self.time_s - 1e-9 {
            frame += 1;
        }
        let last = self.clip.num_frames() as i64 - 1;
        let i = (frame + frames).clamp(0, last) as usize;
        self.seek(self.clip.frame_time_s(i), skeleton);
    }

    /// Key frame at or before the current time, and the phase in `[0, 1]`.
    #[must_use]
    pub fn frame_and_phase(&self) -> (usize, f64) {
        let d = self.duration_s();
        let phase = if d > 0.0 { self.time_s / d } else { 0.0 };
        (self.frame_at(self.time_s), phase)
    }

    /// The controls: play/pause, step, speed, loop, timeline, frame/time/phase readout.
    pub fn controls(&mut self, ui: &mut egui::Ui, skeleton: &Skeleton) {
        ui.horizontal(|ui| {
            if ui.button("< frame").on_hover_text("previous frame").clicked() {
                self.step_frames(-1, skeleton);
            }
            let label = if self.playing { "pause" } else { "play" };
            if ui.button(label).clicked() {
                if !self.playing && self.time_s >= self.duration_s() {
                    self.seek(0.0, skeleton);
                }
                self.playing = !self.playing;
            }
            if ui.button("frame >").on_hover_text("next frame").clicked() {
                self.step_frames(1, skeleton);
            }
            ui.checkbox(&mut self.looping, "loop");
        });
        ui.add(
            egui::Slider::new(&mut self.speed, 0.05..=4.0)
                .logarithmic(true)
                .text("speed"),
        );
        let mut t = self.time_s;
        let d = self.duration_s();
        if ui
            .add(egui::Slider::new(&mut t, 0.0..=d).text("time (s)").max_decimals(3))
            .changed()
        {
            self.seek(t, skeleton);
        }
        let (frame, phase) = self.frame_and_phase();
        ui.label(format!(
            "frame {frame} / {}   t = {:.3} s   phase {:.3}",
            self.clip.num_frames() - 1,
            self.time_s,
            phase
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stepping_visits_key_frames_and_playback_stops_at_a_one_shot_end() {
        let skeleton = kinematics::humanoid3d();
        let mut p = ClipPlayer::load("walk", &skeleton).unwrap();
        p.step_frames(3, &skeleton);
        assert_eq!(p.frame_and_phase().0, 3);
        assert!((p.time_s - p.clip.frame_time_s(3)).abs() < 1e-12);
        p.step_frames(-1, &skeleton);
        assert_eq!(p.frame_and_phase().0, 2);
        // At the end of a looping clip the readout and the steps stay on the last frames.
        let last = p.clip.num_frames() - 1;
        p.step_frames(1000, &skeleton);
        assert_eq!(p.frame_and_phase(), (last, 1.0));
        p.step_frames(-1, &skeleton);
        assert_eq!(p.frame_and_phase().0, last - 1);
        p.step_frames(1, &skeleton);
        assert_eq!(p.frame_and_phase().0, last);
        // Looping playback wraps; without looping it stops at the end and pauses.
        p.playing = true;
        p.looping = true;
        p.advance(p.duration_s() * 1.5, &skeleton);
        assert!(p.time_s < p.duration_s() && p.playing);
        p.looping = false;
        p.advance(p.duration_s(), &skeleton);
        assert_eq!(p.time_s, p.duration_s());
        assert!(!p.playing);
    }
}
