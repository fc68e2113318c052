//! The mimic viewer: watch clips, trained policies and training curves in an egui window.
//!
//! # Brief overview
//! - [`app::ViewerApp`] holds the three modes and draws the window; [`app::ViewerApp::show`] draws
//!   into any `egui::Ui`, which is how the headless tests render it.
//! - [`clip_mode`]: play, pause, step, speed, loop and scrub a clip on the kinematic character.
//! - [`policy_mode`]: a checkpoint's policy drives the simulated character live beside (or overlaid
//!   on) its reference; reward terms and joint error are plotted; a push tool kicks a body.
//! - [`training_mode`]: learning curves of run directories, re-read while training writes.
//! - [`scene`] and [`camera`]: the 3D view, shaded meshes of the character's shapes depth-sorted onto
//!   egui's painter, with an orbit camera that can follow the pelvis.
//! - [`screenshot`]: `--screenshot FILE.png` renders a frame and exits.
//!
//! # Rendering and speed
//! The window uses OpenGL through glow. On this project's 2-core VM under Xvfb with Mesa llvmpipe it
//! runs at 64–66 frames/s at the default 1120×700 size
//! (`xvfb-run -a viewer --clip spinkick --measure-frames 300`). A wgpu renderer managed 9–11
//! frames/s there on lavapipe, and its crates were about 130 of a fresh build's 1365
//! unit-seconds, so it was dropped (2026-12-22). Everything, the 3D scene included, is ordinary
//! egui meshes, so the headless tests rasterise those same triangles on the CPU (`tests/raster`)
//! and see what the window shows.
//!
//! Not for: simulation, rewards or learning (it calls `sim`, `reward` and `ppo`); nothing in those
//! crates depends on this one.
#![deny(missing_docs)]

pub mod app;
pub mod camera;
pub mod clip_mode;
pub mod policy_mode;
pub mod scene;
pub mod screenshot;
pub mod training_mode;

pub use app::{Mode, ViewerApp, ViewerOptions};
