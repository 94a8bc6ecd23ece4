//! Contact sensing: the per-link contact reports and the touch events of a
//! step, read from rapier's solver manifolds.

use rapier3d_f64::utils::OrthonormalBasis;

use super::SimWorld;
use crate::contact::{ContactPoint, Contactee};
use crate::convert::vec_from_r;
use crate::robot::{ROBOT_TAG, SCENE_TAG};

const INDEX_MASK: u128 = (1u128 << 64) - 1;

impl SimWorld {
    /// Rebuilds the per-link contact reports and the touch events from rapier's manifolds.
    pub(super) fn gather_contacts(&mut self) {
        // Out of `self` while the manifolds are read (moved back at the end: no allocation).
        let mut book = std::mem::take(&mut self.book);
        book.begin();
        let inv_dt = 1.0 / self.params.dt;
        let touch = self.params.touch_distance;
        for pair in self.world.narrow_phase.contact_pairs() {
            let (c1, c2) = (&self.world.colliders[pair.collider1], &self.world.colliders[pair.collider2]);
            let (who1, who2) = (decode(c1.user_data), decode(c2.user_data));
            let (r1, r2) = (matches!(who1, Some(Contactee::Link(_))), matches!(who2, Some(Contactee::Link(_))));
            if !r1 && !r2 {
                continue;
            }
            let (pose1, pose2) = (*c1.position(), *c2.position());
            for m in pair.solver_manifolds() {
                let n = m.data.normal; // world, from collider 1 towards collider 2
                let dir1 = -n;
                let t1 = dir1.orthonormal_vector();
                let t2 = dir1.cross(t1);
                for pt in &m.points {
                    let imp = pt.data.impulse;
                    if !(imp > 0.0 || pt.dist <= touch) {
                        continue;
                    }
                    let ti = pt.data.tangent_impulse;
                    // Impulse on collider 1's body: normal along -n, friction in (t1, t2).
                    let j1 = dir1 * imp + t1 * ti[0] + t2 * ti[1];
                    let f1 = vec_from_r(j1) * inv_dt;
                    let p1 = pose1 * pt.local_p1;
                    let p2 = pose2 * pt.local_p2;
                    let point = vec_from_r((p1 + p2) * 0.5);
                    let nn = vec_from_r(n);
                    for (side, who, other, sign) in [(r1, who1, who2, 1.0), (r2, who2, who1, -1.0)] {
                        if !side {
                            continue;
                        }
                        let (Some(Contactee::Link(b)), Some(other)) = (who, other) else { continue };
                        let (force, normal) = (f1 * sign, -nn * sign);
                        book.add(b, ContactPoint { point, normal, force, normal_force: imp * inv_dt, distance: pt.dist, other });
                    }
                }
            }
        }
        book.finish(|b| self.link_placement(b).trans);
        self.book = book;
    }
}

fn decode(user_data: u128) -> Option<Contactee> {
    let idx = (user_data & INDEX_MASK) as usize;
    if user_data & ROBOT_TAG != 0 {
        Some(Contactee::Link(idx))
    } else if user_data & SCENE_TAG != 0 {
        Some(Contactee::Surface(idx))
    } else {
        None
    }
}
