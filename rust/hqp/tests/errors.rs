//! Malformed input is a typed error naming the level
//! and the row, from both backends, never a panic; the iteration cap is a status.

use contactgym_hqp::{solve, ActiveSetSolver, Backend, Hierarchy, HqpError, Level, Options, Status};
use nalgebra::{DMatrix, DVector};

fn two_levels() -> Vec<Level> {
    vec![
        Level::equality(DMatrix::from_row_slice(2, 3, &[1., 0., 0., 0., 1., 0.]), DVector::from_vec(vec![1., 2.])),
        Level::new(
            DMatrix::from_row_slice(3, 3, &[1., 1., 1., 1., -1., 0., 0., 1., 1.]),
            DVector::from_vec(vec![0., f64::NEG_INFINITY, -1.]),
            DVector::from_vec(vec![1., 0.5, f64::INFINITY]),
        ),
    ]
}

/// Both backends give `expected`, whose message names `needle`.
fn assert_rejected(h: &Hierarchy, options: &Options, expected: &HqpError, needle: &str) {
    for backend in [Backend::ActiveSet, Backend::Clarabel] {
        let err = solve(h, backend, options).expect_err("bad input must be rejected");
        assert_eq!(&err, expected, "{backend:?}");
        assert!(err.to_string().contains(needle), "{backend:?}: message {err} lacks {needle:?}");
    }
}

#[test]
fn dimension_mismatch_names_the_level() {
    let mut levels = two_levels();
    levels[1].a = DMatrix::zeros(3, 4);
    let h = Hierarchy { n: 3, levels };
    let e = HqpError::ColumnMismatch { level: 1, expected: 3, found: 4 };
    assert_eq!(Hierarchy::new(3, h.levels.clone()).unwrap_err(), e);
    assert_rejected(&h, &Options::default(), &e, "level 1");

    let mut levels = two_levels();
    levels[0].ub = DVector::zeros(3);
    let h = Hierarchy { n: 3, levels };
    let e = HqpError::BoundLengthMismatch { level: 0, rows: 2, lb: 2, ub: 3 };
    assert_rejected(&h, &Options::default(), &e, "level 0");
}

#[test]
fn non_finite_matrix_entries_name_level_and_row() {
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut levels = two_levels();
        levels[1].a[(2, 1)] = bad;
        let h = Hierarchy { n: 3, levels };
        let err = solve(&h, Backend::ActiveSet, &Options::default()).unwrap_err();
        assert!(matches!(err, HqpError::NonFiniteMatrix { level: 1, row: 2, col: 1, .. }), "{err:?}");
        assert!(err.to_string().contains("level 1, row 2"), "{err}");
        assert!(solve(&h, Backend::Clarabel, &Options::default()).is_err());
    }
}

#[test]
fn bad_bounds_name_level_and_row() {
    let mut levels = two_levels();
    levels[1].lb[1] = 2.0; // ub is 0.5
    let h = Hierarchy { n: 3, levels };
    let e = HqpError::InvertedBounds { level: 1, row: 1, lb: 2.0, ub: 0.5 };
    assert_rejected(&h, &Options::default(), &e, "level 1, row 1");

    for (lb, ub) in [(f64::NAN, 1.0), (0.0, f64::NAN), (f64::INFINITY, f64::INFINITY), (f64::NEG_INFINITY, f64::NEG_INFINITY)] {
        let mut levels = two_levels();
        levels[0].lb[1] = lb;
        levels[0].ub[1] = ub;
        let h = Hierarchy { n: 3, levels };
        let err = solve(&h, Backend::ActiveSet, &Options::default()).unwrap_err();
        assert!(matches!(err, HqpError::InvalidBound { level: 0, row: 1, .. }), "{err:?}");
        assert!(err.to_string().contains("level 0, row 1"), "{err}");
    }
}

#[test]
fn bad_damping_is_rejected() {
    let h = Hierarchy::new(3, two_levels()).unwrap();
    let short = Options { damping: vec![0.1], ..Options::default() };
    assert_rejected(&h, &short, &HqpError::DampingLength { levels: 2, found: 1 }, "2 levels");
    let negative = Options { damping: vec![0.1, -1.0], ..Options::default() };
    assert_rejected(&h, &negative, &HqpError::InvalidDamping { level: 1, value: -1.0 }, "level 1");
}

#[test]
fn the_iteration_cap_is_a_status() {
    // Many box rows become active from a cold start.
    let n = 20;
    let h = Hierarchy::new(
        n,
        vec![
            Level::new(DMatrix::identity(n, n), DVector::from_element(n, -0.1), DVector::from_element(n, 0.1)),
            Level::equality(DMatrix::identity(n, n), DVector::from_fn(n, |i, _| i as f64 - 10.0)),
        ],
    )
    .unwrap();
    let capped = Options { max_iterations: Some(3), ..Options::default() };
    let mut solver = ActiveSetSolver::new(capped);
    let s = solver.solve(&h).unwrap();
    assert_eq!(s.status, Status::MaxIterations);
    assert_eq!(s.iterations, 3);
    let full = ActiveSetSolver::new(Options::default()).solve(&h).unwrap().clone();
    assert_eq!(full.status, Status::Optimal);
    assert!(full.iterations > 3);
}

#[test]
fn extreme_magnitudes_do_not_panic() {
    for scale in [1e-150, 1e150, 1e300] {
        let mut levels = two_levels();
        levels[0].a *= scale;
        levels[1].lb *= scale;
        let h = Hierarchy::new(3, levels).unwrap();
        for backend in [Backend::ActiveSet, Backend::Clarabel] {
            let s = solve(&h, backend, &Options::default()).unwrap();
            assert!(
                s.x.iter().all(|v| v.is_finite()) || matches!(s.status, Status::NumericalError { .. }),
                "{backend:?} at scale {scale:e}: {s:?}"
            );
        }
    }
}

#[test]
fn bad_tolerances_are_rejected() {
    // A NaN tolerance made every sign test false and was accepted without a word.
    let h = Hierarchy::new(3, two_levels()).unwrap();
    for value in [f64::NAN, -1e-9, f64::INFINITY] {
        for (name, options) in [
            ("rank_tolerance", Options { rank_tolerance: value, ..Options::default() }),
            ("tolerance", Options { tolerance: value, ..Options::default() }),
            ("fixed_slack_tolerance", Options { fixed_slack_tolerance: value, ..Options::default() }),
        ] {
            let e = solve(&h, Backend::ActiveSet, &options).unwrap_err();
            assert!(matches!(e, HqpError::InvalidTolerance { name: n, .. } if n == name), "{e:?}");
            assert!(e.to_string().contains(name), "{e}");
            assert!(matches!(solve(&h, Backend::Clarabel, &options), Err(HqpError::InvalidTolerance { .. })));
        }
    }
    let zero = Options { tolerance: 0.0, rank_tolerance: 0.0, ..Options::default() };
    assert_eq!(solve(&h, Backend::ActiveSet, &zero).unwrap().status, Status::Optimal);
}
