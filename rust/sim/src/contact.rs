//! Contact sensing per robot link, from rapier's contact manifolds and solver impulses.
//!
//! For every contact point of a robot link that touches (gap `<= touch_distance`, or a
//! positive normal impulse), the world point, the normal and the force are reported. The
//! force is the point's total solver impulse over the step (normal + Coulomb friction,
//! summed over substeps) divided by `dt`; the friction direction is rebuilt from rapier's
//! deterministic tangent basis (`-n`.orthonormal_vector()). A link's wrench is the sum, as
//! `[force; moment about the link frame origin]` in world axes. [`ContactBook`] keeps
//! these reports and the touch events, the same way for both engines.

use nalgebra::{Vector3, Vector6};

/// What a robot link touches.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Contactee {
    /// A scene surface, by index in [`crate::SimWorld::surfaces`].
    Surface(usize),
    /// Another link of the robot (self-contact), by model body index.
    Link(usize),
}

/// One contact point on a robot link.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactPoint {
    /// World contact point (mid-point of the two surfaces' points).
    pub point: Vector3<f64>,
    /// Unit normal in world axes, pointing from the other object into this link
    /// (the direction of the normal force on the link).
    pub normal: Vector3<f64>,
    /// Total contact force on the link at this point (normal + friction), world axes, N.
    pub force: Vector3<f64>,
    /// Normal component of `force` (>= 0), N.
    pub normal_force: f64,
    /// Signed gap (negative = penetration), m.
    pub distance: f64,
    pub other: Contactee,
}

/// The contact state of one robot link after a step.
#[derive(Clone, Debug, PartialEq)]
pub struct LinkContact {
    /// Model body index.
    pub body: usize,
    /// At least one touching contact point.
    pub touching: bool,
    pub points: Vec<ContactPoint>,
    /// Total contact wrench on the link, `[force; moment about the link origin]`, world axes.
    pub wrench: Vector6<f64>,
    /// Sum of the points' normal forces, N.
    pub normal_force: f64,
}

impl LinkContact {
    pub(crate) fn new(body: usize) -> Self {
        LinkContact { body, touching: false, points: Vec::with_capacity(16), wrench: Vector6::zeros(), normal_force: 0.0 }
    }

    pub(crate) fn clear(&mut self) {
        self.touching = false;
        self.points.clear();
        self.wrench = Vector6::zeros();
        self.normal_force = 0.0;
    }

    /// Sets the wrench to the sum of the points' forces, with moments about `origin`
    /// (the link frame origin, world).
    pub(crate) fn sum_wrench(&mut self, origin: Vector3<f64>) {
        let mut f = Vector3::zeros();
        let mut mo = Vector3::zeros();
        for p in &self.points {
            f += p.force;
            mo += (p.point - origin).cross(&p.force);
        }
        self.wrench.fixed_rows_mut::<3>(0).copy_from(&f);
        self.wrench.fixed_rows_mut::<3>(3).copy_from(&mo);
    }

    /// The contact force (world axes).
    pub fn force(&self) -> Vector3<f64> {
        self.wrench.fixed_rows::<3>(0).into()
    }

    /// The contact moment about the link origin (world axes).
    pub fn moment(&self) -> Vector3<f64> {
        self.wrench.fixed_rows::<3>(3).into()
    }
}

/// Whether a touch started or ended during the last step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TouchKind {
    Started,
    Ended,
}

/// A change of the touching state of a (link, contactee) pair during the last step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TouchEvent {
    pub body: usize,
    pub other: Contactee,
    pub kind: TouchKind,
}

/// The touch events of a step: the (link, contactee) pairs of `now` not in `prev`
/// started, those of `prev` not in `now` ended. Sorts `now`; `prev` is sorted (it was
/// last step's `now`). Appends to `events`, which the caller cleared.
fn diff_touches(now: &mut [(usize, Contactee)], prev: &[(usize, Contactee)], events: &mut Vec<TouchEvent>) {
    now.sort_unstable();
    for &(b, o) in now.iter() {
        if prev.binary_search(&(b, o)).is_err() {
            events.push(TouchEvent { body: b, other: o, kind: TouchKind::Started });
        }
    }
    for &(b, o) in prev {
        if now.binary_search(&(b, o)).is_err() {
            events.push(TouchEvent { body: b, other: o, kind: TouchKind::Ended });
        }
    }
}

/// The per-link contact reports and touch events of a world after a step, kept the
/// same way by both engines: a step [`ContactBook::begin`]s, [`ContactBook::add`]s the
/// touching points the engine reports, and [`ContactBook::finish`]es (link wrenches,
/// touch events). Preallocated: no allocation per step once the vectors have grown.
#[derive(Clone, Debug, Default)]
pub(crate) struct ContactBook {
    /// Per model body.
    pub(crate) contacts: Vec<LinkContact>,
    /// The (link, contactee) pairs touching after this step and after the last one.
    touching: Vec<(usize, Contactee)>,
    touching_prev: Vec<(usize, Contactee)>,
    pub(crate) events: Vec<TouchEvent>,
}

impl ContactBook {
    pub(crate) fn new(nbodies: usize) -> Self {
        ContactBook {
            contacts: (0..nbodies).map(LinkContact::new).collect(),
            touching: Vec::with_capacity(64),
            touching_prev: Vec::with_capacity(64),
            events: Vec::with_capacity(16),
        }
    }

    /// Starts a step's reports: every link cleared, the last step's touching pairs kept
    /// for the events.
    pub(crate) fn begin(&mut self) {
        for c in &mut self.contacts {
            c.clear();
        }
        std::mem::swap(&mut self.touching, &mut self.touching_prev);
        self.touching.clear();
        self.events.clear();
    }

    /// A touching contact point on link `body`.
    pub(crate) fn add(&mut self, body: usize, p: ContactPoint) {
        let lc = &mut self.contacts[body];
        lc.touching = true;
        lc.normal_force += p.normal_force;
        let pair = (body, p.other);
        lc.points.push(p);
        if !self.touching.contains(&pair) {
            self.touching.push(pair);
        }
    }

    /// Ends a step: each touching link's wrench about its frame origin (`origin(body)`,
    /// world), and the touch events against the last step.
    pub(crate) fn finish(&mut self, origin: impl Fn(usize) -> Vector3<f64>) {
        for c in self.contacts.iter_mut().filter(|c| c.touching) {
            c.sum_wrench(origin(c.body));
        }
        diff_touches(&mut self.touching, &self.touching_prev, &mut self.events);
    }

    /// Forgets every report and the touch history (a reset).
    pub(crate) fn clear(&mut self) {
        self.begin();
        self.touching_prev.clear();
    }

    /// The step's counts for [`crate::StepInfo`]: touching links, contact points, touch events.
    pub(crate) fn counts(&self) -> (usize, usize, usize) {
        (self.contacts.iter().filter(|c| c.touching).count(), self.contacts.iter().map(|c| c.points.len()).sum(), self.events.len())
    }
}
