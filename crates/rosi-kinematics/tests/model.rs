//! The bundled model matches the published dimensions, and the loader rejects bad input with
//! typed errors naming the file and the element.

use rosi_kinematics::{ModelError, ModuleId, RobotGeometry};

const URDF: &str = include_str!("../../../assets/rosi.urdf");

fn load(text: &str) -> Result<RobotGeometry, ModelError> {
    RobotGeometry::from_urdf_str(text, "test.urdf")
}

#[test]
fn bundled_model_has_the_published_dimensions() {
    let g = RobotGeometry::rosi();
    assert_eq!(g.name, "rosi");
    assert!((g.mass - 60.0).abs() < 1e-9, "mass {}", g.mass);
    assert!((g.flipper_length - 0.45).abs() < 1e-12);
    assert!((g.wheel_radius - 0.13).abs() < 1e-12);
    assert!((g.drive.effective_wheel_radius - 0.1324).abs() < 1e-12);
    assert!((g.drive.lambda - 0.965).abs() < 1e-12);
    assert!((g.drive.y_icr - 0.531).abs() < 1e-12);
    assert!((g.drive.max_linear_speed - 1.0).abs() < 1e-12);
    assert!((g.chassis.size - nalgebra::Vector3::new(0.784, 0.390, 0.360)).norm() < 1e-12);
    for id in ModuleId::ALL {
        let m = g.module(id);
        let sx = if id.is_front() { 1.0 } else { -1.0 };
        let sy = if id.is_left() { 1.0 } else { -1.0 };
        assert!(
            (m.pivot - nalgebra::Vector3::new(sx * 0.3152, sy * 0.2210, -0.0993)).norm() < 1e-12
        );
        assert!(
            (m.wheel_center - nalgebra::Vector3::new(sx * 0.3152, sy * 0.288, -0.0993)).norm()
                < 1e-12
        );
        // The arm points outward at angle 0 and a positive angle lowers the tip.
        assert!((m.arm - nalgebra::Vector3::new(sx * 0.45, 0.0, 0.0)).norm() < 1e-12);
        assert!(m.flipper_axis.cross(&m.arm).z < 0.0);
        assert!((m.flipper_limits.velocity - 30f64.to_radians()).abs() < 1e-12);
        // The prototype's 20 .. 160 deg, measured from the arm pointing up.
        assert!((m.flipper_limits.lower - (20f64 - 90.0).to_radians()).abs() < 1e-12);
        assert!((m.flipper_limits.upper - (160f64 - 90.0).to_radians()).abs() < 1e-12);
    }
    assert!((g.pivot_length() - 0.6304).abs() < 1e-12);
    assert!((g.pivot_width() - 0.442).abs() < 1e-12);
    assert!((g.track_width() - 0.576).abs() < 1e-12);
    assert!(g.sensors.lidar.translation.z > g.chassis.size.z / 2.0);
}

#[test]
fn the_file_loader_reads_the_asset_and_names_a_missing_file() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/rosi.urdf");
    assert_eq!(
        RobotGeometry::from_urdf_file(path).unwrap(),
        RobotGeometry::rosi()
    );
    let err = RobotGeometry::from_urdf_file("/nonexistent/rosi.urdf").unwrap_err();
    assert!(matches!(err, ModelError::Io { .. }));
    assert!(err.to_string().contains("/nonexistent/rosi.urdf"), "{err}");
}

#[test]
fn malformed_xml_is_a_typed_error() {
    for text in [
        "",
        "not xml at all",
        "<robot name=\"x\"><link name=\"a\"></robot>",
        "<world/>",
    ] {
        let err = load(text).unwrap_err();
        assert!(
            matches!(err, ModelError::Malformed { .. }),
            "{text:?}: {err:?}"
        );
        assert!(err.to_string().contains("test.urdf"), "{err}");
    }
}

#[test]
fn a_missing_joint_is_named() {
    let text = URDF.replace("name=\"flipper_joint_3\"", "name=\"renamed\"");
    let err = load(&text).unwrap_err();
    match &err {
        ModelError::BadJoint { joint, problem, .. } => {
            assert_eq!(joint, "flipper_joint_3");
            assert_eq!(problem, "missing");
        }
        other => panic!("unexpected {other:?}"),
    }
    assert!(err.to_string().contains("test.urdf") && err.to_string().contains("flipper_joint_3"));
}

#[test]
fn a_missing_link_is_named() {
    let text = URDF.replace("<link name=\"velodyne\">", "<link name=\"lidar_gone\">");
    match load(&text).unwrap_err() {
        ModelError::MissingLink { link, .. } => assert_eq!(link, "velodyne"),
        other => panic!("unexpected {other:?}"),
    }
}

#[test]
fn a_wrong_joint_type_is_named() {
    let text = URDF.replacen(
        "<joint name=\"wheel_joint_2\" type=\"continuous\">",
        "<joint name=\"wheel_joint_2\" type=\"fixed\">",
        1,
    );
    match load(&text).unwrap_err() {
        ModelError::BadJoint { joint, problem, .. } => {
            assert_eq!(joint, "wheel_joint_2");
            assert!(problem.contains("Continuous"), "{problem}");
        }
        other => panic!("unexpected {other:?}"),
    }
}

#[test]
fn non_positive_lengths_masses_and_limits_are_rejected() {
    let cases = [
        // Flipper length zero.
        (
            URDF.replacen(
                "<origin xyz=\"0.45 0 0\" rpy=\"0 0 0\"/>",
                "<origin xyz=\"0 0 0\" rpy=\"0 0 0\"/>",
                1,
            ),
            "flipper_tip_joint_1",
        ),
        // Negative wheel radius.
        (
            URDF.replacen("<cylinder radius=\"0.13\"", "<cylinder radius=\"-0.13\"", 1),
            "wheel_1",
        ),
        // Zero chassis mass.
        (
            URDF.replacen("<mass value=\"44.0\"/>", "<mass value=\"0\"/>", 1),
            "base_link",
        ),
        // Zero flipper speed limit.
        (
            URDF.replacen("velocity=\"0.5235987755982988\"", "velocity=\"0\"", 1),
            "flipper_joint_1",
        ),
        // Non-positive skid-steer parameter.
        (
            URDF.replace("y_icr=\"0.531\"", "y_icr=\"-1\""),
            "rosi_drive@y_icr",
        ),
        // A chassis box of zero height.
        (
            URDF.replace(
                "<box size=\"0.784 0.390 0.360\"/></geometry>\n    </collision>",
                "<box size=\"0.784 0.390 0\"/></geometry>\n    </collision>",
            ),
            "base_link",
        ),
    ];
    assert_refused(&cases, |e| matches!(e, ModelError::NonPositive { .. }));
}

/// Each model of `cases` (the bundled one changed) is refused with an error that `kind`
/// accepts, naming its element and the file.
fn assert_refused(cases: &[(String, &str)], kind: impl Fn(&ModelError) -> bool) {
    for (text, element) in cases {
        assert_ne!(
            text, URDF,
            "the case for {element} did not change the model"
        );
        let result = load(text);
        assert!(result.is_err(), "the case for {element} was accepted");
        if let Err(err) = result {
            assert!(kind(&err), "{element}: {err:?}");
            let msg = err.to_string();
            assert!(msg.contains(element) && msg.contains("test.urdf"), "{msg}");
        }
    }
}

#[test]
fn non_finite_origins_and_unphysical_inertias_are_rejected() {
    let cases = [
        // A wheel centre at NaN.
        (
            URDF.replacen(
                "<origin xyz=\"0.3152 -0.288 -0.0993\" rpy=\"0 0 0\"/>",
                "<origin xyz=\"NaN -0.288 -0.0993\" rpy=\"0 0 0\"/>",
                1,
            ),
            "joint wheel_joint_1/origin",
        ),
        // The IMU infinitely far.
        (
            URDF.replace(
                "<child link=\"imu_link\"/>\n    <origin xyz=\"0 0 0\"",
                "<child link=\"imu_link\"/>\n    <origin xyz=\"0 0 inf\"",
            ),
            "joint imu_joint/origin",
        ),
        // The chassis' centre of mass at NaN.
        (
            URDF.replacen(
                "<origin xyz=\"0 0 0\" rpy=\"0 0 0\"/>\n      <mass value=\"44.0\"/>",
                "<origin xyz=\"0 0 NaN\" rpy=\"0 0 0\"/>\n      <mass value=\"44.0\"/>",
                1,
            ),
            "link base_link/inertial/origin",
        ),
        // A wheel's collision cylinder turned by NaN.
        (
            URDF.replacen("rpy=\"1.5707963267948966 0 0\"", "rpy=\"NaN 0 0\"", 1),
            "link wheel_1/collision/origin",
        ),
        // Products of inertia no body has (the tensor not positive definite).
        (
            URDF.replacen("ixy=\"0\"", "ixy=\"5\"", 1),
            "link base_link/inertial/inertia",
        ),
        (
            URDF.replacen("ixy=\"0\"", "ixy=\"NaN\"", 1),
            "link base_link/inertial/inertia",
        ),
    ];
    assert_refused(&cases, |e| matches!(e, ModelError::BadElement { .. }));
}

#[test]
fn missing_or_unreadable_drive_parameters_are_named() {
    let text = URDF.replace("<rosi_drive", "<other_drive");
    match load(&text).unwrap_err() {
        ModelError::BadElement {
            element, problem, ..
        } => {
            assert_eq!(element, "rosi_drive");
            assert_eq!(problem, "missing");
        }
        other => panic!("unexpected {other:?}"),
    }
    let text = URDF.replace("lambda=\"0.965\"", "lambda=\"fast\"");
    match load(&text).unwrap_err() {
        ModelError::BadElement { element, .. } => assert_eq!(element, "rosi_drive@lambda"),
        other => panic!("unexpected {other:?}"),
    }
    let text = URDF.replace("lambda=\"0.965\"", "lambda=\"1.5\"");
    assert!(matches!(
        load(&text).unwrap_err(),
        ModelError::BadElement { .. }
    ));
}

#[test]
fn a_flipper_that_breaks_the_angle_convention_is_rejected() {
    // Rear-right flipper frame not turned by yaw pi: its arm would point forward.
    let text = URDF.replacen(
        "<origin xyz=\"-0.3152 -0.2210 -0.0993\" rpy=\"0 0 3.141592653589793\"/>",
        "<origin xyz=\"-0.3152 -0.2210 -0.0993\" rpy=\"0 0 0\"/>",
        1,
    );
    assert_ne!(text, URDF);
    let rejected = |text: &str, joint_name: &str| match load(text).unwrap_err() {
        ModelError::BadJoint { joint, problem, .. } => {
            assert_eq!(joint, joint_name);
            assert!(problem.contains("convention"), "{problem}");
        }
        other => panic!("unexpected {other:?}"),
    };
    rejected(&text, "flipper_joint_2");
    // Front-right flipper with a flipped axis: a positive angle would raise the tip.
    let text = URDF.replacen(
        "<child link=\"flipper_1\"/>\n    <origin xyz=\"0.3152 -0.2210 -0.0993\" rpy=\"0 0 0\"/>\n    <axis xyz=\"0 1 0\"/>",
        "<child link=\"flipper_1\"/>\n    <origin xyz=\"0.3152 -0.2210 -0.0993\" rpy=\"0 0 0\"/>\n    <axis xyz=\"0 -1 0\"/>",
        1,
    );
    assert_ne!(text, URDF);
    rejected(&text, "flipper_joint_1");
    // A pitched flipper frame: the arm is not horizontal at angle 0.
    let text = URDF.replacen(
        "<origin xyz=\"0.3152 0.2210 -0.0993\" rpy=\"0 0 0\"/>",
        "<origin xyz=\"0.3152 0.2210 -0.0993\" rpy=\"0 0.2 0\"/>",
        1,
    );
    assert_ne!(text, URDF);
    rejected(&text, "flipper_joint_3");
}

#[test]
fn at_the_floor_angle_each_tip_pulley_touches_the_floor_under_the_wheels() {
    let g = RobotGeometry::rosi();
    let kinematics = rosi_kinematics::FlipperKinematics::new(&g);
    let r = g.tip_pulley_radius();
    assert!((r - 0.05).abs() < 1e-12);
    for id in ModuleId::ALL {
        let angle = g
            .flipper_floor_angle(id)
            .expect("ROSI's flippers reach the floor");
        assert!((angle - (0.08f64 / 0.40).asin()).abs() < 1e-12, "{angle}");
        // The pulley's centre is r back from the tip contact along the arm, its lowest point r
        // under it; there it meets the plane under the wheel (a straight check through the
        // contact kinematics' own tip, not the closed form).
        let m = g.module(id);
        let floor = m.wheel_center.z - g.wheel_radius;
        let lowest = |theta: f64| {
            let tip = kinematics.contact_point(id, theta);
            let centre = tip - (tip - m.pivot) * (r / g.flipper_length);
            centre.z - r
        };
        assert!((lowest(angle) - floor).abs() < 1e-12);
        assert!(lowest(angle - 0.01) > floor && lowest(angle + 0.01) < floor);
    }
    // A flipper shorter than the wheel's radius with its pulley never reaches the floor.
    let mut short = g.clone();
    short.flipper_length = 0.12;
    assert_eq!(short.flipper_floor_angle(ModuleId::FrontRight), None);
}
