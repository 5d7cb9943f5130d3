//! The typed robot model: every dimension, mass and limit of ROSI, read from the URDF.

use crate::pose::Pose;
use nalgebra::{Matrix3, Vector3};

/// One of the four traction modules, numbered as in the ROSI challenge.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ModuleId {
    /// Module 1, front-right.
    FrontRight = 1,
    /// Module 2, rear-right.
    RearRight = 2,
    /// Module 3, front-left.
    FrontLeft = 3,
    /// Module 4, rear-left.
    RearLeft = 4,
}

impl ModuleId {
    /// The four modules in their numbering order; arrays of per-module values use this order.
    pub const ALL: [ModuleId; 4] = [
        ModuleId::FrontRight,
        ModuleId::RearRight,
        ModuleId::FrontLeft,
        ModuleId::RearLeft,
    ];

    /// The module number, 1 to 4.
    pub fn number(self) -> u8 {
        self as u8
    }

    /// The index, 0 to 3, of the module in per-module arrays.
    pub fn index(self) -> usize {
        self as usize - 1
    }

    /// The module with number `n` (1 to 4).
    pub fn from_number(n: u8) -> Option<ModuleId> {
        Self::ALL.get(usize::from(n).checked_sub(1)?).copied()
    }

    /// Whether the module is at the front (x > 0).
    pub fn is_front(self) -> bool {
        matches!(self, ModuleId::FrontRight | ModuleId::FrontLeft)
    }

    /// Whether the module is on the left (y > 0).
    pub fn is_left(self) -> bool {
        matches!(self, ModuleId::FrontLeft | ModuleId::RearLeft)
    }
}

/// Limits of a revolute joint, in the project's angle convention.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Lowest angle, rad.
    pub lower: f64,
    /// Highest angle, rad.
    pub upper: f64,
    /// Largest speed magnitude, rad/s.
    pub velocity: f64,
    /// Largest torque magnitude, N m.
    pub effort: f64,
}

impl JointLimits {
    /// Whether `angle` lies within `[lower, upper]`.
    pub fn contains(&self, angle: f64) -> bool {
        (self.lower..=self.upper).contains(&angle)
    }

    /// `angle` clamped into `[lower, upper]`.
    pub fn clamp(&self, angle: f64) -> f64 {
        angle.clamp(self.lower, self.upper)
    }
}

/// One traction module: a wheel and a tracked flipper arm turning about the same axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TractionModule {
    /// Which module this is.
    pub id: ModuleId,
    /// Flipper pivot (on the wheel axis) in base_link, m.
    pub pivot: Vector3<f64>,
    /// The flipper arm from pivot to tip contact at angle 0, in base_link, m (horizontal,
    /// pointing outward; its norm is the flipper length d).
    pub arm: Vector3<f64>,
    /// Unit flipper joint axis in base_link: a positive angle turns the arm about it.
    pub flipper_axis: Vector3<f64>,
    /// Flipper joint limits.
    pub flipper_limits: JointLimits,
    /// Wheel centre in base_link, m.
    pub wheel_center: Vector3<f64>,
    /// Largest wheel speed magnitude, rad/s.
    pub wheel_velocity_limit: f64,
    /// Largest wheel torque magnitude, N m.
    pub wheel_effort_limit: f64,
}

/// The chassis box and its inertia.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Chassis {
    /// Full box size along x, y, z, m.
    pub size: Vector3<f64>,
    /// Pose of the box centre in base_link.
    pub box_pose: Pose,
    /// Mass of the chassis link alone, kg.
    pub mass: f64,
    /// Centre of mass of the chassis link in base_link, m.
    pub center_of_mass: Vector3<f64>,
    /// Inertia tensor of the chassis link about its centre of mass, kg m^2.
    pub inertia: Matrix3<f64>,
}

/// Mass properties of a link other than the chassis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkInertia {
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass in the link frame, m.
    pub center_of_mass: Vector3<f64>,
    /// Inertia tensor about the centre of mass, in the link frame, kg m^2.
    pub inertia: Matrix3<f64>,
}

/// Parameters of the skid-steer ICR model (ROSI challenge scripts):
/// `v = lambda r (w_r + w_l) / 2`, `omega = lambda r (w_r - w_l) / (2 y_icr)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SkidSteerParams {
    /// Traction efficiency factor (dimensionless, in (0, 1]).
    pub lambda: f64,
    /// Lateral distance of each side's instantaneous centre of rotation from the centre line, m.
    pub y_icr: f64,
    /// Effective rolling radius of the wheels, m.
    pub effective_wheel_radius: f64,
    /// Largest forward speed of the robot, m/s.
    pub max_linear_speed: f64,
}

/// Poses of the sensors in base_link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorFrames {
    /// The IMU (`imu_link`).
    pub imu: Pose,
    /// The Velodyne VLP-16 (`velodyne`).
    pub lidar: Pose,
    /// The 2D laser that profiles the terrain ahead (`laser_link`); its scan plane is its x-y plane.
    pub laser: Pose,
}

/// The whole robot model. Built from `assets/rosi.urdf` (see [`RobotGeometry::rosi`]); no crate
/// of the framework writes these numbers again.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotGeometry {
    /// Robot name from the URDF.
    pub name: String,
    /// Chassis box and its mass properties.
    pub chassis: Chassis,
    /// The traction modules, in [`ModuleId::ALL`] order.
    pub modules: [TractionModule; 4],
    /// Mass properties of each wheel link, in module order.
    pub wheel_inertia: [LinkInertia; 4],
    /// Mass properties of each flipper link (in its joint frame), in module order.
    pub flipper_inertia: [LinkInertia; 4],
    /// Flipper length d, pivot to tip contact, m (the same for all four).
    pub flipper_length: f64,
    /// Wheel radius (collision cylinder), m.
    pub wheel_radius: f64,
    /// Wheel width (collision cylinder length), m.
    pub wheel_width: f64,
    /// Flipper arm collision box size (length, width, thickness), m.
    pub flipper_box: Vector3<f64>,
    /// Skid-steer model parameters.
    pub drive: SkidSteerParams,
    /// Sensor mounts.
    pub sensors: SensorFrames,
    /// Total mass of all links, kg.
    pub mass: f64,
}

impl RobotGeometry {
    /// The module with the given id.
    pub fn module(&self, id: ModuleId) -> &TractionModule {
        &self.modules[id.index()]
    }

    /// L: longitudinal distance between front and rear flipper pivots, m.
    pub fn pivot_length(&self) -> f64 {
        self.module(ModuleId::FrontRight).pivot.x - self.module(ModuleId::RearRight).pivot.x
    }

    /// W: lateral distance between left and right flipper pivots, m.
    pub fn pivot_width(&self) -> f64 {
        self.module(ModuleId::FrontLeft).pivot.y - self.module(ModuleId::FrontRight).pivot.y
    }

    /// Distance between left and right wheel centres, m.
    pub fn track_width(&self) -> f64 {
        self.module(ModuleId::FrontLeft).wheel_center.y
            - self.module(ModuleId::FrontRight).wheel_center.y
    }

    /// Flipper limits (the same joint type on all four modules; module 1's are returned).
    pub fn flipper_limits(&self) -> JointLimits {
        self.modules[0].flipper_limits
    }

    /// Radius of a flipper's tip pulley, m: half the flipper's thickness. Its track runs
    /// around this pulley, its outer side at the tip contact (`flipper_length` from the pivot),
    /// and around the wheel at the pivot.
    pub fn tip_pulley_radius(&self) -> f64 {
        self.flipper_box.z / 2.0
    }

    /// The flipper angle, rad, past which module `id`'s flipper reaches below the floor its
    /// wheels stand on (the plane `wheel_radius` under the wheel centre, base_link level):
    /// its tip pulley's lowest point is then `(d - r) sin(theta) + r` below the pivot, with `d`
    /// the flipper length and `r` the pulley's radius, against the floor's depth there.
    ///
    /// On level ground a robot whose four flippers are below this angle rests on its wheels; a
    /// flipper past it carries part of the robot. `None` when the flipper cannot reach the
    /// floor at any angle. ROSI: asin(0.08 / 0.40) = 11.5 deg.
    pub fn flipper_floor_angle(&self, id: ModuleId) -> Option<f64> {
        let module = self.module(id);
        let r = self.tip_pulley_radius();
        let floor_depth = module.pivot.z - (module.wheel_center.z - self.wheel_radius);
        let sine = (floor_depth - r) / (self.flipper_length - r);
        (-1.0..=1.0).contains(&sine).then(|| sine.asin())
    }
}
