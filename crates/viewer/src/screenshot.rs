//! Scripted runs of the window: `--screenshot FILE.png` renders a few frames, reads the window's
//! pixels back, saves them and exits; `--measure-frames N` times N continuously animated frames
//! first and prints the frame rate.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use crate::app::ViewerApp;

/// Frames drawn before anything is measured or captured (layout and fonts settle in the first ones).
const WARM_UP_FRAMES: u32 = 4;
/// Frames to wait for the backend to hand the screenshot over before giving up.
const SCREENSHOT_TIMEOUT_FRAMES: u32 = 300;

/// Saves an egui screenshot as PNG. Errors name the file.
pub fn save_png(image: &egui::ColorImage, path: &Path) -> Result<(), String> {
    let [w, h] = image.size;
    let bytes: Vec<u8> = image.pixels.iter().flat_map(|c| c.to_srgba_unmultiplied()).collect();
    let buffer = image::RgbaImage::from_raw(w as u32, h as u32, bytes).ok_or_else(|| {
        format!(
            "{}: screenshot of {w}×{h} has the wrong number of pixels",
            path.display()
        )
    })?;
    buffer.save(path).map_err(|e| format!("{}: {e}", path.display()))
}

type Slot = Arc<Mutex<Option<Result<(), String>>>>;

fn take(slot: &Slot) -> Option<Result<(), String>> {
    slot.lock().unwrap_or_else(std::sync::PoisonError::into_inner).take()
}

/// The viewer under a script: measure, photograph, close.
pub struct ScriptedApp {
    /// The viewer being driven.
    pub inner: ViewerApp,
    screenshot: Option<PathBuf>,
    measure_frames: u32,
    frames: u32,
    measure_start: Option<Instant>,
    requested: bool,
    saved: Slot,
    /// The outcome, set before the window closes (read it after `run_native` returns).
    pub outcome: Slot,
}

impl ScriptedApp {
    /// Drives `inner`: time `measure_frames` frames (0 for none), then save a screenshot to
    /// `screenshot` if given, then close.
    #[must_use]
    pub fn new(inner: ViewerApp, screenshot: Option<PathBuf>, measure_frames: u32) -> Self {
        ScriptedApp {
            inner,
            screenshot,
            measure_frames,
            frames: 0,
            measure_start: None,
            requested: false,
            saved: Arc::default(),
            outcome: Arc::default(),
        }
    }

    fn finish(&self, ctx: &egui::Context, r: Result<(), String>) {
        *self.outcome.lock().unwrap_or_else(std::sync::PoisonError::into_inner) = Some(r);
        ctx.send_viewport_cmd(egui::ViewportCommand::Close);
    }
}

impl eframe::App for ScriptedApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.inner.show(ui);
        self.frames += 1;
        let ctx = ui.ctx().clone();
        ctx.request_repaint();
        if self.frames == WARM_UP_FRAMES {
            self.measure_start = Some(Instant::now());
        }
        let measured_until = WARM_UP_FRAMES + self.measure_frames;
        if self.measure_frames > 0 && self.frames == measured_until {
            let s = self.measure_start.map_or(0.0, |t| t.elapsed().as_secs_f64());
            println!(
                "{} frames in {s:.3} s: {:.1} frames/s ({:.2} ms per frame; the 3D scene took {:.2} ms of it on the CPU)",
                self.measure_frames,
                f64::from(self.measure_frames) / s,
                1000.0 * s / f64::from(self.measure_frames),
                self.inner.scene_ms()
            );
        }
        if self.frames < measured_until.max(WARM_UP_FRAMES) {
            return;
        }
        let Some(path) = self.screenshot.clone() else {
            self.finish(&ctx, Ok(()));
            return;
        };
        if !self.requested {
            self.requested = true;
            let (slot, repaint) = (self.saved.clone(), ctx.clone());
            ctx.request_screenshot(move |image| {
                let r = save_png(&image, &path);
                *slot.lock().unwrap_or_else(std::sync::PoisonError::into_inner) = Some(r);
                repaint.request_repaint();
            });
        }
        if let Some(r) = take(&self.saved) {
            self.finish(&ctx, r);
        } else if self.frames > measured_until.max(WARM_UP_FRAMES) + SCREENSHOT_TIMEOUT_FRAMES {
            self.finish(
                &ctx,
                Err(format!(
                    "the graphics backend returned no screenshot within {SCREENSHOT_TIMEOUT_FRAMES} frames"
                )),
            );
        }
    }
}
