//! Loading [`RobotGeometry`] from a URDF with urdf-rs.
//!
//! The model must contain, besides `base_link` with a box collision named or first (the chassis):
//! for each module N in 1..=4 a `continuous` joint `wheel_joint_N` (child `wheel_N`, with a
//! cylinder collision), a `revolute` joint `flipper_joint_N` (child `flipper_N`, with a box
//! collision) and a `fixed` joint `flipper_tip_joint_N` from `flipper_N` to the tip contact;
//! fixed joints from `base_link` to the sensor links `imu_link`, `velodyne` and `laser_link`;
//! and a `<rosi_drive lambda y_icr effective_wheel_radius max_linear_speed/>` element with the
//! skid-steer parameters (ignored by other URDF readers). The flipper joints must follow the
//! angle convention of the crate docs; a model that breaks it is rejected, not silently mapped.

use crate::error::ModelError;
use crate::geometry::{
    Chassis, JointLimits, LinkInertia, ModuleId, RobotGeometry, SensorFrames, SkidSteerParams,
    TractionModule,
};
use crate::pose::Pose;
use nalgebra::{Matrix3, Vector3};
use std::path::Path;
use urdf_rs::{Geometry, Joint, JointType, Link, Robot};

/// Relative tolerance for the geometric checks of the flipper convention.
const CONVENTION_TOL: f64 = 1e-6;

/// The model shipped with the framework, `assets/rosi.urdf`.
const BUNDLED_URDF: &str = include_str!("../../../assets/rosi.urdf");

impl RobotGeometry {
    /// The ROSI model shipped in `assets/rosi.urdf` (embedded at build time; its validity is
    /// tested, so this cannot fail at run time).
    pub fn rosi() -> RobotGeometry {
        // The bundled file is checked by the crate's tests; a failure here is a build defect.
        #[allow(clippy::expect_used)]
        Self::from_urdf_str(BUNDLED_URDF, "assets/rosi.urdf")
            .expect("bundled assets/rosi.urdf is valid")
    }

    /// Loads and validates a URDF file.
    pub fn from_urdf_file(path: impl AsRef<Path>) -> Result<RobotGeometry, ModelError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ModelError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_urdf_str(&text, &path.display().to_string())
    }

    /// Parses and validates URDF text; `source_name` names it in errors.
    pub fn from_urdf_str(text: &str, source_name: &str) -> Result<RobotGeometry, ModelError> {
        let malformed = |message: String| ModelError::Malformed {
            source_name: source_name.to_string(),
            message,
        };
        // roxmltree checks well-formedness first (its messages give line and column) and also
        // gives us the <rosi_drive> element, which urdf-rs drops.
        let doc = roxmltree::Document::parse(text).map_err(|e| malformed(e.to_string()))?;
        if doc.root_element().tag_name().name() != "robot" {
            return Err(malformed("the root element is not <robot>".into()));
        }
        let robot = urdf_rs::read_from_string(text).map_err(|e| malformed(e.to_string()))?;
        Loader {
            source_name,
            robot: &robot,
        }
        .build(&doc)
    }
}

/// Validating reader over one parsed URDF.
struct Loader<'a> {
    source_name: &'a str,
    robot: &'a Robot,
}

impl Loader<'_> {
    fn build(&self, doc: &roxmltree::Document<'_>) -> Result<RobotGeometry, ModelError> {
        let base = self.link("base_link")?;
        let chassis = self.chassis(base)?;
        let mut modules = Vec::with_capacity(4);
        let mut wheel_inertia = Vec::with_capacity(4);
        let mut flipper_inertia = Vec::with_capacity(4);
        let mut wheel_radius = None;
        let mut wheel_width = None;
        let mut flipper_box = None;
        for id in ModuleId::ALL {
            let n = id.number();
            let wheel_joint = self.joint(
                &format!("wheel_joint_{n}"),
                JointType::Continuous,
                "base_link",
            )?;
            let wheel_link = self.link(&wheel_joint.child.link)?;
            let (radius, width) = self.cylinder(wheel_link)?;
            wheel_radius.get_or_insert(radius);
            wheel_width.get_or_insert(width);
            let flipper_joint = self.joint(
                &format!("flipper_joint_{n}"),
                JointType::Revolute,
                "base_link",
            )?;
            let flipper_link = self.link(&flipper_joint.child.link)?;
            flipper_box.get_or_insert(self.box_size(flipper_link)?);
            let tip_joint = self.joint(
                &format!("flipper_tip_joint_{n}"),
                JointType::Fixed,
                &flipper_link.name,
            )?;
            for joint in [wheel_joint, flipper_joint, tip_joint] {
                self.finite_origin(&format!("joint {}/origin", joint.name), &joint.origin)?;
            }
            let (arm, axis) = self.flipper_arm(flipper_joint, tip_joint)?;
            let wheel_limits = self.limits(wheel_joint, false)?;
            modules.push(TractionModule {
                id,
                pivot: Vector3::from(flipper_joint.origin.xyz.0),
                arm,
                flipper_axis: axis,
                flipper_limits: self.limits(flipper_joint, true)?,
                wheel_center: Vector3::from(wheel_joint.origin.xyz.0),
                wheel_velocity_limit: wheel_limits.velocity,
                wheel_effort_limit: wheel_limits.effort,
            });
            wheel_inertia.push(self.inertia(wheel_link)?);
            flipper_inertia.push(self.inertia(flipper_link)?);
        }
        let flipper_length = modules[0].arm.norm();
        for m in &modules {
            if (m.arm.norm() - flipper_length).abs() > 1e-9 {
                return Err(self.bad_joint(
                    &format!("flipper_tip_joint_{}", m.id.number()),
                    format!(
                        "flipper length {} differs from module 1's {flipper_length}",
                        m.arm.norm()
                    ),
                ));
            }
        }
        let mass = self
            .robot
            .links
            .iter()
            .map(|l| l.inertial.mass.value)
            .sum::<f64>();
        let modules: [TractionModule; 4] = to_array(modules);
        Ok(RobotGeometry {
            name: self.robot.name.clone(),
            chassis,
            modules,
            wheel_inertia: to_array(wheel_inertia),
            flipper_inertia: to_array(flipper_inertia),
            flipper_length,
            wheel_radius: wheel_radius.unwrap_or_default(),
            wheel_width: wheel_width.unwrap_or_default(),
            flipper_box: flipper_box.unwrap_or_default(),
            drive: self.drive(doc)?,
            sensors: SensorFrames {
                imu: self.sensor("imu_link")?,
                lidar: self.sensor("velodyne")?,
                laser: self.sensor("laser_link")?,
            },
            mass,
        })
    }

    fn link(&self, name: &str) -> Result<&Link, ModelError> {
        self.robot
            .links
            .iter()
            .find(|l| l.name == name)
            .ok_or_else(|| ModelError::MissingLink {
                source_name: self.source_name.to_string(),
                link: name.to_string(),
            })
    }

    fn bad_joint(&self, joint: &str, problem: String) -> ModelError {
        ModelError::BadJoint {
            source_name: self.source_name.to_string(),
            joint: joint.to_string(),
            problem,
        }
    }

    fn bad_element(&self, element: String, problem: String) -> ModelError {
        ModelError::BadElement {
            source_name: self.source_name.to_string(),
            element,
            problem,
        }
    }

    fn positive(&self, element: String, value: f64) -> Result<f64, ModelError> {
        if value.is_finite() && value > 0.0 {
            Ok(value)
        } else {
            Err(ModelError::NonPositive {
                source_name: self.source_name.to_string(),
                element,
                value,
            })
        }
    }

    /// The joint `name`, checked for its type and parent link.
    fn joint(&self, name: &str, kind: JointType, parent: &str) -> Result<&Joint, ModelError> {
        let joint = self
            .robot
            .joints
            .iter()
            .find(|j| j.name == name)
            .ok_or_else(|| self.bad_joint(name, "missing".into()))?;
        if joint.joint_type != kind {
            return Err(self.bad_joint(
                name,
                format!("must be {kind:?}, found {:?}", joint.joint_type),
            ));
        }
        if joint.parent.link != parent {
            return Err(self.bad_joint(
                name,
                format!("parent must be `{parent}`, found `{}`", joint.parent.link),
            ));
        }
        Ok(joint)
    }

    fn limits(&self, joint: &Joint, with_range: bool) -> Result<JointLimits, ModelError> {
        let l = &joint.limit;
        let velocity = self.positive(format!("joint {}/limit@velocity", joint.name), l.velocity)?;
        let effort = self.positive(format!("joint {}/limit@effort", joint.name), l.effort)?;
        if with_range && !(l.lower.is_finite() && l.upper.is_finite() && l.lower < l.upper) {
            return Err(self.bad_joint(
                &joint.name,
                format!(
                    "limit needs finite lower < upper, found {} .. {}",
                    l.lower, l.upper
                ),
            ));
        }
        Ok(JointLimits {
            lower: l.lower,
            upper: l.upper,
            velocity,
            effort,
        })
    }

    /// The flipper arm at angle 0 and the joint axis, both in base_link, checked against the
    /// angle convention (arm horizontal and outward, perpendicular to the axis, positive angle
    /// lowers the tip).
    fn flipper_arm(
        &self,
        flipper: &Joint,
        tip: &Joint,
    ) -> Result<(Vector3<f64>, Vector3<f64>), ModelError> {
        let frame = Pose::from_xyz_rpy(flipper.origin.xyz.0, flipper.origin.rpy.0);
        let arm = frame.rotation * Vector3::from(tip.origin.xyz.0);
        let d = self.positive(
            format!("joint {}/origin@xyz (flipper length)", tip.name),
            arm.norm(),
        )?;
        let axis_local = Vector3::from(flipper.axis.xyz.0);
        let axis_norm = self.positive(
            format!("joint {}/axis@xyz", flipper.name),
            axis_local.norm(),
        )?;
        let axis = frame.rotation * (axis_local / axis_norm);
        let convention = |problem: &str| {
            self.bad_joint(
                &flipper.name,
                format!("breaks the flipper angle convention: {problem}"),
            )
        };
        if arm.z.abs() > CONVENTION_TOL * d {
            return Err(convention("the arm is not horizontal at angle 0"));
        }
        if arm.x * flipper.origin.xyz.0[0] <= 0.0 {
            return Err(convention(
                "the arm must point outward (away from the body centre) at angle 0",
            ));
        }
        if arm.dot(&axis).abs() > CONVENTION_TOL * d {
            return Err(convention("the axis is not perpendicular to the arm"));
        }
        if axis.cross(&arm).z >= 0.0 {
            return Err(convention("a positive angle must turn the tip down"));
        }
        Ok((arm, axis))
    }

    fn collision_geometry<'l>(&self, link: &'l Link) -> Result<&'l Geometry, ModelError> {
        let collision = link.collision.first().ok_or_else(|| {
            self.bad_element(format!("link {}/collision", link.name), "missing".into())
        })?;
        let element = format!("link {}/collision/origin", link.name);
        self.finite_origin(&element, &collision.origin)?;
        Ok(&collision.geometry)
    }

    fn cylinder(&self, link: &Link) -> Result<(f64, f64), ModelError> {
        match self.collision_geometry(link)? {
            Geometry::Cylinder { radius, length } => Ok((
                self.positive(
                    format!("link {}/collision/cylinder@radius", link.name),
                    *radius,
                )?,
                self.positive(
                    format!("link {}/collision/cylinder@length", link.name),
                    *length,
                )?,
            )),
            other => Err(self.bad_element(
                format!("link {}/collision/geometry", link.name),
                format!("must be a cylinder, found {other:?}"),
            )),
        }
    }

    fn box_size(&self, link: &Link) -> Result<Vector3<f64>, ModelError> {
        match self.collision_geometry(link)? {
            Geometry::Box { size } => {
                for (axis, v) in ["x", "y", "z"].iter().zip(size.0) {
                    self.positive(format!("link {}/collision/box@size ({axis})", link.name), v)?;
                }
                Ok(Vector3::from(size.0))
            }
            other => Err(self.bad_element(
                format!("link {}/collision/geometry", link.name),
                format!("must be a box, found {other:?}"),
            )),
        }
    }

    /// `Ok` if every number of `origin` (xyz, m; rpy, rad) is finite; else names `element`.
    fn finite_origin(&self, element: &str, origin: &urdf_rs::Pose) -> Result<(), ModelError> {
        let (xyz, rpy) = (origin.xyz.0, origin.rpy.0);
        if xyz.iter().chain(&rpy).all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(self.bad_element(
                element.to_string(),
                format!("must be finite, found xyz {xyz:?} rpy {rpy:?}"),
            ))
        }
    }

    /// The inertial of `link`: a positive mass, a finite centre of mass and a positive
    /// definite inertia tensor (every physical one is; a simulator given another spins the
    /// body up from nothing).
    fn inertia(&self, link: &Link) -> Result<LinkInertia, ModelError> {
        let i = &link.inertial;
        let mass = self.positive(
            format!("link {}/inertial/mass@value", link.name),
            i.mass.value,
        )?;
        self.finite_origin(&format!("link {}/inertial/origin", link.name), &i.origin)?;
        let t = &i.inertia;
        for (name, v) in [("ixx", t.ixx), ("iyy", t.iyy), ("izz", t.izz)] {
            self.positive(format!("link {}/inertial/inertia@{name}", link.name), v)?;
        }
        let inertia = Matrix3::new(
            t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz,
        );
        if !inertia.iter().all(|v| v.is_finite()) || inertia.cholesky().is_none() {
            return Err(self.bad_element(
                format!("link {}/inertial/inertia", link.name),
                format!("must be a finite, positive definite tensor, found {inertia:?}"),
            ));
        }
        Ok(LinkInertia {
            mass,
            center_of_mass: Vector3::from(i.origin.xyz.0),
            inertia,
        })
    }

    fn chassis(&self, base: &Link) -> Result<Chassis, ModelError> {
        let collision = base
            .collision
            .iter()
            .find(|c| c.name.as_deref() == Some("chassis"))
            .or_else(|| base.collision.first())
            .ok_or_else(|| self.bad_element("link base_link/collision".into(), "missing".into()))?;
        let size = self.box_size(&Link {
            collision: vec![collision.clone()],
            ..base.clone()
        })?;
        let inertia = self.inertia(base)?;
        Ok(Chassis {
            size,
            box_pose: Pose::from_xyz_rpy(collision.origin.xyz.0, collision.origin.rpy.0),
            mass: inertia.mass,
            center_of_mass: inertia.center_of_mass,
            inertia: inertia.inertia,
        })
    }

    /// Pose in base_link of a sensor link fixed to base_link.
    fn sensor(&self, link: &str) -> Result<Pose, ModelError> {
        self.link(link)?;
        let joint = self
            .robot
            .joints
            .iter()
            .find(|j| j.child.link == link)
            .ok_or_else(|| self.bad_joint(&format!("<joint to {link}>"), "missing".into()))?;
        let joint = self.joint(&joint.name, JointType::Fixed, "base_link")?;
        self.finite_origin(&format!("joint {}/origin", joint.name), &joint.origin)?;
        Ok(Pose::from_xyz_rpy(joint.origin.xyz.0, joint.origin.rpy.0))
    }

    fn drive(&self, doc: &roxmltree::Document<'_>) -> Result<SkidSteerParams, ModelError> {
        let node = doc
            .root_element()
            .children()
            .find(|n| n.has_tag_name("rosi_drive"))
            .ok_or_else(|| self.bad_element("rosi_drive".into(), "missing".into()))?;
        let attr = |name: &str| -> Result<f64, ModelError> {
            let element = format!("rosi_drive@{name}");
            let text = node
                .attribute(name)
                .ok_or_else(|| self.bad_element(element.clone(), "missing".into()))?;
            let value = text
                .trim()
                .parse::<f64>()
                .map_err(|e| self.bad_element(element.clone(), format!("`{text}`: {e}")))?;
            self.positive(element, value)
        };
        let lambda = attr("lambda")?;
        if lambda > 1.0 {
            return Err(self.bad_element(
                "rosi_drive@lambda".into(),
                format!("must lie in (0, 1], got {lambda}"),
            ));
        }
        Ok(SkidSteerParams {
            lambda,
            y_icr: attr("y_icr")?,
            effective_wheel_radius: attr("effective_wheel_radius")?,
            max_linear_speed: attr("max_linear_speed")?,
        })
    }
}

/// Converts a vector known to hold four items (one per module) into an array.
fn to_array<T: Copy>(v: Vec<T>) -> [T; 4] {
    [v[0], v[1], v[2], v[3]]
}
