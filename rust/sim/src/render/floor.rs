//! The background: the floor plane `z = h`, drawn per pixel by casting the pixel's ray
//! onto it, and the sky where the ray misses it.
//!
//! The ray through pixel centre `(x, y)` is `eye + t d` with `d = view.ray(x, y)` (forward
//! component 1, so `t` is the depth); it meets the plane at `t = (h - eye_z) / d_z` when
//! that is positive. There the floor shows 1 m tiles of two tones and grid lines on the
//! integer metres, lit by the light at normal +z, fading to the horizon colour with
//! distance by the factor `t² / (t² + D²)`. A grid line's coverage is the fraction of the
//! pixel footprint `t |d|² / (f |d_z|)` (the pixel's extent on the plane along the
//! steepest direction) it occupies (a box filter: at most `2 w / footprint` for a line
//! of width `w`), so far lines fade instead of aliasing.

use super::camera::View;
use super::primitive::Light;
use super::raster::Framebuffer;

/// Sky colour at the horizon (also the fog colour), 0..255.
const HORIZON: [f32; 3] = [214.0, 222.0, 232.0];
/// Sky colour straight up.
const ZENITH: [f32; 3] = [110.0, 150.0, 210.0];
/// The two tile tones and the grid lines (before lighting).
const TILE_A: [f32; 3] = [196.0, 190.0, 178.0];
const TILE_B: [f32; 3] = [172.0, 166.0, 156.0];
const LINE: [f32; 3] = [92.0, 90.0, 88.0];
/// Half width of a grid line, m.
const LINE_HALF_WIDTH: f64 = 0.01;
/// Fog distance `D`, m.
const FOG: f64 = 25.0;

/// `(floor(u), u - floor(u))` by integer conversion (no libm call; `u` within `i64`).
#[inline]
fn split(u: f64) -> (i64, f64) {
    let i = u as i64;
    let i = if (i as f64) > u { i - 1 } else { i };
    (i, u - i as f64)
}

/// Fills every pixel with the sky or, where its ray meets the floor at height `floor`
/// (if any), the floor, and sets the inverse depth (`1/t` on the floor, 0 on the sky).
pub fn draw(fb: &mut Framebuffer, view: &View, floor: Option<f64>, light: &Light) {
    let lit = light.intensity(&nalgebra::Vector3::z());
    let step = view.right / view.focal;
    for y in 0..fb.height {
        let d0 = view.ray(0.5, y as f64 + 0.5);
        for x in 0..fb.width {
            let d = d0 + x as f64 * step;
            let i = y * fb.width + x;
            let t = match floor {
                Some(h) if d.z != 0.0 => (h - view.eye.z) / d.z,
                _ => -1.0,
            };
            if t > 0.0 && t.is_finite() {
                let px = view.eye.x + t * d.x;
                let py = view.eye.y + t * d.y;
                let d2 = d.norm_squared();
                let footprint = (t * d2 / (view.focal * d.z.abs())).max(1e-6);
                let (ix, fx) = split(px);
                let (iy, fy) = split(py);
                let cover = |frac: f64| {
                    let dist = frac.min(1.0 - frac);
                    ((LINE_HALF_WIDTH + 0.5 * footprint - dist) / footprint).clamp(0.0, (2.0 * LINE_HALF_WIDTH / footprint).min(1.0))
                };
                let line = cover(fx).max(cover(fy)) as f32;
                let odd = (ix + iy) & 1 == 1;
                // Tiles fade to their mean as the footprint reaches a tile.
                let contrast = (1.0 - footprint).clamp(0.0, 1.0) as f32;
                let fog = (t * t / (t * t + FOG * FOG)) as f32;
                let mut rgb = [0u8; 3];
                for k in 0..3 {
                    let mean = 0.5 * (TILE_A[k] + TILE_B[k]);
                    let tile = mean + contrast * (if odd { TILE_B[k] } else { TILE_A[k] } - mean);
                    let base = (tile + line * (LINE[k] - tile)) * lit;
                    rgb[k] = (base + fog * (HORIZON[k] - base)) as u8;
                }
                fb.put(i, rgb);
                fb.inv_depth[i] = (1.0 / t) as f32;
            } else {
                let s = (d.z / d.norm()).clamp(0.0, 1.0) as f32;
                let mut rgb = [0u8; 3];
                for k in 0..3 {
                    rgb[k] = (HORIZON[k] + s * (ZENITH[k] - HORIZON[k])) as u8;
                }
                fb.put(i, rgb);
                fb.inv_depth[i] = 0.0;
            }
        }
    }
}
