//! Every Jacobian of the crate against central finite differences, over the joint workspace.

use nalgebra::{DMatrix, Matrix3, Vector3};
use proptest::prelude::*;
use rosi_kinematics::{
    ContactPlane, FlipperAngles, FlipperKinematics, ModuleId, RobotGeometry, rotation_between, vee,
};
use std::sync::LazyLock;

static KIN: LazyLock<FlipperKinematics> =
    LazyLock::new(|| FlipperKinematics::new(&RobotGeometry::rosi()));

/// Central-difference step, rad: truncation error ~ h^2 and rounding ~ 1e-16 / h are both far
/// below the 1e-6 relative tolerance.
const H: f64 = 1e-5;
const REL_TOL: f64 = 1e-6;

/// Relative error of an analytic Jacobian against a numeric one, in the Frobenius norm; the
/// floor keeps columns that are exactly zero (a block-diagonal Jacobian) meaningful.
fn rel_error(analytic: &DMatrix<f64>, numeric: &DMatrix<f64>) -> f64 {
    (analytic - numeric).norm() / numeric.norm().max(1e-3)
}

/// Central differences of a vector function of the four angles, one column per angle.
fn numeric_jacobian(theta: &FlipperAngles, f: impl Fn(&FlipperAngles) -> Vec<f64>) -> DMatrix<f64> {
    let rows = f(theta).len();
    let mut j = DMatrix::zeros(rows, 4);
    for i in 0..4 {
        let mut plus = *theta;
        let mut minus = *theta;
        plus[i] += H;
        minus[i] -= H;
        let (fp, fm) = (f(&plus), f(&minus));
        for r in 0..rows {
            j[(r, i)] = (fp[r] - fm[r]) / (2.0 * H);
        }
    }
    j
}

fn to_dmatrix<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>) -> DMatrix<f64> {
    DMatrix::from_column_slice(R, C, m.as_slice())
}

/// Four angles inside the joint limits.
fn angles() -> impl Strategy<Value = FlipperAngles> {
    let l = KIN.limits()[0];
    let a = l.lower + 1e-3..l.upper - 1e-3;
    (a.clone(), a.clone(), a.clone(), a).prop_map(|(a, b, c, d)| FlipperAngles::new(a, b, c, d))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn contact_jacobian_matches_finite_differences(theta in angles()) {
        let analytic = to_dmatrix(&KIN.contact_jacobian(&theta));
        let numeric = numeric_jacobian(&theta, |t| {
            KIN.contacts(t).0.iter().flat_map(|p| p.iter().copied()).collect()
        });
        prop_assert!(rel_error(&analytic, &numeric) < REL_TOL);
    }

    #[test]
    fn height_jacobian_matches_finite_differences(theta in angles()) {
        let m = KIN.evaluate(&theta).unwrap();
        let numeric = numeric_jacobian(&theta, |t| vec![KIN.height(t).unwrap()]);
        let e = rel_error(&to_dmatrix(&m.height_jacobian), &numeric);
        prop_assert!(e < REL_TOL, "relative error {e:e}");
    }

    #[test]
    fn normal_jacobian_matches_finite_differences(theta in angles()) {
        let m = KIN.evaluate(&theta).unwrap();
        let numeric = numeric_jacobian(&theta, |t| {
            KIN.plane(t).unwrap().normal.iter().copied().collect()
        });
        let e = rel_error(&to_dmatrix(&m.normal_jacobian), &numeric);
        prop_assert!(e < REL_TOL, "relative error {e:e}");
    }

    /// J_omega against the rotation of eq. 3.25 differentiated numerically: the angular velocity
    /// of the body relative to the plane, in base_link, is vee(R^T R_dot) for R = R_R^plane.
    /// Only the part normal to n is fixed by the contacts (the rotation about n is a free
    /// choice of eq. 3.25), so that part is compared, and J_omega must have no other.
    #[test]
    fn orientation_jacobian_matches_the_rate_of_the_body_rotation(theta in angles()) {
        let m = KIN.evaluate(&theta).unwrap();
        let n = m.plane.normal.into_inner();
        let project = Matrix3::identity() - n * n.transpose();
        let r0 = m.body_rotation();
        let mut numeric = DMatrix::zeros(3, 4);
        for i in 0..4 {
            let mut plus = theta;
            let mut minus = theta;
            plus[i] += H;
            minus[i] -= H;
            let rp = KIN.evaluate(&plus).unwrap().body_rotation();
            let rm = KIN.evaluate(&minus).unwrap().body_rotation();
            let rdot = (rp.matrix() - rm.matrix()) / (2.0 * H);
            let omega = project * vee(&(r0.matrix().transpose() * rdot));
            numeric.set_column(i, &omega);
        }
        let analytic = to_dmatrix(&m.orientation_jacobian);
        let e = rel_error(&analytic, &numeric);
        prop_assert!(e < REL_TOL, "relative error {e:e}");
        prop_assert!((n.transpose() * m.orientation_jacobian).norm() < 1e-12);
        // And it turns the normal as the flippers do: n_dot = n x omega (a world-fixed normal
        // seen from the rotating body).
        for i in 0..4 {
            let w = m.orientation_jacobian.column(i).into_owned();
            let ndot = m.normal_jacobian.column(i).into_owned();
            prop_assert!((n.cross(&w) - ndot).norm() < 1e-12);
        }
    }

    #[test]
    fn pitch_and_roll_jacobians_match_finite_differences(theta in angles()) {
        let m = KIN.evaluate(&theta).unwrap();
        let numeric = numeric_jacobian(&theta, |t| {
            let m = KIN.evaluate(t).unwrap();
            vec![m.pitch(), m.roll()]
        });
        let mut analytic = DMatrix::zeros(2, 4);
        analytic.set_row(0, &m.pitch_jacobian());
        analytic.set_row(1, &m.roll_jacobian());
        let e = rel_error(&analytic, &numeric);
        prop_assert!(e < REL_TOL, "relative error {e:e}");
        // Pitch and roll are the ZYX angles of the body rotation relative to the plane.
        let rpy = rosi_kinematics::rpy_from_rotation(&m.body_rotation());
        prop_assert!((rpy.x - m.roll()).abs() < 1e-9 && (rpy.y - m.pitch()).abs() < 1e-9);
    }

    #[test]
    fn paired_closed_form_equals_the_general_height(tf in angles(), tr in angles()) {
        let (tf, tr) = (tf[0], tr[1]);
        let (h, jac) = KIN.paired_height(tf, tr);
        let theta = FlipperAngles::new(tf, tr, tf, tr);
        let m = KIN.evaluate(&theta).unwrap();
        prop_assert!((h - m.height()).abs() < 1e-12, "{h} vs {}", m.height());
        // d h / d theta_f is the sum over the two front columns of the general Jacobian.
        let front = m.height_jacobian[ModuleId::FrontRight.index()] + m.height_jacobian[ModuleId::FrontLeft.index()];
        let rear = m.height_jacobian[ModuleId::RearRight.index()] + m.height_jacobian[ModuleId::RearLeft.index()];
        prop_assert!((jac[0] - front).abs() < 1e-10 && (jac[1] - rear).abs() < 1e-10);
        // And the closed-form Jacobian against finite differences.
        let nf = (KIN.paired_height(tf + H, tr).0 - KIN.paired_height(tf - H, tr).0) / (2.0 * H);
        let nr = (KIN.paired_height(tf, tr + H).0 - KIN.paired_height(tf, tr - H).0) / (2.0 * H);
        let numeric = DMatrix::from_row_slice(1, 2, &[nf, nr]);
        let analytic = DMatrix::from_row_slice(1, 2, &[jac[0], jac[1]]);
        prop_assert!(rel_error(&analytic, &numeric) < REL_TOL);
        // Paired tips are coplanar, so the plane is also the thesis' three-point plane (eq. 3.15).
        let (p, _) = KIN.contacts(&theta);
        let three = ContactPlane::from_three_points(&p[0], &p[1], &p[2]).unwrap();
        prop_assert!((three.height - m.height()).abs() < 1e-12);
        prop_assert!((three.normal.into_inner() - m.plane.normal.into_inner()).norm() < 1e-12);
    }

    #[test]
    fn equal_angles_give_d_sin_theta_above_the_pivots(t in angles()) {
        let t = t[0];
        let g = RobotGeometry::rosi();
        let m = KIN.evaluate(&FlipperAngles::repeat(t)).unwrap();
        let expected = g.flipper_length * t.sin() - g.modules[0].pivot.z;
        prop_assert!((m.height() - expected).abs() < 1e-12);
        prop_assert!(m.pitch().abs() < 1e-12 && m.roll().abs() < 1e-12);
    }

    /// The four tips are equidistant from the plane, two above and two below.
    #[test]
    fn the_plane_is_equidistant_from_the_four_tips(theta in angles()) {
        let (p, _) = KIN.contacts(&theta);
        let plane = KIN.plane(&theta).unwrap();
        let d: Vec<f64> = p.iter().map(|x| plane.distance(x)).collect();
        prop_assert!((d[0] + d[1]).abs() < 1e-12 && (d[2] + d[3]).abs() < 1e-12);
        prop_assert!((d[0] - d[3]).abs() < 1e-12 && (d[0].abs() - d[2].abs()).abs() < 1e-12);
    }

    #[test]
    fn rotation_between_maps_a_onto_b(
        a in prop::array::uniform3(-1.0f64..1.0),
        b in prop::array::uniform3(-1.0f64..1.0),
    ) {
        let (a, b) = (Vector3::from(a), Vector3::from(b));
        prop_assume!(a.norm() > 1e-3 && b.norm() > 1e-3);
        let (a, b) = (nalgebra::Unit::new_normalize(a), nalgebra::Unit::new_normalize(b));
        let r = rotation_between(&a, &b);
        prop_assert!((r * a.into_inner() - b.into_inner()).norm() < 1e-9);
        prop_assert!((r.matrix() * r.matrix().transpose() - Matrix3::identity()).norm() < 1e-9);
        prop_assert!((r.matrix().determinant() - 1.0).abs() < 1e-9);
        // It is the smallest such rotation: its angle is the angle between a and b.
        prop_assert!((r.angle() - a.dot(&b).clamp(-1.0, 1.0).acos()).abs() < 1e-6);
    }
}

#[test]
fn rotation_between_handles_antiparallel_and_equal_directions() {
    for a in [Vector3::z(), Vector3::x(), Vector3::new(1.0, 2.0, -3.0)] {
        let a = nalgebra::Unit::new_normalize(a);
        let minus = -a;
        let r = rotation_between(&a, &minus);
        assert!((r * a.into_inner() + a.into_inner()).norm() < 1e-12);
        assert!((r.matrix().determinant() - 1.0).abs() < 1e-12);
        // A half turn: trace -1 (the angle itself, acos of the trace, is ill-conditioned there).
        assert!((r.matrix().trace() + 1.0).abs() < 1e-12);
        let id = rotation_between(&a, &a);
        assert!((id.matrix() - Matrix3::identity()).norm() < 1e-12);
    }
}

/// DESIGN.md correction 3: the derivative printed with eq. 3.20 (numerator only, eq. 3.21 not
/// the derivative of the normalised normal) is not the Jacobian of the height.
#[test]
fn the_thesis_printed_height_derivative_is_not_the_derivative() {
    let g = RobotGeometry::rosi();
    let (l, d) = (g.pivot_length(), g.flipper_length);
    let (tf, tr): (f64, f64) = (0.3, 1.1);
    // Thesis eq. 3.20 (pivots at z = 0): W d / |n| [L/2 cos tf + d cos(tf + tr), ...] with
    // |n| = W D, in the thesis' sign convention that our tips share for z_pivot = 0.
    let kin = FlipperKinematics::new(&g);
    let dx = l + d * (tf.cos() + tr.cos());
    let dz = d * (tr.sin() - tf.sin());
    let den = dx.hypot(dz);
    let printed = d / den * (l / 2.0 * tf.cos() + d * (tf + tr).cos());
    let (_, jac) = kin.paired_height(tf, tr);
    let numeric = (kin.paired_height(tf + H, tr).0 - kin.paired_height(tf - H, tr).0) / (2.0 * H);
    assert!((jac[0] - numeric).abs() < 1e-8);
    assert!(
        (printed - numeric).abs() > 1e-3,
        "printed {printed}, true {numeric}"
    );
}

#[test]
fn degenerate_contacts_are_an_error_not_a_nan() {
    let same = [Vector3::zeros(); 4];
    assert!(ContactPlane::from_contacts(&same).is_err());
    let nan = [Vector3::repeat(f64::NAN); 4];
    assert!(ContactPlane::from_contacts(&nan).is_err());
}
