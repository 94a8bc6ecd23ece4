//! The simulated world (rapier): the humanoid as a reduced-coordinate multibody
//! built from the same `Model` as the controller, scenes, sensing.
