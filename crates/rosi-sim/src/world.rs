//! The simulator: the rapier world of ROSI, its commands, its clock and its sensors.

use crate::config::{FlipperDrive, SERVO_GAIN, SERVO_LEAD, SimConfig};
use crate::convert::{pose_from_rapier, vec_from_rapier, vec_to_rapier};
use crate::error::{SimError, check_speed};
use crate::robot::Robot;
use crate::scenario::{Scenario, Terrain};
use crate::sensors::{Encoders, ImuSensor, Laser, Lidar, Schedule, check_rate};
use crate::state::RobotState;
use crate::tracks::Tracks;
use nalgebra::{Rotation3, Vector3};
use rapier3d::parry::query;
use rapier3d::prelude::*;
use rosi_bus::{GroundTruth, Header, Imu, JointState, LaserScan, PointCloud, PoseMsg, TwistMsg};
use rosi_kinematics::{Pose, RobotGeometry, SkidSteer, Twist};

/// Noise streams of the sensors (one per sensor, so adding one does not change the others).
const ENCODER_STREAM: u64 = 1;
const IMU_STREAM: u64 = 2;
const LIDAR_STREAM: u64 = 3;
const LASER_STREAM: u64 = 4;

/// Which readings a [`Sim::step`] produced.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Readings {
    /// A new [`Sim::joint_state`].
    pub joint_state: bool,
    /// A new [`Sim::imu`].
    pub imu: bool,
    /// A new [`Sim::ground_truth`].
    pub ground_truth: bool,
    /// A new complete sweep in [`Sim::point_cloud`].
    pub point_cloud: bool,
    /// A new [`Sim::laser_scan`].
    pub laser_scan: bool,
}

/// The deterministic, headless simulation of ROSI in one scenario.
///
/// [`Sim::step`] advances one physics step of fixed length and owns simulated time. Commands
/// hold until changed. The same configuration (seed included) and command sequence give a
/// bitwise-identical run (rapier's `enhanced-determinism`, one thread).
///
/// ```
/// use rosi_sim::{Scenario, ScenarioKind, SensorConfig, Sim, SimConfig};
///
/// let config = SimConfig::new(Scenario::new(ScenarioKind::Flat))
///     .with_sensors(SensorConfig::default().without_ray_sensors());
/// let mut sim = Sim::new(config)?;
/// sim.set_body_velocity(0.3, 0.0)?;
/// for _ in 0..100 {
///     sim.step();
/// }
/// assert!(sim.pose().translation.x > 0.05);
/// # Ok::<(), rosi_sim::SimError>(())
/// ```
pub struct Sim {
    world: PhysicsWorld,
    tracks: Tracks,
    robot: Robot,
    terrain: Terrain,
    geometry: RobotGeometry,
    scenario: Scenario,
    dt_ns: u64,
    time_ns: u64,
    wheel_speeds: [f64; 4],
    wheel_angles: [f64; 4],
    /// Commanded flipper speeds, rad/s, before the servos' soft limits.
    flipper_speeds: [f64; 4],
    flipper_drive: FlipperDrive,
    /// The angle each flipper's [`FlipperDrive::Servo`] loop holds, rad.
    servo_targets: [f64; 4],
    state: RobotState,
    encoders: Encoders,
    imu: ImuSensor,
    ground_truth_schedule: Schedule,
    ground_truth: GroundTruth,
    lidar: Option<Lidar>,
    laser: Option<Laser>,
}

impl std::fmt::Debug for Sim {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Sim")
            .field("scenario", &self.scenario)
            .field("time_ns", &self.time_ns)
            .field("dt_ns", &self.dt_ns)
            .finish_non_exhaustive()
    }
}

impl Sim {
    /// A simulation of ROSI ([`RobotGeometry::rosi`]) configured by `config`.
    pub fn new(config: SimConfig) -> Result<Sim, SimError> {
        Self::with_geometry(config, RobotGeometry::rosi())
    }

    /// A simulation of the robot `geometry` configured by `config`.
    pub fn with_geometry(config: SimConfig, geometry: RobotGeometry) -> Result<Sim, SimError> {
        config.scenario.validate()?;
        config.sensors.validate()?;
        let dt_ns = config.step_ns()?;
        for (i, &theta) in config.initial_flipper_angles.iter().enumerate() {
            let limits = geometry.modules[i].flipper_limits;
            if !(theta.is_finite() && limits.contains(theta)) {
                return Err(SimError::invalid(
                    "initial flipper angle (rad)",
                    theta,
                    format!(
                        "must lie within the joint limits [{}, {}]",
                        limits.lower, limits.upper
                    ),
                ));
            }
        }
        for (name, v) in [
            ("start x (m)", config.start.x),
            ("start y (m)", config.start.y),
            ("start yaw (rad)", config.start.yaw),
        ] {
            if !v.is_finite() {
                return Err(SimError::invalid(name, v, "must be finite"));
            }
        }
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -crate::sensors::GRAVITY as f32);
        world.integration_parameters.dt = (dt_ns as f64 * 1e-9) as f32;
        world.integration_parameters.friction_model = FrictionModel::Coulomb;
        world.integration_parameters.num_solver_iterations = 2;
        let terrain = config.scenario.build(&mut world);
        let height = Robot::spawn_height(&geometry, &config.initial_flipper_angles);
        let base = Pose::new(
            Vector3::new(config.start.x, config.start.y, height),
            Rotation3::from_axis_angle(&Vector3::z_axis(), config.start.yaw),
        );
        let robot = Robot::build(&mut world, &geometry, &base, &config.initial_flipper_angles)?;
        let sensors = &config.sensors;
        let seed = config.seed;
        let mut sim = Sim {
            encoders: Encoders::new(sensors.encoders, seed, ENCODER_STREAM)?,
            imu: ImuSensor::new(sensors.imu, seed, IMU_STREAM)?,
            ground_truth_schedule: Schedule::new(check_rate(
                "ground-truth rate (Hz)",
                sensors.ground_truth_rate_hz,
            )?),
            ground_truth: GroundTruth::default(),
            lidar: sensors
                .lidar
                .map(|c| Lidar::new(c, seed, LIDAR_STREAM))
                .transpose()?,
            laser: sensors
                .laser
                .map(|c| Laser::new(c, seed, LASER_STREAM))
                .transpose()?,
            world,
            tracks: Tracks::default(),
            robot,
            terrain,
            scenario: config.scenario,
            dt_ns,
            time_ns: 0,
            wheel_speeds: [0.0; 4],
            wheel_angles: [0.0; 4],
            flipper_speeds: [0.0; 4],
            flipper_drive: config.flipper_drive,
            servo_targets: config.initial_flipper_angles,
            state: RobotState {
                time_ns: 0,
                base,
                linvel: Vector3::zeros(),
                angvel: Vector3::zeros(),
                flipper_angles: config.initial_flipper_angles,
                flipper_speeds: [0.0; 4],
                wheel_angles: [0.0; 4],
                wheel_speeds: [0.0; 4],
            },
            geometry,
        };
        sim.sample();
        Ok(sim)
    }

    /// Commands the four wheel (track) speeds, rad/s, module order; positive drives forward.
    /// Each must be finite and within the model's wheel velocity limit.
    pub fn set_wheel_speeds(&mut self, speeds: [f64; 4]) -> Result<(), SimError> {
        for (module, &w) in self.geometry.modules.iter().zip(&speeds) {
            check_speed("wheel speed (rad/s)", w, module.wheel_velocity_limit)?;
        }
        self.wheel_speeds = speeds;
        let r = self.geometry.drive.effective_wheel_radius;
        self.tracks.surface_speed = speeds.map(|w| (w * r) as f32);
        Ok(())
    }

    /// Commands the body velocity `v` (m/s, forward) and `omega` (rad/s, about z, left
    /// positive) through the skid-steer model's wheel speeds ([`SkidSteer::wheel_speeds`]).
    /// `|v|` must not exceed the robot's maximum linear speed, nor the resulting wheel speeds
    /// their limit.
    pub fn set_body_velocity(&mut self, v: f64, omega: f64) -> Result<(), SimError> {
        check_speed(
            "linear speed (m/s)",
            v,
            self.geometry.drive.max_linear_speed,
        )?;
        if !omega.is_finite() {
            return Err(SimError::invalid(
                "angular speed (rad/s)",
                omega,
                "must be finite",
            ));
        }
        let sides = SkidSteer::from_geometry(&self.geometry).wheel_speeds(v, omega);
        self.set_wheel_speeds(sides.per_module())
    }

    /// Commands the four flipper speeds, rad/s, module order; positive lowers the tip. Each must
    /// be finite and within the joint's velocity limit. The joints' angle limits and torque
    /// limit are those of the model, enforced by the joint.
    pub fn set_flipper_speeds(&mut self, speeds: [f64; 4]) -> Result<(), SimError> {
        for (module, &s) in self.geometry.modules.iter().zip(&speeds) {
            check_speed("flipper speed (rad/s)", s, module.flipper_limits.velocity)?;
        }
        self.flipper_speeds = speeds;
        Ok(())
    }

    /// The servos' soft limits: each flipper runs at its commanded speed (with
    /// [`FlipperDrive::Servo`], corrected toward the angle its loop holds), cut down so that it
    /// does not pass its joint limit within the next step, and driven back onto the limit when
    /// a load has pushed it past (as a position-limited servo does). Without this the joint
    /// limit constraint alone lets a loaded or fast arm overshoot by a few milliradians.
    fn apply_flipper_speeds(&mut self) {
        let dt = self.dt();
        let speeds = std::array::from_fn(|i| {
            let limits = self.geometry.modules[i].flipper_limits;
            let angle = self.state.flipper_angles[i];
            let commanded = self.flipper_speeds[i];
            let speed = match self.flipper_drive {
                FlipperDrive::Motor => commanded,
                FlipperDrive::Servo => {
                    let held = (self.servo_targets[i] + commanded * dt)
                        .clamp(angle - SERVO_LEAD, angle + SERVO_LEAD);
                    self.servo_targets[i] = held;
                    (commanded + SERVO_GAIN * (held - angle))
                        .clamp(-limits.velocity, limits.velocity)
                }
            };
            speed
                .min((limits.upper - angle) / dt)
                .max((limits.lower - angle) / dt)
        });
        self.robot.set_flipper_speeds(&mut self.world, &speeds);
    }

    /// Advances one physics step and takes the readings that are due.
    pub fn step(&mut self) -> Readings {
        self.apply_flipper_speeds();
        self.world.step_with_events(&self.tracks, &());
        self.time_ns += self.dt_ns;
        let dt = self.dt();
        for (angle, w) in self.wheel_angles.iter_mut().zip(&self.wheel_speeds) {
            *angle += w * dt;
        }
        self.sample()
    }

    /// Reads the state and updates every sensor.
    fn sample(&mut self) -> Readings {
        let chassis = &self.world.bodies[self.robot.chassis];
        let base = pose_from_rapier(chassis.position());
        let dt = self.dt();
        self.state = RobotState {
            time_ns: self.time_ns,
            base,
            linvel: vec_from_rapier(chassis.velocity_at_point(vec_to_rapier(&base.translation))),
            angvel: vec_from_rapier(chassis.angvel()),
            flipper_angles: self.robot.flipper_angles(&self.world, &self.geometry),
            flipper_speeds: self.robot.flipper_speeds(&self.world, &self.geometry),
            wheel_angles: self.wheel_angles,
            wheel_speeds: self.wheel_speeds,
        };
        let mut readings = Readings {
            joint_state: self.encoders.update(&self.state),
            imu: self.imu.update(&self.state, dt),
            ground_truth: self.ground_truth_schedule.due(self.time_ns),
            ..Readings::default()
        };
        if readings.ground_truth {
            let seq = self.ground_truth.header.seq + 1;
            self.ground_truth = GroundTruth {
                header: Header {
                    stamp_ns: self.time_ns,
                    seq,
                },
                pose: PoseMsg::from(&self.state.base),
                twist: TwistMsg::from(&self.twist()),
            };
        }
        if let Some(lidar) = &mut self.lidar {
            readings.point_cloud = lidar.update(&self.world, self.time_ns, &base);
        }
        if let Some(laser) = &mut self.laser {
            readings.laser_scan = laser.update(&self.world, self.time_ns, &base);
        }
        readings
    }

    /// Simulated time, ns since the start.
    pub fn time_ns(&self) -> u64 {
        self.time_ns
    }

    /// Length of a physics step, s.
    pub fn dt(&self) -> f64 {
        self.dt_ns as f64 * 1e-9
    }

    /// Length of a physics step, ns.
    pub fn dt_ns(&self) -> u64 {
        self.dt_ns
    }

    /// The robot model.
    pub fn geometry(&self) -> &RobotGeometry {
        &self.geometry
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The inspection point of the `inspection` scenario (world frame, m, on the floor).
    pub fn inspection_point(&self) -> Option<Vector3<f64>> {
        self.terrain.inspection_point
    }

    /// Ground-truth pose of base_link in the world frame.
    pub fn pose(&self) -> Pose {
        self.state.base
    }

    /// Ground-truth twist of base_link in the world frame: the velocity of its origin (m/s)
    /// and the chassis' angular velocity (rad/s).
    pub fn twist(&self) -> Twist {
        Twist::new(self.state.linvel, self.state.angvel)
    }

    /// True flipper angles, rad (project convention), module order.
    pub fn flipper_angles(&self) -> [f64; 4] {
        self.state.flipper_angles
    }

    /// Commanded wheel speeds, rad/s, module order.
    pub fn wheel_speeds(&self) -> [f64; 4] {
        self.wheel_speeds
    }

    /// Smallest distance between the chassis box and any obstacle (every fixed collider but
    /// the ground), m; 0 when they touch or overlap, infinite without obstacles.
    pub fn chassis_clearance(&self) -> f64 {
        let chassis = &self.world.colliders[self.robot.chassis_collider];
        self.terrain
            .obstacles
            .iter()
            .filter_map(|&h| {
                let obstacle = &self.world.colliders[h];
                query::distance(
                    chassis.position(),
                    chassis.shape(),
                    obstacle.position(),
                    obstacle.shape(),
                )
                .ok()
            })
            .map(|d| f64::from(d.distance))
            .fold(f64::INFINITY, f64::min)
    }

    /// Whether an obstacle pushed on the chassis box in the last step (a contact of theirs
    /// carried a normal impulse).
    ///
    /// Not rapier's "active" contacts: those include the predictive ones it makes for every
    /// gap under its prediction distance (2 cm) and that push only if the gap would close
    /// within the step, so a chassis passing 1.9 cm above a step's edge would count as touching.
    pub fn chassis_touches_obstacle(&self) -> bool {
        let chassis = self.robot.chassis_collider;
        self.world
            .narrow_phase
            .contact_pairs_with(chassis)
            .filter(|pair| pair.total_impulse_magnitude() > 0.0)
            .any(|pair| {
                let other = if pair.collider1 == chassis {
                    pair.collider2
                } else {
                    pair.collider1
                };
                self.terrain.obstacles.contains(&other)
            })
    }

    /// Which wheels pressed on the ground or an obstacle in the last step (a contact of theirs
    /// carried a normal impulse, as in [`Sim::chassis_touches_obstacle`]), module order.
    pub fn wheels_on_ground(&self) -> [bool; 4] {
        self.robot.wheel_colliders.map(|wheel| {
            self.world
                .narrow_phase
                .contact_pairs_with(wheel)
                .any(|pair| pair.total_impulse_magnitude() > 0.0)
        })
    }

    /// The last joint encoder reading.
    pub fn joint_state(&self) -> &JointState {
        &self.encoders.reading
    }

    /// The last IMU reading.
    pub fn imu(&self) -> &Imu {
        &self.imu.reading
    }

    /// The last ground-truth reading.
    pub fn ground_truth(&self) -> &GroundTruth {
        &self.ground_truth
    }

    /// The last complete VLP-16 sweep (`None` without a lidar; empty before the first sweep).
    pub fn point_cloud(&self) -> Option<&PointCloud> {
        self.lidar.as_ref().map(|l| &*l.cloud)
    }

    /// Copies the last complete sweep into `out` (e.g. a loaned bus sample), without
    /// allocating; `out` is cleared first. Returns whether there is a lidar.
    pub fn copy_point_cloud_into(&self, out: &mut PointCloud) -> bool {
        let Some(cloud) = self.point_cloud() else {
            return false;
        };
        out.clear();
        out.header = cloud.header;
        // Both clouds have the same capacity.
        out.extend_from_slice(cloud.points()).is_ok()
    }

    /// The last 2D laser scan (`None` without a laser).
    pub fn laser_scan(&self) -> Option<&LaserScan> {
        self.laser.as_ref().map(|l| &*l.scan)
    }
}
