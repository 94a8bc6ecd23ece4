//! The framebuffer (RGB bytes and an inverse-depth buffer) and its drawing primitives:
//! z-buffered Gouraud triangles in camera space (clipped at the near plane), and flat
//! overlay shapes in pixel space (triangles, thick lines, discs) drawn over everything.
//!
//! Depth is stored as `1 / Z` (`Z` the camera depth), which is affine in pixel
//! coordinates, so it is interpolated exactly with the screen-space barycentric weights;
//! a larger value is nearer and the cleared buffer holds 0 (infinitely far).

use nalgebra::Vector3;

use super::camera::View;

/// An RGB image (rows top to bottom, 3 bytes a pixel) with its inverse-depth buffer.
pub struct Framebuffer {
    pub width: usize,
    pub height: usize,
    pub color: Vec<u8>,
    pub inv_depth: Vec<f32>,
}

/// A vertex in camera coordinates with its light intensity (0..1).
#[derive(Clone, Copy, Debug)]
pub struct CamVertex {
    pub c: Vector3<f64>,
    pub shade: f32,
}

/// A vertex in pixel space: `x`, `y`, `1/Z`, intensity.
#[derive(Clone, Copy, Debug)]
struct ScreenVertex {
    x: f32,
    y: f32,
    iz: f32,
    shade: f32,
}

/// The edge function `(b - a) x (p - a)` (twice the signed area of `a, b, p`; positive when
/// `p` lies to the right of `a -> b` on the y-down screen, i.e. clockwise as seen).
#[inline]
fn edge(ax: f32, ay: f32, bx: f32, by: f32, px: f32, py: f32) -> f32 {
    (bx - ax) * (py - ay) - (by - ay) * (px - ax)
}

/// Clamped pixel bounding box `[x0, x1) x [y0, y1)` of points (pixel coordinates); `None` if empty or not finite.
fn bbox(xs: &[f32], ys: &[f32], w: usize, h: usize) -> Option<(usize, usize, usize, usize)> {
    let (mut lx, mut hx, mut ly, mut hy) = (f32::INFINITY, f32::NEG_INFINITY, f32::INFINITY, f32::NEG_INFINITY);
    for (&x, &y) in xs.iter().zip(ys) {
        if !(x.is_finite() && y.is_finite()) {
            return None;
        }
        lx = lx.min(x);
        hx = hx.max(x);
        ly = ly.min(y);
        hy = hy.max(y);
    }
    let x0 = (lx - 0.5).ceil().max(0.0) as usize;
    let y0 = (ly - 0.5).ceil().max(0.0) as usize;
    let x1 = ((hx - 0.5).floor() + 1.0).clamp(0.0, w as f32) as usize;
    let y1 = ((hy - 0.5).floor() + 1.0).clamp(0.0, h as f32) as usize;
    (x0 < x1 && y0 < y1).then_some((x0, x1, y0, y1))
}

impl Framebuffer {
    /// A `width` x `height` framebuffer (black, infinitely far).
    pub fn new(width: usize, height: usize) -> Framebuffer {
        Framebuffer { width, height, color: vec![0; 3 * width * height], inv_depth: vec![0.0; width * height] }
    }

    /// Writes `rgb` at pixel index `i` (row-major).
    #[inline]
    pub fn put(&mut self, i: usize, rgb: [u8; 3]) {
        self.color[3 * i..3 * i + 3].copy_from_slice(&rgb);
    }

    /// Draws the camera-space triangle `v` with base colour `rgb` (0..255 per channel) scaled by
    /// the interpolated intensity: clipped against the plane `Z = near` (Sutherland-Hodgman,
    /// giving one or two triangles), projected, culled when seen from the back (clockwise in
    /// camera view = counter-clockwise on the y-down screen), depth-tested. Returns the number
    /// of triangles rasterized (0 to 2).
    pub fn triangle(&mut self, view: &View, near: f64, v: &[CamVertex; 3], rgb: [f32; 3]) -> usize {
        let inside = |p: &CamVertex| p.c.z >= near;
        let n_in = v.iter().filter(|p| inside(p)).count();
        if n_in == 0 {
            return 0;
        }
        let mut poly = [v[0]; 4];
        let mut n = 0;
        if n_in == 3 {
            poly[..3].copy_from_slice(v);
            n = 3;
        } else {
            for k in 0..3 {
                let (a, b) = (&v[k], &v[(k + 1) % 3]);
                if inside(a) {
                    poly[n] = *a;
                    n += 1;
                }
                if inside(a) != inside(b) {
                    let s = (near - a.c.z) / (b.c.z - a.c.z);
                    poly[n] = CamVertex { c: a.c + s * (b.c - a.c), shade: a.shade + s as f32 * (b.shade - a.shade) };
                    n += 1;
                }
            }
        }
        let mut s = [ScreenVertex { x: 0.0, y: 0.0, iz: 0.0, shade: 0.0 }; 4];
        for k in 0..n {
            let p = view.camera_to_pixel(&poly[k].c);
            s[k] = ScreenVertex { x: p[0] as f32, y: p[1] as f32, iz: (1.0 / p[2]) as f32, shade: poly[k].shade };
        }
        let mut drawn = 0;
        for k in 1..n - 1 {
            drawn += self.fill(&[s[0], s[k], s[k + 1]], rgb) as usize;
        }
        drawn
    }

    /// Rasterizes one screen triangle with depth test and Gouraud intensity; `false` if culled.
    fn fill(&mut self, v: &[ScreenVertex; 3], rgb: [f32; 3]) -> bool {
        let area = edge(v[0].x, v[0].y, v[1].x, v[1].y, v[2].x, v[2].y);
        // Front faces are counter-clockwise in the camera's y-up view: negative area here.
        if !(area < 0.0) {
            return false;
        }
        let (a, b, c) = (v[0], v[2], v[1]);
        let area = -area;
        let Some((x0, x1, y0, y1)) = bbox(&[a.x, b.x, c.x], &[a.y, b.y, c.y], self.width, self.height) else {
            return false;
        };
        let inv = 1.0 / area;
        // Barycentric weights of a, b, c at p: edge(b, c, p), edge(c, a, p), edge(a, b, p), over the area.
        let (dwa_dx, dwb_dx, dwc_dx) = (-(c.y - b.y) * inv, -(a.y - c.y) * inv, -(b.y - a.y) * inv);
        let diz_dx = dwa_dx * a.iz + dwb_dx * b.iz + dwc_dx * c.iz;
        let dsh_dx = dwa_dx * a.shade + dwb_dx * b.shade + dwc_dx * c.shade;
        for y in y0..y1 {
            let py = y as f32 + 0.5;
            let px = x0 as f32 + 0.5;
            let mut wa = edge(b.x, b.y, c.x, c.y, px, py) * inv;
            let mut wb = edge(c.x, c.y, a.x, a.y, px, py) * inv;
            let mut wc = edge(a.x, a.y, b.x, b.y, px, py) * inv;
            let mut iz = wa * a.iz + wb * b.iz + wc * c.iz;
            let mut sh = wa * a.shade + wb * b.shade + wc * c.shade;
            let row = y * self.width;
            for x in x0..x1 {
                if wa >= 0.0 && wb >= 0.0 && wc >= 0.0 {
                    let i = row + x;
                    if iz > self.inv_depth[i] {
                        self.inv_depth[i] = iz;
                        let k = sh.clamp(0.0, 1.0);
                        self.put(i, [(rgb[0] * k) as u8, (rgb[1] * k) as u8, (rgb[2] * k) as u8]);
                    }
                }
                wa += dwa_dx;
                wb += dwb_dx;
                wc += dwc_dx;
                iz += diz_dx;
                sh += dsh_dx;
            }
        }
        true
    }

    /// Fills the pixel-space triangle `(a, b, c)` (either orientation) with `rgb`, no depth test.
    pub fn flat_triangle(&mut self, a: [f64; 2], b: [f64; 2], c: [f64; 2], rgb: [u8; 3]) {
        let (mut a, mut b, c) = ([a[0] as f32, a[1] as f32], [b[0] as f32, b[1] as f32], [c[0] as f32, c[1] as f32]);
        let mut area = edge(a[0], a[1], b[0], b[1], c[0], c[1]);
        if area < 0.0 {
            std::mem::swap(&mut a, &mut b);
            area = -area;
        }
        if !(area > 0.0) {
            return;
        }
        let Some((x0, x1, y0, y1)) = bbox(&[a[0], b[0], c[0]], &[a[1], b[1], c[1]], self.width, self.height) else {
            return;
        };
        for y in y0..y1 {
            let py = y as f32 + 0.5;
            for x in x0..x1 {
                let px = x as f32 + 0.5;
                if edge(a[0], a[1], b[0], b[1], px, py) >= 0.0
                    && edge(b[0], b[1], c[0], c[1], px, py) >= 0.0
                    && edge(c[0], c[1], a[0], a[1], px, py) >= 0.0
                {
                    self.put(y * self.width + x, rgb);
                }
            }
        }
    }

    /// A pixel-space line from `a` to `b`, `width` pixels thick (a quad), no depth test.
    pub fn flat_line(&mut self, a: [f64; 2], b: [f64; 2], width: f64, rgb: [u8; 3]) {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len = (dx * dx + dy * dy).sqrt();
        if !(len > 1e-9) {
            return self.disc(a, 0.5 * width, rgb);
        }
        let (nx, ny) = (-dy / len * 0.5 * width, dx / len * 0.5 * width);
        let p = [[a[0] + nx, a[1] + ny], [b[0] + nx, b[1] + ny], [b[0] - nx, b[1] - ny], [a[0] - nx, a[1] - ny]];
        self.flat_triangle(p[0], p[1], p[2], rgb);
        self.flat_triangle(p[0], p[2], p[3], rgb);
    }

    /// A filled disc of `radius` pixels centred at `c`, no depth test.
    pub fn disc(&mut self, c: [f64; 2], radius: f64, rgb: [u8; 3]) {
        let r = radius as f32;
        let (cx, cy) = (c[0] as f32, c[1] as f32);
        let Some((x0, x1, y0, y1)) = bbox(&[cx - r, cx + r], &[cy - r, cy + r], self.width, self.height) else {
            return;
        };
        for y in y0..y1 {
            let dy = y as f32 + 0.5 - cy;
            for x in x0..x1 {
                let dx = x as f32 + 0.5 - cx;
                if dx * dx + dy * dy <= r * r {
                    self.put(y * self.width + x, rgb);
                }
            }
        }
    }

    /// The world segment `a -> b` clipped at the near plane, in pixel coordinates; `None` if
    /// it lies wholly behind the near plane.
    pub fn project_segment(view: &View, near: f64, a: &Vector3<f64>, b: &Vector3<f64>) -> Option<([f64; 2], [f64; 2])> {
        let (mut ca, mut cb) = (view.to_camera(a), view.to_camera(b));
        if ca.z < near && cb.z < near {
            return None;
        }
        if ca.z < near {
            ca += (near - ca.z) / (cb.z - ca.z) * (cb - ca);
        } else if cb.z < near {
            cb += (near - cb.z) / (ca.z - cb.z) * (ca - cb);
        }
        let (pa, pb) = (view.camera_to_pixel(&ca), view.camera_to_pixel(&cb));
        Some(([pa[0], pa[1]], [pb[0], pb[1]]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn view() -> View {
        View::look_at(Vector3::new(0.0, 0.0, 0.0), Vector3::new(1.0, 0.0, 0.0), 90.0, 40, 40).unwrap()
    }

    /// A front-facing triangle in view is drawn, its back face is culled, the nearer of two
    /// overlapping ones wins the depth test, and one crossing the near plane is clipped.
    #[test]
    fn triangles_depth_cull_clip() {
        let v = view();
        let mut fb = Framebuffer::new(40, 40);
        // Camera coordinates: X right, Y up, Z depth. Counter-clockwise seen from the eye.
        let tri = |z: f64, s: f32| {
            [
                CamVertex { c: Vector3::new(-1.0, -1.0, z), shade: s },
                CamVertex { c: Vector3::new(1.0, -1.0, z), shade: s },
                CamVertex { c: Vector3::new(0.0, 1.0, z), shade: s },
            ]
        };
        let back = { let t = tri(2.0, 1.0); [t[0], t[2], t[1]] };
        assert_eq!(fb.triangle(&v, 0.1, &back, [200.0, 0.0, 0.0]), 0);
        assert!(fb.color.iter().all(|&c| c == 0));
        assert_eq!(fb.triangle(&v, 0.1, &tri(3.0, 1.0), [0.0, 200.0, 0.0]), 1);
        assert_eq!(fb.triangle(&v, 0.1, &tri(2.0, 0.5), [200.0, 0.0, 0.0]), 1);
        assert_eq!(fb.triangle(&v, 0.1, &tri(4.0, 1.0), [0.0, 0.0, 200.0]), 1);
        let centre = 20 * 40 + 20;
        assert_eq!(&fb.color[3 * centre..3 * centre + 3], &[100, 0, 0]);
        assert!((fb.inv_depth[centre] - 0.5).abs() < 1e-6);
        // Crossing the near plane: a quad remains, two triangles.
        let cross = [
            CamVertex { c: Vector3::new(-1.0, -1.0, -1.0), shade: 1.0 },
            CamVertex { c: Vector3::new(1.0, -1.0, 3.0), shade: 1.0 },
            CamVertex { c: Vector3::new(0.0, 1.0, 3.0), shade: 1.0 },
        ];
        assert_eq!(fb.triangle(&v, 0.1, &cross, [50.0, 50.0, 50.0]), 2);
    }
}
