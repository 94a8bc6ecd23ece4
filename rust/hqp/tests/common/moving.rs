//! A slowly varying hierarchy: a task target moving on a circle, shaped like a
//! controller tick after tick (box limits, a task, a posture).

use contactgym_hqp::{Hierarchy, Level};
use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

pub struct MovingTarget {
    pub h: Hierarchy,
    task_center: DVector<f64>,
    radius: f64,
    period: f64,
}

impl MovingTarget {
    /// `n` variables: level 0 holds `|x_i| <= 0.5` and four general
    /// inequalities, level 1 a 6-row task, level 2 a posture `x = x_ref`.
    pub fn new(n: usize, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut rand_matrix = |r: usize, c: usize| DMatrix::from_fn(r, c, |_, _| rng.random_range(-1.0..1.0));
        let mut a0 = DMatrix::zeros(n + 4, n);
        a0.view_mut((0, 0), (n, n)).copy_from(&DMatrix::identity(n, n));
        a0.view_mut((n, 0), (4, n)).copy_from(&rand_matrix(4, n));
        let lb0 = DVector::from_fn(n + 4, |i, _| if i < n { -0.5 } else { f64::NEG_INFINITY });
        let ub0 = DVector::from_fn(n + 4, |i, _| if i < n { 0.5 } else { 1.0 });
        let task = rand_matrix(6, n);
        let x_mid = DVector::from_fn(n, |i, _| 0.3 * ((i as f64) * 0.7).sin());
        let task_center = &task * &x_mid;
        let posture = Level::equality(DMatrix::identity(n, n), DVector::from_element(n, 0.2));
        let h = Hierarchy::new(
            n,
            vec![
                Level::new(a0, lb0, ub0),
                Level::equality(task, task_center.clone()),
                posture,
            ],
        )
        .expect("valid");
        Self {
            h,
            task_center,
            radius: 6.0,
            period: 400.0,
        }
    }

    /// Moves the task target to tick `t` (in place: same shape).
    pub fn set_tick(&mut self, t: usize) {
        let phase = 2.0 * std::f64::consts::PI * t as f64 / self.period;
        let task = &mut self.h.levels[1];
        for i in 0..task.rows() {
            let v = self.task_center[i] + self.radius * (phase + i as f64).sin();
            task.lb[i] = v;
            task.ub[i] = v;
        }
    }
}
