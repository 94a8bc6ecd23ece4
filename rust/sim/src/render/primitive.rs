//! Triangles of the collision primitives (boxes, cylinders, capsules, spheres) in world
//! coordinates, each vertex lit by one directional light (Lambert plus ambient):
//! `I = ambient + diffuse * max(0, n · l)`, `n` the outward unit normal, `l` the unit
//! direction towards the light.
//!
//! Round shapes are surfaces of revolution about their local z axis: a profile of rings
//! `(z, radius, normal)` swept over `segments` angles, consecutive rings joined by quads
//! (two triangles); zero-area triangles (at the poles, between coincident rings) are
//! dropped. Every triangle is wound counter-clockwise seen from outside, decided from
//! its vertex normals, so the rasterizer can cull back faces.

use contactgym_dynamics::spatial::Se3;
use nalgebra::Vector3;

/// A world-space triangle with its vertex intensities and base colour (0..255 per channel).
#[derive(Clone, Copy, Debug)]
pub struct Tri {
    pub p: [Vector3<f64>; 3],
    pub shade: [f32; 3],
    pub rgb: [f32; 3],
}

/// One directional light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    /// Unit direction towards the light (world).
    pub dir: Vector3<f64>,
    pub ambient: f64,
    pub diffuse: f64,
}

impl Default for Light {
    /// From above, in front of and to the left of a robot facing +x: `l ∝ (0.4, 0.3, 1)`,
    /// ambient 0.35, diffuse 0.65 (a surface facing the light gets intensity 1).
    fn default() -> Self {
        Light { dir: Vector3::new(0.4, 0.3, 1.0).normalize(), ambient: 0.35, diffuse: 0.65 }
    }
}

impl Light {
    /// `ambient + diffuse * max(0, n · l)` for the unit normal `n`.
    #[inline]
    pub fn intensity(&self, n: &Vector3<f64>) -> f32 {
        (self.ambient + self.diffuse * n.dot(&self.dir).max(0.0)) as f32
    }
}

/// A ring of a surface of revolution: height `z`, radius `r`, and the profile normal
/// `(nr, nz)` (radial and axial components).
#[derive(Clone, Copy, Debug, Default)]
struct Ring {
    z: f64,
    r: f64,
    nr: f64,
    nz: f64,
}

/// Most rings of a profile: two hemispheres of `MAX_LAT` steps plus the poles.
const MAX_LAT: usize = 8;

/// Turns primitives into lit world triangles; holds the sine/cosine table of the sweep.
#[derive(Clone, Debug)]
pub struct Tessellator {
    /// `(cos θ_j, sin θ_j)`, `θ_j = 2π j / segments`, `j = 0..=segments` (the last equals the first).
    ring: Vec<(f64, f64)>,
    /// Latitude steps of a hemisphere (1..=MAX_LAT).
    lat: usize,
    pub light: Light,
}

impl Tessellator {
    /// `segments` angles around round shapes (at least 3), `lat` latitude steps per
    /// hemisphere (clamped to 1..=8).
    pub fn new(segments: usize, lat: usize, light: Light) -> Tessellator {
        let n = segments.max(3);
        let ring = (0..=n)
            .map(|j| {
                let t = std::f64::consts::TAU * (j % n) as f64 / n as f64;
                (t.cos(), t.sin())
            })
            .collect();
        Tessellator { ring, lat: lat.clamp(1, MAX_LAT), light }
    }

    /// Appends the triangle `p` lit at its vertex normals `n`, wound so that its geometric
    /// normal agrees with the sum of `n`; zero-area triangles are dropped.
    fn push(&self, out: &mut Vec<Tri>, p: [Vector3<f64>; 3], n: [Vector3<f64>; 3], rgb: [f32; 3]) {
        let face = (p[1] - p[0]).cross(&(p[2] - p[0]));
        if !(face.norm_squared() > 1e-24) {
            return;
        }
        let s = [self.light.intensity(&n[0]), self.light.intensity(&n[1]), self.light.intensity(&n[2])];
        if face.dot(&(n[0] + n[1] + n[2])) >= 0.0 {
            out.push(Tri { p, shade: s, rgb });
        } else {
            out.push(Tri { p: [p[0], p[2], p[1]], shade: [s[0], s[2], s[1]], rgb });
        }
    }

    /// The box of half extents `half` centred at `pose` (12 triangles, flat faces).
    pub fn cuboid(&self, out: &mut Vec<Tri>, pose: &Se3, half: &Vector3<f64>, rgb: [f32; 3]) {
        for k in 0..3 {
            let (u, v) = ((k + 1) % 3, (k + 2) % 3);
            for s in [-1.0, 1.0] {
                let n = s * pose.rot.column(k).into_owned();
                let corner = |a: f64, b: f64| {
                    let mut l = Vector3::zeros();
                    l[k] = s * half[k];
                    l[u] = a * half[u];
                    l[v] = b * half[v];
                    pose.rot * l + pose.trans
                };
                let c = [corner(-1.0, -1.0), corner(1.0, -1.0), corner(1.0, 1.0), corner(-1.0, 1.0)];
                self.push(out, [c[0], c[1], c[2]], [n; 3], rgb);
                self.push(out, [c[0], c[2], c[3]], [n; 3], rgb);
            }
        }
    }

    /// The closed cylinder of `radius` along the local z axis of `pose`, from `-half_length`
    /// to `half_length` (flat caps, smooth side).
    pub fn cylinder(&self, out: &mut Vec<Tri>, pose: &Se3, radius: f64, half_length: f64, rgb: [f32; 3]) {
        let (h, r) = (half_length, radius);
        let profile = [
            Ring { z: -h, r: 0.0, nr: 0.0, nz: -1.0 },
            Ring { z: -h, r, nr: 0.0, nz: -1.0 },
            Ring { z: -h, r, nr: 1.0, nz: 0.0 },
            Ring { z: h, r, nr: 1.0, nz: 0.0 },
            Ring { z: h, r, nr: 0.0, nz: 1.0 },
            Ring { z: h, r: 0.0, nr: 0.0, nz: 1.0 },
        ];
        self.revolution(out, pose, &profile, rgb);
    }

    /// The capsule of `radius` whose segment runs along the local z axis of `pose` from
    /// `-half_length` to `half_length` (a sphere when `half_length = 0`).
    pub fn capsule(&self, out: &mut Vec<Tri>, pose: &Se3, radius: f64, half_length: f64, rgb: [f32; 3]) {
        let mut profile = [Ring::default(); 2 * MAX_LAT + 2];
        let mut n = 0;
        let step = std::f64::consts::FRAC_PI_2 / self.lat as f64;
        for (sign, centre) in [(-1.0, -half_length), (1.0, half_length)] {
            for k in 0..=self.lat {
                // Bottom: from the pole (-90°) up to the equator; top: from the equator up.
                let phi = if sign < 0.0 { -std::f64::consts::FRAC_PI_2 + k as f64 * step } else { k as f64 * step };
                let (s, c) = phi.sin_cos();
                let pole = (sign < 0.0 && k == 0) || (sign > 0.0 && k == self.lat);
                let c = if pole { 0.0 } else { c };
                profile[n] = Ring { z: centre + radius * s, r: radius * c, nr: c, nz: s };
                n += 1;
            }
        }
        self.revolution(out, pose, &profile[..n], rgb);
    }

    /// Sweeps `profile` (rings from bottom to top) about the local z axis of `pose`.
    fn revolution(&self, out: &mut Vec<Tri>, pose: &Se3, profile: &[Ring], rgb: [f32; 3]) {
        let rot = &pose.rot;
        let vertex = |g: &Ring, (c, s): (f64, f64)| {
            let p = rot * Vector3::new(g.r * c, g.r * s, g.z) + pose.trans;
            let n = rot * Vector3::new(g.nr * c, g.nr * s, g.nz);
            (p, n)
        };
        for w in profile.windows(2) {
            let (a, b) = (&w[0], &w[1]);
            if a.z == b.z && a.r == b.r {
                continue;
            }
            for j in 0..self.ring.len() - 1 {
                let (t0, t1) = (self.ring[j], self.ring[j + 1]);
                let (a0, na0) = vertex(a, t0);
                let (a1, na1) = vertex(a, t1);
                let (b0, nb0) = vertex(b, t0);
                let (b1, nb1) = vertex(b, t1);
                if a.r > 0.0 {
                    self.push(out, [a0, a1, b1], [na0, na1, nb1], rgb);
                }
                if b.r > 0.0 {
                    self.push(out, [a0, b1, b0], [na0, nb1, nb0], rgb);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Closed, outward-wound surfaces: the sum of the triangles' area vectors vanishes and
    /// the signed volume (divergence theorem, `Σ (p0 · (p1 - p0) x (p2 - p0)) / 6`) equals
    /// the solid's volume, up to the polygonal approximation.
    #[test]
    fn primitives_are_closed_and_outward() {
        let t = Tessellator::new(32, 8, Light::default());
        let pose = Se3::new(contactgym_dynamics::spatial::rpy_to_rot(0.3, -0.2, 1.0), Vector3::new(0.5, -1.0, 2.0));
        let volume = |tris: &[Tri]| {
            let mut area = Vector3::zeros();
            let mut vol = 0.0;
            for tr in tris {
                let f = (tr.p[1] - tr.p[0]).cross(&(tr.p[2] - tr.p[0]));
                area += f;
                vol += (tr.p[0] - pose.trans).dot(&f) / 6.0;
            }
            (area.norm(), vol)
        };
        let mut out = Vec::new();
        t.cuboid(&mut out, &pose, &Vector3::new(0.1, 0.2, 0.3), [1.0; 3]);
        assert_eq!(out.len(), 12);
        let (a, v) = volume(&out);
        assert!(a < 1e-12 && (v - 0.048).abs() < 1e-12, "box: {a} {v}");
        out.clear();
        t.cylinder(&mut out, &pose, 0.05, 0.1, [1.0; 3]);
        assert_eq!(out.len(), 32 * 4);
        let (a, v) = volume(&out);
        let exact = std::f64::consts::PI * 0.05f64.powi(2) * 0.2;
        assert!(a < 1e-12 && (v / exact - 1.0).abs() < 0.01, "cylinder: {a} {v} vs {exact}");
        out.clear();
        t.capsule(&mut out, &pose, 0.1, 0.0, [1.0; 3]);
        let (a, v) = volume(&out);
        let exact = 4.0 / 3.0 * std::f64::consts::PI * 1e-3;
        assert!(a < 1e-12 && (v / exact - 1.0).abs() < 0.03, "sphere: {a} {v} vs {exact}");
    }

    #[test]
    fn lambert_intensity() {
        let l = Light::default();
        assert!((l.intensity(&l.dir) - 1.0).abs() < 1e-6);
        assert!((l.intensity(&-l.dir) - 0.35).abs() < 1e-6);
    }
}
