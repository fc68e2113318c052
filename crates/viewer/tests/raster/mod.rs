//! A CPU rasteriser for egui's tessellated output, so that the headless tests need no GPU stack.
//!
//! The viewer draws everything (sky, ground, the character's shaded and depth-sorted meshes, the
//! panels and their text) as egui meshes: triangles with per-vertex premultiplied sRGBA colours and
//! texture coordinates into egui's textures (the font atlas and images). The window's glow renderer
//! draws those triangles on the GPU; this draws the same triangles here, the way egui's own
//! renderers do for a non-sRGB target:
//! - a pixel belongs to a triangle when its centre `(x + ½, y + ½)` is inside it, with the top-left
//!   rule on edges, so triangles sharing an edge cover each pixel once;
//! - colour and texture coordinates are interpolated with the barycentric weights (screen space,
//!   no perspective: egui meshes are 2D);
//! - a fragment is the vertex colour times the texel (bilinear or nearest, as the texture's
//!   options say; coordinates clamped to the edge), both premultiplied sRGB in 0–255;
//! - blending is premultiplied source-over, `dst = src + dst·(1 − src_a)`, onto a transparent
//!   image, inside each primitive's clip rectangle.
//!
//! What it leaves out: paint callbacks (the viewer has none) and egui's sRGB-linear colour maths in
//! the texture sampling (the font atlas is white with alpha, so the difference is at glyph edges).
use std::collections::HashMap;

use egui::epaint::{ClippedPrimitive, ImageData, Primitive, TextureId, Vertex};
use egui::{Color32, TextureFilter, TexturesDelta};
use egui_kittest::TestRenderer;

/// One texture, row by row from the top.
pub struct Texture {
    size: [usize; 2],
    pixels: Vec<Color32>,
    filter: TextureFilter,
}

impl Texture {
    /// One opaque white texel: fragments take the vertex colour.
    pub fn white() -> Texture {
        Texture {
            size: [1, 1],
            pixels: vec![Color32::WHITE],
            filter: TextureFilter::Nearest,
        }
    }
}

/// Renders [`egui_kittest::Harness`] frames on the CPU; see the module doc.
#[derive(Default)]
pub struct SoftwareRenderer {
    textures: HashMap<TextureId, Texture>,
}

impl TestRenderer for SoftwareRenderer {
    fn handle_delta(&mut self, delta: &mut TexturesDelta) {
        for (id, deltas) in delta.set.drain() {
            for d in deltas {
                let ImageData::Color(image) = &d.image;
                let [w, h] = image.size;
                match d.pos {
                    None => {
                        self.textures.insert(
                            id,
                            Texture {
                                size: image.size,
                                pixels: image.pixels.clone(),
                                filter: d.options.magnification,
                            },
                        );
                    }
                    Some([x0, y0]) => {
                        let t = self
                            .textures
                            .get_mut(&id)
                            .unwrap_or_else(|| panic!("patch for texture {id:?} before it was set"));
                        assert!(
                            x0 + w <= t.size[0] && y0 + h <= t.size[1],
                            "patch {w}×{h} at ({x0}, {y0}) outside texture {:?}",
                            t.size
                        );
                        for y in 0..h {
                            let row = (y0 + y) * t.size[0] + x0;
                            t.pixels[row..row + w].copy_from_slice(&image.pixels[y * w..(y + 1) * w]);
                        }
                    }
                }
            }
        }
        for id in delta.free.drain() {
            self.textures.remove(&id);
        }
    }

    fn render(&mut self, ctx: &egui::Context, output: &egui::FullOutput) -> Result<image::RgbaImage, String> {
        let ppp = ctx.pixels_per_point();
        let size = ctx.content_rect().size() * ppp;
        let (w, h) = (size.x.round() as usize, size.y.round() as usize);
        let mut target = vec![[0.0_f32; 4]; w * h];
        for ClippedPrimitive { clip_rect, primitive } in ctx.tessellate(output.shapes.clone(), ppp) {
            let Primitive::Mesh(mesh) = primitive else {
                return Err("paint callbacks are not supported by the software renderer".into());
            };
            let texture = self
                .textures
                .get(&mesh.texture_id)
                .ok_or_else(|| format!("mesh uses texture {:?}, never set", mesh.texture_id))?;
            // Clip rectangle in whole pixels, as a GPU scissor.
            let clip = [
                (clip_rect.min.x * ppp).round().clamp(0.0, w as f32) as usize,
                (clip_rect.min.y * ppp).round().clamp(0.0, h as f32) as usize,
                (clip_rect.max.x * ppp).round().clamp(0.0, w as f32) as usize,
                (clip_rect.max.y * ppp).round().clamp(0.0, h as f32) as usize,
            ];
            for tri in mesh.indices.chunks_exact(3) {
                let v = [tri[0], tri[1], tri[2]].map(|i| &mesh.vertices[i as usize]);
                draw_triangle(&mut target, w, clip, ppp, v, texture);
            }
        }
        let mut image = image::RgbaImage::new(w as u32, h as u32);
        for (p, c) in image.pixels_mut().zip(&target) {
            p.0 = c.map(|x| (x * 255.0).round().clamp(0.0, 255.0) as u8);
        }
        Ok(image)
    }
}

/// Rasterises one triangle into `target` (premultiplied RGBA in 0–1, `width` pixels a row), inside
/// the pixel rectangle `clip` = `[x0, y0, x1, y1)`.
pub fn draw_triangle(
    target: &mut [[f32; 4]],
    width: usize,
    clip: [usize; 4],
    ppp: f32,
    v: [&Vertex; 3],
    texture: &Texture,
) {
    let p = v.map(|v| [v.pos.x * ppp, v.pos.y * ppp]);
    // Edge function of edge a→b at point c: twice the signed area of (a, b, c).
    let edge = |a: [f32; 2], b: [f32; 2], c: [f32; 2]| (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
    let area = edge(p[0], p[1], p[2]);
    if area == 0.0 || !area.is_finite() {
        return;
    }
    // egui's winding is not consistent: orient every triangle the same way (positive area in
    // y-down screen coordinates).
    let (p, v) = if area < 0.0 {
        ([p[0], p[2], p[1]], [v[0], v[2], v[1]])
    } else {
        (p, v)
    };
    let area = area.abs();
    // Top-left rule: a pixel centre exactly on an edge belongs to the triangle only if the edge
    // is a top edge (horizontal, the triangle below it) or a left edge. With this orientation
    // (interior where every edge function is positive, y down) a top edge runs towards +x and a
    // left edge towards −y.
    let owns_ties = |a: [f32; 2], b: [f32; 2]| {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        (dy == 0.0 && dx > 0.0) || dy < 0.0
    };
    let edges = [(1, 2), (2, 0), (0, 1)]; // edge opposite vertex 0, 1, 2
    let ties = edges.map(|(a, b)| owns_ties(p[a], p[b]));
    // Bounding box of the triangle's pixels, inside the clip rectangle.
    let bounds = egui::Rect::from_points(&p.map(|q| egui::pos2(q[0], q[1])));
    let min_x = bounds.min.x.floor().max(clip[0] as f32) as usize;
    let max_x = bounds.max.x.ceil().min(clip[2] as f32) as usize;
    let min_y = bounds.min.y.floor().max(clip[1] as f32) as usize;
    let max_y = bounds.max.y.ceil().min(clip[3] as f32) as usize;
    let colours = v.map(|v| v.color.to_array().map(|c| f32::from(c) / 255.0));
    for y in min_y..max_y {
        for x in min_x..max_x {
            let c = [x as f32 + 0.5, y as f32 + 0.5];
            let mut b = [0.0_f32; 3];
            let mut inside = true;
            for (k, &(i, j)) in edges.iter().enumerate() {
                let e = edge(p[i], p[j], c);
                inside &= e > 0.0 || (e == 0.0 && ties[k]);
                b[k] = e / area;
            }
            if !inside {
                continue;
            }
            let uv = v[0].uv.to_vec2() * b[0] + v[1].uv.to_vec2() * b[1] + v[2].uv.to_vec2() * b[2];
            let texel = sample(texture, [uv.x, uv.y]);
            let dst = &mut target[y * width + x];
            let mut src = [0.0_f32; 4];
            for ch in 0..4 {
                let vc = b[0] * colours[0][ch] + b[1] * colours[1][ch] + b[2] * colours[2][ch];
                src[ch] = vc * texel[ch];
            }
            let keep = 1.0 - src[3];
            for ch in 0..4 {
                dst[ch] = src[ch] + dst[ch] * keep;
            }
        }
    }
}

/// The texel at normalised coordinates `uv` (premultiplied RGBA in 0–1), clamped to the edge.
fn sample(t: &Texture, uv: [f32; 2]) -> [f32; 4] {
    let [w, h] = t.size;
    let texel = |x: isize, y: isize| {
        // Not `x.clamp(0, w as isize - 1) as usize`: with that clamp inlined into the pixel loop,
        // rustc 1.95 at `-C target-cpu=native` on an AVX-512 Xeon (Ice Lake, 2026-12-22) built a
        // loop whose fragments came out at 0.44× their colour and alpha (the viewer's three
        // render tests failed; the same code was right with `sample` not inlined, and on AVX2).
        let x = (x.max(0) as usize).min(w - 1);
        let y = (y.max(0) as usize).min(h - 1);
        t.pixels[y * w + x].to_array().map(|c| f32::from(c) / 255.0)
    };
    let (fx, fy) = (uv[0] * w as f32 - 0.5, uv[1] * h as f32 - 0.5);
    match t.filter {
        TextureFilter::Nearest => texel(fx.round() as isize, fy.round() as isize),
        TextureFilter::Linear => {
            let (x0, y0) = (fx.floor(), fy.floor());
            let (ax, ay) = (fx - x0, fy - y0);
            let (x0, y0) = (x0 as isize, y0 as isize);
            let [a, b, c, d] = [
                texel(x0, y0),
                texel(x0 + 1, y0),
                texel(x0, y0 + 1),
                texel(x0 + 1, y0 + 1),
            ];
            std::array::from_fn(|ch| {
                (a[ch] * (1.0 - ax) + b[ch] * ax) * (1.0 - ay) + (c[ch] * (1.0 - ax) + d[ch] * ax) * ay
            })
        }
    }
}
