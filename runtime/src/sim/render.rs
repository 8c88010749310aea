//! Images for people: the scene ray cast with parry (through rapier's query pipeline),
//! Lambert-shaded with a per-category colour, written as PNG.
//!
//! Two cameras, after LIBERO's: `agentview` (in front of the table, looking back at the
//! arm) and `topdown` (above the workspace). Rendering reads the world; it never changes it.

use crate::sim::geometry::V3;
use crate::sim::{conv, owner_of, Owner, World};
use nsvla_compiler::diag::{Code, Diagnostic};
use rapier3d::prelude::*;
use std::path::Path;

/// An RGB image, row-major, 8 bits per channel.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub data: Vec<u8>,
}

impl Image {
    pub fn new(width: u32, height: u32) -> Image {
        Image {
            width,
            height,
            data: vec![0; (width * height * 3) as usize],
        }
    }
    pub fn put(&mut self, x: u32, y: u32, rgb: [u8; 3]) {
        if x < self.width && y < self.height {
            let i = ((y * self.width + x) * 3) as usize;
            self.data[i..i + 3].copy_from_slice(&rgb);
        }
    }
    pub fn get(&self, x: u32, y: u32) -> [u8; 3] {
        let i = ((y * self.width + x) * 3) as usize;
        [self.data[i], self.data[i + 1], self.data[i + 2]]
    }
    /// Encode as PNG.
    pub fn png(&self) -> Result<Vec<u8>, String> {
        let mut out = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut out, self.width, self.height);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            let mut w = enc.write_header().map_err(|e| e.to_string())?;
            w.write_image_data(&self.data).map_err(|e| e.to_string())?;
        }
        Ok(out)
    }
    /// Write as PNG, atomically (temporary file, then rename).
    pub fn save(&self, path: &Path) -> Result<(), Diagnostic> {
        let bytes = self.png().map_err(|e| {
            Diagnostic::new(
                Code::IoWrite,
                format!("cannot encode `{}`: {e}", path.display()),
            )
        })?;
        crate::files::write_atomic(path, &bytes)
    }
}

/// A pinhole camera.
#[derive(Clone, Copy, Debug)]
pub struct Camera {
    pub eye: V3,
    pub target: V3,
    pub up: V3,
    /// Vertical field of view (rad).
    pub fovy: f64,
}

impl Camera {
    /// LIBERO-like front view: in front of the workspace, looking back at the arm.
    pub fn agentview(world: &World) -> Camera {
        let s = &world.arena_spec;
        let c = V3::new(s.workspace[0], s.workspace[1], s.surface_z);
        Camera {
            eye: c + V3::new(0.95, 0.0, 0.75),
            target: c + V3::new(-0.15, 0.0, 0.02),
            up: V3::z(),
            fovy: 50f64.to_radians(),
        }
    }
    /// Straight down onto the workspace (image up = world -x, toward the arm... the arm is at
    /// the top of the image).
    pub fn topdown(world: &World) -> Camera {
        let s = &world.arena_spec;
        let c = V3::new(s.workspace[0] - 0.1, s.workspace[1], s.surface_z);
        Camera {
            eye: c + V3::new(0.0, 0.0, 1.4),
            target: c,
            up: -V3::x(),
            fovy: 40f64.to_radians(),
        }
    }
}

fn shade(color: [f32; 3], normal: &V3, dir: &V3) -> [u8; 3] {
    let light = V3::new(0.4, 0.25, 1.0).normalize();
    let n = if normal.dot(dir) > 0.0 {
        -normal
    } else {
        *normal
    };
    let lambert = n.dot(&light).max(0.0);
    let k = 0.35 + 0.65 * lambert;
    let to8 = |c: f32| ((c as f64 * k).clamp(0.0, 1.0).powf(1.0 / 2.2) * 255.0) as u8;
    [to8(color[0]), to8(color[1]), to8(color[2])]
}

/// Render the world from `camera` at `width` x `height`.
pub fn render(world: &World, camera: &Camera, width: u32, height: u32) -> Image {
    let mut img = Image::new(width, height);
    let fwd = (camera.target - camera.eye).normalize();
    let right = fwd.cross(&camera.up).normalize();
    let up = right.cross(&fwd);
    let th = (camera.fovy / 2.0).tan();
    let aspect = width as f64 / height as f64;
    let qp = world.pw_query();
    for y in 0..height {
        for x in 0..width {
            let u = ((x as f64 + 0.5) / width as f64 * 2.0 - 1.0) * th * aspect;
            let v = (1.0 - (y as f64 + 0.5) / height as f64 * 2.0) * th;
            let dir = (fwd + right * u + up * v).normalize();
            let ray = Ray::new(conv::v(&camera.eye), conv::v(&dir));
            let rgb = match qp.cast_ray_and_get_normal(&ray, 10.0, true) {
                Some((h, hit)) => {
                    let color = world
                        .colliders()
                        .get(h)
                        .map(|c| match owner_of(c.user_data) {
                            (Owner::Arm, sub) if sub >= 8 => [0.25, 0.25, 0.27],
                            (Owner::Arm, _) => [0.85, 0.85, 0.87],
                            (Owner::Entity(i), sub) => {
                                let base = world.entities[i].color;
                                if sub > 0 {
                                    [base[0] * 0.85, base[1] * 0.85, base[2] * 0.85]
                                } else {
                                    base
                                }
                            }
                        })
                        .unwrap_or([1.0, 0.0, 1.0]);
                    shade(color, &conv::v64(hit.normal), &dir)
                }
                None => {
                    let t = (0.5 + 0.5 * dir.z).clamp(0.0, 1.0);
                    [
                        (200.0 + 40.0 * t) as u8,
                        (205.0 + 40.0 * t) as u8,
                        (215.0 + 35.0 * t) as u8,
                    ]
                }
            };
            img.put(x, y, rgb);
        }
    }
    img
}

/// Tile images into a grid with `cols` columns (a contact sheet), 2-pixel gutters.
pub fn contact_sheet(frames: &[Image], cols: usize) -> Image {
    if frames.is_empty() {
        return Image::new(1, 1);
    }
    let cols = cols.max(1).min(frames.len());
    let rows = frames.len().div_ceil(cols);
    let (fw, fh) = (frames[0].width, frames[0].height);
    let g = 2;
    let mut out = Image::new(cols as u32 * (fw + g) + g, rows as u32 * (fh + g) + g);
    out.data.fill(255);
    for (k, f) in frames.iter().enumerate() {
        let (cx, cy) = ((k % cols) as u32, (k / cols) as u32);
        let (ox, oy) = (g + cx * (fw + g), g + cy * (fh + g));
        for y in 0..f.height.min(fh) {
            for x in 0..f.width.min(fw) {
                out.put(ox + x, oy + y, f.get(x, y));
            }
        }
    }
    out
}

impl World {
    /// The query pipeline over the current broad phase (valid after any physics step).
    pub(crate) fn pw_query(&self) -> QueryPipeline<'_> {
        self.pw.query_pipeline()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn png_round_trip_header() {
        let mut img = Image::new(4, 3);
        img.put(1, 1, [255, 0, 0]);
        let bytes = img.png().unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        let sheet = contact_sheet(&[img.clone(), img.clone(), img], 2);
        assert_eq!(sheet.width, 2 * (4 + 2) + 2);
        assert_eq!(sheet.height, 2 * (3 + 2) + 2);
    }
}
