//! The 3D view, drawn on egui's painter: shaded triangle meshes of the character's shapes, sorted far
//! to near, over a checkered ground with blob shadows and a sky gradient.
//!
//! Why on the CPU: 15 bodies are a few thousand triangles, which a painter's-algorithm sort handles in
//! well under a millisecond, and the result is an ordinary `egui::Mesh`, so it looks the same in the
//! OpenGL window, under Xvfb and in the headless tests' CPU rendering (no GPU shader or paint
//! callback to keep in step with egui's renderer). Shading is per vertex (Lambert key light +
//! camera fill + hemisphere ambient), interpolated by egui across each triangle; back faces are
//! culled. The sort is per triangle by eye distance, which is exact for separate convex shapes and
//! shows small seams only where two shapes interpenetrate at a joint.

use egui::{Color32, Pos2, Rgba};
use glam::{Quat, Vec3};
use kinematics::{Shape, Skeleton, WorldPose};

use crate::camera::{NEAR_M, OrbitCamera, Projection};

/// One shape tessellated in its body's frame.
#[derive(Clone, Debug, Default)]
struct BodyMesh {
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    /// Counter-clockwise seen from outside.
    triangles: Vec<[u32; 3]>,
    /// Outward face normal of each triangle (body frame).
    face_normals: Vec<Vec3>,
}

impl BodyMesh {
    fn push_triangle(&mut self, a: u32, b: u32, c: u32) {
        let (pa, pb, pc) = (
            self.positions[a as usize],
            self.positions[b as usize],
            self.positions[c as usize],
        );
        let n = (pb - pa).cross(pc - pa);
        if n.length_squared() < 1e-14 {
            return; // degenerate (poles, zero-length cylinders)
        }
        let outward = self.normals[a as usize] + self.normals[b as usize] + self.normals[c as usize];
        if n.dot(outward) >= 0.0 {
            self.triangles.push([a, b, c]);
            self.face_normals.push(n.normalize());
        } else {
            self.triangles.push([a, c, b]);
            self.face_normals.push(-n.normalize());
        }
    }

    /// A capsule along y (`half_length_m` = 0 gives a sphere).
    fn capsule(radius_m: f32, half_length_m: f32) -> Self {
        const LON: usize = 18;
        const LAT: usize = 12; // even: the equator is a ring
        let mut m = BodyMesh::default();
        // Rings from the top pole down; the equator appears twice when there is a cylinder.
        let mut rings: Vec<(f32, f32)> = Vec::new(); // (polar angle, y offset)
        for i in 0..=LAT / 2 {
            rings.push((std::f32::consts::PI * i as f32 / LAT as f32, half_length_m));
        }
        for i in LAT / 2..=LAT {
            if i == LAT / 2 && half_length_m == 0.0 {
                continue;
            }
            rings.push((std::f32::consts::PI * i as f32 / LAT as f32, -half_length_m));
        }
        for &(theta, dy) in &rings {
            for j in 0..LON {
                let phi = std::f32::consts::TAU * j as f32 / LON as f32;
                let n = Vec3::new(theta.sin() * phi.cos(), theta.cos(), theta.sin() * phi.sin());
                m.positions.push(n * radius_m + Vec3::Y * dy);
                m.normals.push(n);
            }
        }
        for r in 0..rings.len() - 1 {
            for j in 0..LON {
                let a = (r * LON + j) as u32;
                let b = (r * LON + (j + 1) % LON) as u32;
                let c = a + LON as u32;
                let d = b + LON as u32;
                m.push_triangle(a, b, c);
                m.push_triangle(b, d, c);
            }
        }
        m
    }

    fn cuboid(h: Vec3) -> Self {
        let mut m = BodyMesh::default();
        for axis in 0..3 {
            for sign in [-1.0_f32, 1.0] {
                let mut n = Vec3::ZERO;
                n[axis] = sign;
                let (u, v) = (Vec3::from(AXES[(axis + 1) % 3]), Vec3::from(AXES[(axis + 2) % 3]));
                let base = m.positions.len() as u32;
                for (su, sv) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                    m.positions.push((n + u * su + v * sv) * h);
                    m.normals.push(n);
                }
                m.push_triangle(base, base + 1, base + 2);
                m.push_triangle(base, base + 2, base + 3);
            }
        }
        m
    }

    fn of(shape: &Shape) -> Self {
        match *shape {
            Shape::Sphere { radius_m } => Self::capsule(radius_m, 0.0),
            Shape::Capsule {
                radius_m,
                cylinder_length_m,
            } => Self::capsule(radius_m, 0.5 * cylinder_length_m),
            Shape::Box { half_extents_m } => Self::cuboid(half_extents_m),
        }
    }
}

const AXES: [[f32; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// Horizontal radius of a body's blob shadow (m).
fn shadow_radius_m(shape: &Shape, rot: Quat) -> f32 {
    match *shape {
        Shape::Sphere { radius_m } => radius_m,
        Shape::Capsule {
            radius_m,
            cylinder_length_m,
        } => {
            let a = rot * Vec3::Y;
            radius_m + 0.5 * cylinder_length_m * (a.x * a.x + a.z * a.z).sqrt()
        }
        Shape::Box { half_extents_m } => half_extents_m.x.max(half_extents_m.z),
    }
}

/// The shapes of a skeleton's bodies, tessellated once.
#[derive(Clone, Debug)]
pub struct CharacterMeshes {
    bodies: Vec<BodyMesh>,
    shapes: Vec<Shape>,
}

impl CharacterMeshes {
    /// Tessellates every body of `skeleton`.
    #[must_use]
    pub fn new(skeleton: &Skeleton) -> Self {
        CharacterMeshes {
            bodies: skeleton.bodies.iter().map(|b| BodyMesh::of(&b.shape)).collect(),
            shapes: skeleton.bodies.iter().map(|b| b.shape).collect(),
        }
    }

    /// Triangles per character.
    #[must_use]
    pub fn triangle_count(&self) -> usize {
        self.bodies.iter().map(|b| b.triangles.len()).sum()
    }
}

/// Screen-space bounding box of every vertex of a character's meshes (points), `None` if any part
/// lies behind the near plane.
#[must_use]
pub fn screen_bounds(proj: &Projection, meshes: &CharacterMeshes, world: &WorldPose) -> Option<egui::Rect> {
    let mut r = egui::Rect::NOTHING;
    for (i, mesh) in meshes.bodies.iter().enumerate() {
        let (rot, centre) = (world.joint_rot_world[i], Vec3::from(world.body_pos_world_m[i]));
        for p in &mesh.positions {
            r.extend_with(proj.project(centre + rot * *p)?);
        }
    }
    Some(r)
}

/// How one character is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CharacterStyle {
    /// Opacity in `[0, 1]` (the reference ghost is translucent).
    pub alpha: f32,
    /// Offset added to every position (m, world): side-by-side display.
    pub offset_m: Vec3,
    /// Whether to cast a blob shadow.
    pub shadow: bool,
}

impl Default for CharacterStyle {
    fn default() -> Self {
        CharacterStyle {
            alpha: 1.0,
            offset_m: Vec3::ZERO,
            shadow: true,
        }
    }
}

/// Body colour of the simulated character and of a clip played on its own.
pub const CHARACTER_COLOUR: Rgba = Rgba::from_rgb(0.04, 0.18, 0.72);
/// Body colour of the reference ghost.
pub const GHOST_COLOUR: Rgba = Rgba::from_rgb(0.85, 0.85, 0.9);
/// Background colour at the top of the sky.
pub const SKY_TOP: Color32 = Color32::from_rgb(172, 196, 222);
/// Background colour at the horizon.
pub const SKY_HORIZON: Color32 = Color32::from_rgb(220, 228, 236);

/// Colour of a body whose joint is `error_rad` away from the reference: `base` up to 0.1 rad (6°),
/// then through purple to red at 0.6 rad (34°) and beyond.
#[must_use]
pub fn error_colour(base: Rgba, error_rad: f32) -> Rgba {
    let t = ((error_rad - 0.1) / 0.5).clamp(0.0, 1.0);
    lerp(base, Rgba::from_rgb(0.85, 0.04, 0.03), t)
}

fn lerp(a: Rgba, b: Rgba, t: f32) -> Rgba {
    Rgba::from_rgb(
        a.r() + (b.r() - a.r()) * t,
        a.g() + (b.g() - a.g()) * t,
        a.b() + (b.b() - a.b()) * t,
    )
}

#[derive(Clone, Copy, Debug)]
struct Triangle {
    depth_m: f32,
    first_vertex: u32,
}

/// One frame's worth of geometry, collected then painted. Buffers are kept between frames.
#[derive(Debug, Default)]
pub struct Scene {
    vertices: Vec<(Pos2, Color32)>,
    triangles: Vec<Triangle>,
    shadows: Vec<(Vec3, f32, f32)>,
    world_buf: Vec<Vec3>,
    shade_buf: Vec<Color32>,
}

/// Direction towards the key light (world).
const KEY_LIGHT: Vec3 = Vec3::new(0.35, 0.85, 0.4);

impl Scene {
    /// Adds a character in pose `world` with a colour per body.
    pub fn add_character(
        &mut self,
        proj: &Projection,
        meshes: &CharacterMeshes,
        world: &WorldPose,
        colours: &[Rgba],
        style: CharacterStyle,
    ) {
        let key = KEY_LIGHT.normalize();
        for (i, mesh) in meshes.bodies.iter().enumerate() {
            let rot = world.joint_rot_world[i];
            let centre = Vec3::from(world.body_pos_world_m[i]) + style.offset_m;
            if !(rot.is_finite() && centre.is_finite()) {
                continue;
            }
            let base = colours.get(i).copied().unwrap_or(CHARACTER_COLOUR);
            self.world_buf.clear();
            self.shade_buf.clear();
            for (p, n) in mesh.positions.iter().zip(&mesh.normals) {
                let pw = centre + rot * *p;
                let nw = rot * *n;
                let to_eye = (proj.eye_m - pw).normalize_or_zero();
                let light = 0.28 + 0.12 * nw.y + 0.55 * nw.dot(key).max(0.0) + 0.25 * nw.dot(to_eye).max(0.0);
                let spec = nw.dot((key + to_eye).normalize()).max(0.0).powi(24) * 0.25;
                let c = Rgba::from_rgba_unmultiplied(
                    (base.r() * light + spec).min(1.0),
                    (base.g() * light + spec).min(1.0),
                    (base.b() * light + spec).min(1.0),
                    style.alpha,
                );
                self.world_buf.push(pw);
                self.shade_buf.push(c.into());
            }
            for (t, fnorm) in mesh.triangles.iter().zip(&mesh.face_normals) {
                let [a, b, c] = t.map(|k| self.world_buf[k as usize]);
                let centroid = (a + b + c) / 3.0;
                if (rot * *fnorm).dot(centroid - proj.eye_m) >= 0.0 {
                    continue; // back face
                }
                let (va, vb, vc) = (proj.to_view(a), proj.to_view(b), proj.to_view(c));
                if va.z > -NEAR_M || vb.z > -NEAR_M || vc.z > -NEAR_M {
                    continue;
                }
                let first = self.vertices.len() as u32;
                for (v, k) in [(va, t[0]), (vb, t[1]), (vc, t[2])] {
                    self.vertices.push((proj.view_to_screen(v), self.shade_buf[k as usize]));
                }
                self.triangles.push(Triangle {
                    depth_m: (centroid - proj.eye_m).length(),
                    first_vertex: first,
                });
            }
            if style.shadow {
                let height = centre.y.max(0.0);
                let strength = (0.35 * style.alpha * (1.0 - height / 2.5)).max(0.0);
                self.shadows
                    .push((centre, shadow_radius_m(&meshes.shapes[i], rot), strength));
            }
        }
    }

    /// Paints the sky, the ground around the camera target, the shadows and the characters into
    /// `rect`, then empties the scene.
    pub fn paint(&mut self, painter: &egui::Painter, rect: egui::Rect, camera: &OrbitCamera) {
        let proj = camera.projection(rect);
        let mut mesh = egui::Mesh::default();
        // Sky gradient.
        let i0 = mesh.vertices.len() as u32;
        mesh.colored_vertex(rect.left_top(), SKY_TOP);
        mesh.colored_vertex(rect.right_top(), SKY_TOP);
        mesh.colored_vertex(rect.right_bottom(), SKY_HORIZON);
        mesh.colored_vertex(rect.left_bottom(), SKY_HORIZON);
        mesh.add_triangle(i0, i0 + 1, i0 + 2);
        mesh.add_triangle(i0, i0 + 2, i0 + 3);
        self.paint_ground(&mut mesh, &proj, camera.target_m);
        self.paint_shadows(&mut mesh, &proj);
        // Characters, far to near.
        self.triangles.sort_unstable_by(|a, b| b.depth_m.total_cmp(&a.depth_m));
        mesh.reserve_triangles(self.triangles.len());
        mesh.reserve_vertices(3 * self.triangles.len());
        for t in &self.triangles {
            let base = mesh.vertices.len() as u32;
            for k in 0..3 {
                let (p, c) = self.vertices[(t.first_vertex + k) as usize];
                mesh.colored_vertex(p, c);
            }
            mesh.add_triangle(base, base + 1, base + 2);
        }
        painter.with_clip_rect(rect).add(egui::Shape::mesh(mesh));
        self.vertices.clear();
        self.triangles.clear();
        self.shadows.clear();
    }

    /// Number of triangles collected so far this frame (after culling).
    #[must_use]
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    fn paint_ground(&self, mesh: &mut egui::Mesh, proj: &Projection, target: Vec3) {
        const TILE_M: f32 = 1.0;
        const HALF_TILES: i32 = 14;
        let (cx, cz) = ((target.x / TILE_M).floor() as i32, (target.z / TILE_M).floor() as i32);
        for ix in cx - HALF_TILES..cx + HALF_TILES {
            for iz in cz - HALF_TILES..cz + HALF_TILES {
                let (x0, z0) = (ix as f32 * TILE_M, iz as f32 * TILE_M);
                let corners = [
                    Vec3::new(x0, 0.0, z0),
                    Vec3::new(x0 + TILE_M, 0.0, z0),
                    Vec3::new(x0 + TILE_M, 0.0, z0 + TILE_M),
                    Vec3::new(x0, 0.0, z0 + TILE_M),
                ];
                let dist = Vec3::new(x0 + 0.5 - target.x, 0.0, z0 + 0.5 - target.z).length();
                let fog = (dist / (HALF_TILES as f32 * TILE_M)).clamp(0.0, 1.0).powi(2);
                let light = if (ix + iz).rem_euclid(2) == 0 { 0.80 } else { 0.70 };
                let horizon = Rgba::from(SKY_HORIZON);
                let c = lerp(Rgba::from_rgb(light, light * 0.98, light * 0.94), horizon, fog);
                add_polygon(mesh, proj, &corners, c.into());
            }
        }
    }

    fn paint_shadows(&self, mesh: &mut egui::Mesh, proj: &Projection) {
        const SEGMENTS: usize = 16;
        for &(centre, radius, strength) in &self.shadows {
            if strength <= 0.0 {
                continue;
            }
            let ring: Vec<Vec3> = (0..SEGMENTS)
                .map(|k| {
                    let a = std::f32::consts::TAU * k as f32 / SEGMENTS as f32;
                    Vec3::new(centre.x + radius * a.cos(), 0.002, centre.z + radius * a.sin())
                })
                .collect();
            let c = Color32::from_rgba_unmultiplied(20, 25, 35, (255.0 * strength) as u8);
            add_polygon(mesh, proj, &ring, c);
        }
    }
}

/// Adds a planar convex polygon (world), clipped against the near plane, as a fan.
fn add_polygon(mesh: &mut egui::Mesh, proj: &Projection, corners_world: &[Vec3], colour: Color32) {
    let view: Vec<Vec3> = corners_world.iter().map(|&p| proj.to_view(p)).collect();
    // Sutherland–Hodgman against z = -NEAR.
    let inside = |v: Vec3| v.z <= -NEAR_M;
    let mut clipped: Vec<Vec3> = Vec::with_capacity(view.len() + 2);
    for k in 0..view.len() {
        let (a, b) = (view[k], view[(k + 1) % view.len()]);
        if inside(a) {
            clipped.push(a);
        }
        if inside(a) != inside(b) {
            let t = (-NEAR_M - a.z) / (b.z - a.z);
            clipped.push(a + (b - a) * t);
        }
    }
    if clipped.len() < 3 {
        return;
    }
    let base = mesh.vertices.len() as u32;
    for v in &clipped {
        mesh.colored_vertex(proj.view_to_screen(*v), colour);
    }
    for k in 1..clipped.len() as u32 - 1 {
        mesh.add_triangle(base, base + k, base + k + 1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Signed volume enclosed by a triangle mesh (divergence theorem): positive when wound outwards.
    fn signed_volume(mesh: &BodyMesh) -> f32 {
        mesh.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|k| mesh.positions[k as usize]);
                a.dot(b.cross(c)) / 6.0
            })
            .sum()
    }

    #[test]
    fn tessellated_shapes_are_closed_and_wound_outwards() {
        for mesh in [
            BodyMesh::capsule(0.1, 0.0),
            BodyMesh::capsule(0.05, 0.2),
            BodyMesh::cuboid(Vec3::new(0.1, 0.02, 0.05)),
        ] {
            // Divergence theorem: the signed volume of an outward-wound closed mesh is positive and
            // close to the analytic volume.
            let vol = signed_volume(&mesh);
            assert!(vol > 0.0, "inward winding: volume {vol}");
            for (t, n) in mesh.triangles.iter().zip(&mesh.face_normals) {
                let centroid = t.map(|k| mesh.positions[k as usize]).iter().sum::<Vec3>() / 3.0;
                assert!(n.dot(centroid) > 0.0, "face normal points inwards");
            }
        }
        let vol = signed_volume(&BodyMesh::capsule(0.1, 0.0));
        let exact = 4.0 / 3.0 * std::f32::consts::PI * 0.001;
        assert!((vol / exact - 1.0).abs() < 0.06, "sphere volume {vol} vs {exact}");
    }

    #[test]
    fn error_colour_runs_from_base_to_red() {
        assert_eq!(error_colour(CHARACTER_COLOUR, 0.0), CHARACTER_COLOUR);
        let red = error_colour(CHARACTER_COLOUR, 2.0);
        assert!(red.r() > 0.8 && red.g() < 0.2 && red.b() < 0.2);
    }
}
