//! ROSI as rapier bodies: the chassis (with the wheels rigidly on it) and four flipper arms on
//! revolute multibody joints driven as velocity motors.
//!
//! Everything is taken from [`RobotGeometry`]: the chassis box, mass and inertia; per module
//! the wheel cylinder at `wheel_center` and the flipper pivot, arm, axis, limits, mass and
//! inertia. The wheels do not spin as bodies: the whole drive is the surface velocity of the
//! track colliders (see [`crate::tracks`]), so their mass and inertia are added to the chassis.
//! Each flipper's collider is the convex hull of its track loop: a pulley of the wheel radius
//! at the pivot and one of half the arm thickness whose far side is at the flipper length.

use crate::convert::{rot_from_rapier, vec_to_rapier};
use crate::error::SimError;
use crate::tracks::track_user_data;
use nalgebra::{Matrix3, Rotation3, Unit, Vector3};
use rapier3d::parry::mass_properties::MassProperties;
use rapier3d::prelude::*;
use rosi_kinematics::{LinkInertia, Pose, RobotGeometry};

/// Collision group of the robot's own colliders.
pub(crate) const ROBOT_GROUP: Group = Group::GROUP_1;
/// Friction of the robot's colliders; with the terrain's `Min` combine rule the effective
/// coefficient is the scenario's ground friction.
const TRACK_FRICTION: f32 = 2.0;
/// Points per pulley circle of a flipper's convex hull.
const PULLEY_SEGMENTS: usize = 8;
/// Damping of the flipper velocity motors (rapier's force-based model), N m s/rad: meant as a
/// stiff geared servo, whose speed would sag by at most 0.002 rad/s at its torque limit. With
/// the world's 2 solver iterations the multibody motor does not converge that far: a loaded
/// flipper creeps (see the crate docs' limits of the model), whatever this damping.
const FLIPPER_MOTOR_DAMPING: f32 = 1.0e5;
/// Gap between the robot's lowest point and the ground when it is placed, m.
const SPAWN_GAP: f64 = 0.005;

/// Handles of the robot's bodies, colliders and joints.
#[derive(Debug, Clone)]
pub(crate) struct Robot {
    /// The chassis body (base_link), with the wheels on it.
    pub chassis: RigidBodyHandle,
    /// The chassis box collider.
    pub chassis_collider: ColliderHandle,
    /// The wheel colliders (on the chassis body), module order.
    pub wheel_colliders: [ColliderHandle; 4],
    /// The flipper bodies, module order; each body frame is base_link's orientation turned by
    /// the flipper angle about the flipper axis, its origin at the pivot.
    pub flippers: [RigidBodyHandle; 4],
    /// The flipper joints (the chassis is the multibody's root), module order.
    pub joints: [MultibodyJointHandle; 4],
}

/// The contact-free interaction groups of the robot's colliders.
fn robot_groups() -> InteractionGroups {
    InteractionGroups::new(ROBOT_GROUP, !ROBOT_GROUP, InteractionTestMode::And)
}

/// Mass properties of a link given in a frame placed at `pose` in the body frame.
fn link_mass(inertia: &LinkInertia, pose: &Pose) -> MassProperties {
    let r = pose.rotation.matrix();
    let com = pose.transform_point(&inertia.center_of_mass);
    let tensor: Matrix3<f64> = r * inertia.inertia * r.transpose();
    let cols = tensor.map(|v| v as f32);
    let m = rapier3d::math::Matrix::from_cols_array(&[
        cols[(0, 0)],
        cols[(1, 0)],
        cols[(2, 0)],
        cols[(0, 1)],
        cols[(1, 1)],
        cols[(2, 1)],
        cols[(0, 2)],
        cols[(1, 2)],
        cols[(2, 2)],
    ]);
    MassProperties::with_inertia_matrix(vec_to_rapier(&com), inertia.mass as f32, m)
}

/// The rotation of flipper `i` at angle `theta` relative to base_link.
pub(crate) fn flipper_rotation(axis: &Vector3<f64>, theta: f64) -> Rotation3<f64> {
    Rotation3::from_axis_angle(&Unit::new_normalize(*axis), theta)
}

/// Points of the flipper's track loop in its body frame (at angle 0 it is base_link's
/// orientation, origin at the pivot).
fn track_loop(geometry: &RobotGeometry, arm: &Vector3<f64>) -> Vec<Vector> {
    let dir = arm.normalize();
    let up = Vector3::z();
    let r_pivot = geometry.wheel_radius;
    let r_tip = geometry.tip_pulley_radius();
    let tip_center = dir * (geometry.flipper_length - r_tip);
    let half_width = geometry.flipper_box.y / 2.0;
    let mut points = Vec::with_capacity(4 * PULLEY_SEGMENTS);
    for (center, radius) in [(Vector3::zeros(), r_pivot), (tip_center, r_tip)] {
        for k in 0..PULLEY_SEGMENTS {
            let a = std::f64::consts::TAU * k as f64 / PULLEY_SEGMENTS as f64;
            let p = center + (dir * a.cos() + up * a.sin()) * radius;
            for y in [-half_width, half_width] {
                points.push(vec_to_rapier(&(p + Vector3::y() * y)));
            }
        }
    }
    points
}

impl Robot {
    /// Builds the robot with base_link at `base` and the flippers at `angles` (rad).
    pub(crate) fn build(
        world: &mut PhysicsWorld,
        geometry: &RobotGeometry,
        base: &Pose,
        angles: &[f64; 4],
    ) -> Result<Robot, SimError> {
        let chassis_geom = &geometry.chassis;
        let chassis_inertia = LinkInertia {
            mass: chassis_geom.mass,
            center_of_mass: chassis_geom.center_of_mass,
            inertia: chassis_geom.inertia,
        };
        let mut mass = link_mass(&chassis_inertia, &Pose::identity());
        for (module, wheel) in geometry.modules.iter().zip(&geometry.wheel_inertia) {
            let at = Pose::new(module.wheel_center, Rotation3::identity());
            mass += link_mass(wheel, &at);
        }
        let chassis = world.insert_body(
            RigidBodyBuilder::dynamic()
                .pose(crate::convert::pose_to_rapier(base))
                .additional_mass_properties(mass)
                .can_sleep(false),
        );
        let half = chassis_geom.size / 2.0;
        let chassis_collider = world.insert_collider(
            ColliderBuilder::cuboid(half.x as f32, half.y as f32, half.z as f32)
                .position(crate::convert::pose_to_rapier(&chassis_geom.box_pose))
                .density(0.0)
                .friction(TRACK_FRICTION)
                .collision_groups(robot_groups()),
            Some(chassis),
        );
        let mut wheels = Vec::with_capacity(4);
        let mut flippers = Vec::with_capacity(4);
        let mut joints = Vec::with_capacity(4);
        for (i, module) in geometry.modules.iter().enumerate() {
            // The wheel: a cylinder (rapier's cylinders are along y, like the wheel axis).
            let wheel = world.insert_collider(
                ColliderBuilder::cylinder(
                    (geometry.wheel_width / 2.0) as f32,
                    geometry.wheel_radius as f32,
                )
                .translation(vec_to_rapier(&module.wheel_center))
                .density(0.0)
                .friction(TRACK_FRICTION)
                .collision_groups(robot_groups())
                .active_hooks(ActiveHooks::MODIFY_SOLVER_CONTACTS)
                .user_data(track_user_data(i)),
                Some(chassis),
            );
            wheels.push(wheel);
            // The flipper arm.
            let local = Pose::new(
                module.pivot,
                flipper_rotation(&module.flipper_axis, angles[i]),
            );
            let world_pose = base.compose(&local);
            let joint_frame = Rotation3::from_basis_unchecked(&[
                module.arm.normalize(),
                module.flipper_axis,
                module.arm.normalize().cross(&module.flipper_axis),
            ]);
            let flipper_mass = link_mass(
                &geometry.flipper_inertia[i],
                &Pose::new(Vector3::zeros(), joint_frame),
            );
            let flipper = world.insert_body(
                RigidBodyBuilder::dynamic()
                    .pose(crate::convert::pose_to_rapier(&world_pose))
                    .additional_mass_properties(flipper_mass)
                    .can_sleep(false),
            );
            let hull = ColliderBuilder::convex_hull(&track_loop(geometry, &module.arm));
            let hull = hull.ok_or_else(|| {
                SimError::InvalidModel("degenerate flipper track geometry".to_string())
            })?;
            {
                world.insert_collider(
                    hull.density(0.0)
                        .friction(TRACK_FRICTION)
                        .collision_groups(robot_groups())
                        .active_hooks(ActiveHooks::MODIFY_SOLVER_CONTACTS)
                        .user_data(track_user_data(i)),
                    Some(flipper),
                );
            }
            let limits = module.flipper_limits;
            let joint = RevoluteJointBuilder::new(vec_to_rapier(&module.flipper_axis))
                .local_anchor1(vec_to_rapier(&module.pivot))
                .local_anchor2(Vector::ZERO)
                .contacts_enabled(false)
                .limits([limits.lower as f32, limits.upper as f32])
                .motor_model(MotorModel::ForceBased)
                .motor_velocity(0.0, FLIPPER_MOTOR_DAMPING)
                .motor_max_force(limits.effort as f32);
            // Multibody (reduced-coordinate) joints: a 2 kg arm between the 52 kg chassis and
            // the ground makes impulse joints converge too slowly to lift the robot.
            if let Some(joint) = world.insert_multibody_joint(chassis, flipper, joint) {
                joints.push(joint);
            }
            flippers.push(flipper);
        }
        // A multibody starts at zero joint coordinates: turn each flipper to its initial angle.
        for (joint, &theta) in joints.iter().zip(angles) {
            if let Some((multibody, id)) = world.multibody_joints.get_mut(*joint) {
                if let Some(link) = multibody.link_mut(id) {
                    link.joint.apply_displacement(&[theta as f32]);
                }
                multibody.forward_kinematics(&world.bodies, true);
                multibody.update_rigid_bodies(&mut world.bodies, true);
            }
        }
        let model = |what: &str| SimError::InvalidModel(format!("could not build the {what}"));
        Ok(Robot {
            chassis,
            chassis_collider,
            wheel_colliders: wheels.try_into().map_err(|_| model("wheel colliders"))?,
            flippers: flippers.try_into().map_err(|_| model("flipper bodies"))?,
            joints: joints.try_into().map_err(|_| model("flipper joints"))?,
        })
    }

    /// Height of base_link above the robot's lowest point for a level robot with the flippers
    /// at `angles`, plus the spawn gap, m.
    pub(crate) fn spawn_height(geometry: &RobotGeometry, angles: &[f64; 4]) -> f64 {
        let wheel_low = geometry
            .modules
            .iter()
            .map(|m| m.wheel_center.z - geometry.wheel_radius)
            .fold(f64::INFINITY, f64::min);
        let chassis_low = geometry.chassis.box_pose.translation.z - geometry.chassis.size.z / 2.0;
        let flipper_low = geometry
            .modules
            .iter()
            .zip(angles)
            .flat_map(|(m, &theta)| {
                let r = flipper_rotation(&m.flipper_axis, theta);
                track_loop(geometry, &m.arm)
                    .into_iter()
                    .map(move |p| m.pivot.z + (r * crate::convert::vec_from_rapier(p)).z)
            })
            .fold(f64::INFINITY, f64::min);
        -(wheel_low.min(chassis_low).min(flipper_low)) + SPAWN_GAP
    }

    /// The flipper angles, rad (project convention), from the joint frames.
    pub(crate) fn flipper_angles(
        &self,
        world: &PhysicsWorld,
        geometry: &RobotGeometry,
    ) -> [f64; 4] {
        let chassis = rot_from_rapier(world.bodies[self.chassis].rotation());
        std::array::from_fn(|i| {
            let flipper = rot_from_rapier(world.bodies[self.flippers[i]].rotation());
            let relative = chassis.inverse() * flipper;
            let axis = geometry.modules[i].flipper_axis;
            // Angle of the relative rotation about the flipper axis (it has no other component
            // beyond the joint's tiny constraint error).
            let arm = geometry.modules[i].arm.normalize();
            let turned = relative * arm;
            let normal = axis.cross(&arm);
            // A positive rotation about `axis` turns `arm` toward `axis x arm`.
            turned.dot(&normal).atan2(turned.dot(&arm))
        })
    }

    /// The flipper angular speeds relative to the chassis about their axes, rad/s.
    pub(crate) fn flipper_speeds(
        &self,
        world: &PhysicsWorld,
        geometry: &RobotGeometry,
    ) -> [f64; 4] {
        let chassis = &world.bodies[self.chassis];
        let rot = rot_from_rapier(chassis.rotation());
        let w_chassis = crate::convert::vec_from_rapier(chassis.angvel());
        std::array::from_fn(|i| {
            let w = crate::convert::vec_from_rapier(world.bodies[self.flippers[i]].angvel());
            (w - w_chassis).dot(&(rot * geometry.modules[i].flipper_axis))
        })
    }

    /// Sets the flipper motors' target speeds, rad/s (positive lowers the tip).
    pub(crate) fn set_flipper_speeds(&self, world: &mut PhysicsWorld, speeds: &[f64; 4]) {
        for (joint, &speed) in self.joints.iter().zip(speeds) {
            let link = world
                .multibody_joints
                .get_mut(*joint)
                .and_then(|(multibody, id)| multibody.link_mut(id));
            if let Some(link) = link {
                link.joint.data.set_motor_velocity(
                    JointAxis::AngX,
                    speed as f32,
                    FLIPPER_MOTOR_DAMPING,
                );
            }
        }
        world.wake_up(self.chassis, true);
    }
}
