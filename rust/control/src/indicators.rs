//! Balance indicators computed every tick: the ZMP of coplanar contacts
//! (Sec. VI-A, eq. (41)) and the robustness criterion VI-C (eq. (46)).
//!
//! Robustness VI-C. The first six rows of the dynamics give the base wrench
//! `psi* = Abar qdd* + bbar` that only the contacts can produce. With friction
//! cones every contact force is a non-negative combination of generators, so
//! the feasible base wrenches form the cone `K = {Jbar^T W lambda, lambda >= 0}`
//! (no unconstrained part `f_heart`: the projection of (46) is the identity).
//! The criterion is the signed distance from `psi*` to the closest facet of `K`,
//! moments divided by a characteristic length `L` (1 m): `min_f a_f . psi*`
//! over unit facet normals, negative when `psi*` is outside.
//!
//! `K` depends on the base placement, but expressed in world axes at the world
//! origin it only depends on where the contacts are. Its facets are therefore
//! computed in world coordinates when the contacts change, or move by more than
//! [`FACET_REFRESH`] from where the facets were computed, and mapped to base
//! coordinates each tick: `a_base ~ X^T a_world` for the force map `X` from
//! base to world.
//!
//! The criterion of (46) is defined by the facets, inside and outside `K`
//! (outside, it is the most violated facet's signed distance, which is not the
//! Euclidean distance to `K`), so the facets are enumerated again every time
//! the contacts move; in the closed loop the hands on a wall slide and turn by
//! millimetres and milliradians per tick, so that is almost every tick. They
//! come from the double description of [`crate::wrench_cone::WrenchCone`]
//! (four planar contacts: 64 generators in R^6, ~250-800 facets) in storage
//! reused from tick to tick, with the candidate pairs and the adjacency test on
//! a transposed incidence index updated in place, and the generators farthest
//! from the direction of their sum inserted first. A fresh evaluation with four
//! planar contacts costs 125-200 us (median) on the 2-core machine, a twelfth of
//! the general [`crate::cone::facets`] it is tested against (`contactgym bench
//! --suites controller`);
//! [`crate::Controller::set_robustness`] lets a caller compute the criterion
//! only on the ticks it reads.

use nalgebra::{Matrix6, Vector3, Vector6};

use contactgym_dynamics::spatial::Se3;

use crate::wrench_cone::WrenchCone;

/// Centre of pressure of vertex normal forces on one plane (eq. (41)), from
/// `(vertex, normal force)` pairs.
pub fn zmp<'a>(pairs: impl Iterator<Item = (&'a Vector3<f64>, &'a f64)> + Clone) -> Option<Vector3<f64>> {
    let total: f64 = pairs.clone().map(|(_, f)| *f).sum();
    if !(total > 1e-9) {
        return None;
    }
    Some(pairs.fold(Vector3::zeros(), |acc, (p, f)| acc + p * *f) / total)
}

/// Scaling of a wrench `[f; n]` by the characteristic length: `[f; n / L]`.
fn scaled(w: &Vector6<f64>, length: f64) -> Vector6<f64> {
    Vector6::new(w[0], w[1], w[2], w[3] / length, w[4] / length, w[5] / length)
}

/// Force action matrix of `m` (base -> world), 6 x 6.
fn force_map(m: &Se3) -> Matrix6<f64> {
    let mut x = Matrix6::zeros();
    let tx = contactgym_dynamics::spatial::skew(&m.trans);
    x.fixed_view_mut::<3, 3>(0, 0).copy_from(&m.rot);
    x.fixed_view_mut::<3, 3>(3, 3).copy_from(&m.rot);
    x.fixed_view_mut::<3, 3>(3, 0).copy_from(&(tx * m.rot));
    x
}

/// Motion of a generator wrench `g` (world axes, world origin) that makes the
/// facets be recomputed: `|g - g_cached| > FACET_REFRESH (1 + |g|)`. With
/// `|g| ~ 1.2` and contacts within ~1.5 m of the origin this is a contact
/// translation of about 2 mm or a rotation of about 2 mrad.
pub const FACET_REFRESH: f64 = 1e-3;

/// Cached facets of the contact wrench cone and the robustness criterion.
#[derive(Clone, Debug, Default)]
pub struct Robustness {
    /// Generator wrenches (world axes, world origin) the facets were computed for.
    key: Vec<Vector6<f64>>,
    /// Facets in scaled world coordinates, and the workspace that computes them.
    cone: WrenchCone,
    /// The generators scaled and unit, their projections, scores and insertion
    /// order ([`Robustness::order_outer_first`]).
    scaled: Vec<Vector6<f64>>,
    projected: Vec<Vector6<f64>>,
    score: Vec<f64>,
    order: Vec<u8>,
    length: f64,
    /// How many times the facets were computed.
    refreshes: usize,
}

impl Robustness {
    /// How many times the facets were computed (a diagnostic of the cache).
    pub fn refreshes(&self) -> usize {
        self.refreshes
    }

    /// Updates the cached facets if the generator wrenches moved by more than
    /// [`FACET_REFRESH`], then returns the criterion for `psi_base` (the base
    /// wrench in base axes) with the base at `base`: 0 when the generators do
    /// not span R^6 (no interior), +inf when their cone is all of R^6 (no
    /// facet), NaN (not computed) with more than
    /// [`crate::wrench_cone::MAX_GENERATORS`] generators.
    pub fn evaluate(&mut self, generators: &[Vector6<f64>], base: &Se3, psi_base: &Vector6<f64>, length: f64) -> f64 {
        let n = generators.len();
        if n > crate::wrench_cone::MAX_GENERATORS {
            return f64::NAN;
        }
        let moved = self.key.len() != n
            || self.length != length
            || self.key.iter().zip(generators).any(|(a, b)| (a - b).norm() > FACET_REFRESH * (1.0 + b.norm()));
        if moved {
            self.order_outer_first(generators, length);
            let (scaled, order) = (&self.scaled, &self.order);
            self.cone.compute(order.iter().map(|&j| scaled[j as usize].into()), 1e-9);
            self.key.clear();
            self.key.extend_from_slice(generators);
            self.length = length;
            self.refreshes += 1;
        }
        let Some(facets) = self.cone.facets() else { return 0.0 };
        // a_w . S X psi_b = (X^T S a_w) . psi_b; distances in the scaled base coordinates.
        // Normals in scaled base coordinates: S^-1 X^T S a, with S = diag(1, 1/L).
        let s = Matrix6::from_diagonal(&Vector6::new(1.0, 1.0, 1.0, 1.0 / length, 1.0 / length, 1.0 / length));
        let s_inv = Matrix6::from_diagonal(&Vector6::new(1.0, 1.0, 1.0, length, length, length));
        let map = s_inv * force_map(base).transpose() * s;
        let psi = scaled(psi_base, length);
        facets
            .iter()
            .map(|a| {
                let nb = map * Vector6::from(*a);
                nb.dot(&psi) / nb.norm()
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// The scaled generators, unit, in `self.scaled`, and in `self.order` their
    /// insertion order for the double description: the most outlying first. Each
    /// generator `g` is projected from the origin onto the plane tangent to the
    /// unit sphere at the direction `c` of their sum, `p = g / (g . c) - c`, and
    /// they are ordered by decreasing Mahalanobis norm `p^T S^-1 p`, `S` the
    /// second moment of the projections plus `c c^T`. The generators inside the cone
    /// of the others (a third of them with four planar contacts) and those near
    /// them then come last, when the cone is nearly complete and they cut few of its
    /// rays. Callgrind on the benchmark's 64 placements: 16 % fewer instructions
    /// than the contacts interleaved (13 % with the plain distance to `c`), and
    /// the reverse order takes twice the time. Any order gives the same facets.
    fn order_outer_first(&mut self, generators: &[Vector6<f64>], length: f64) {
        self.scaled.clear();
        self.scaled.extend(generators.iter().map(|g| scaled(g, length).normalize()));
        let c = self.scaled.iter().sum::<Vector6<f64>>().normalize();
        self.projected.clear();
        self.projected.extend(self.scaled.iter().map(|g| g / g.dot(&c).max(1e-3) - c));
        let moment = self.projected.iter().fold(c * c.transpose(), |m, p| m + p * p.transpose() / generators.len() as f64);
        let inverse = moment.try_inverse().unwrap_or_else(Matrix6::identity);
        self.score.clear();
        self.score.extend(self.projected.iter().map(|p| -p.dot(&(inverse * p))));
        self.order.clear();
        self.order.extend(0..generators.len() as u8);
        let score = &self.score;
        self.order.sort_unstable_by(|&a, &b| score[a as usize].total_cmp(&score[b as usize]).then(a.cmp(&b)));
    }
}
