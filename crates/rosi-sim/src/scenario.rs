//! Terrain and scenarios: the fixed world the robot drives in.
//!
//! World frame: z up, the ground the robot starts on with its top face at z = 0 (in `drop`,
//! the platform; the floor beyond its edge is at z = -height); the default start puts
//! base_link at the origin facing +x, so obstacles stand at `x = obstacle_distance` across the
//! route (along y).

use crate::error::{SimError, check_min};
use nalgebra::Vector3;
use rapier3d::prelude::*;
use std::fmt;
use std::str::FromStr;

/// Default ground friction coefficient (rubber track on concrete or steel).
pub const DEFAULT_FRICTION: f64 = 0.9;
/// Largest accepted friction coefficient.
pub const MAX_FRICTION: f64 = 2.0;
/// Length of the step block along x, m (a plateau the whole robot fits on).
pub const STEP_LENGTH: f64 = 2.5;
/// Length along x of the `drop` scenario's platform, m (it ends at the edge).
pub const PLATFORM_LENGTH: f64 = 10.0;
/// Width across the route of the `drop` scenario's platform, m.
pub const PLATFORM_WIDTH: f64 = 10.0;
/// Width of the step block and the rail across the route (along y) in `step` and `rail`, m.
pub const OBSTACLE_WIDTH: f64 = 4.0;
/// Width of the rail foot (base flange), m (AS68-like profile, DESIGN.md).
pub const RAIL_BASE_WIDTH: f64 = 0.15;
/// Thickness of the rail web, m.
pub const RAIL_WEB_WIDTH: f64 = 0.02;
/// Width of the rail head, m.
pub const RAIL_HEAD_WIDTH: f64 = 0.075;
/// Foot thickness as a fraction of the rail height.
pub const RAIL_BASE_FRACTION: f64 = 0.1;
/// Head depth as a fraction of the rail height.
pub const RAIL_HEAD_FRACTION: f64 = 0.25;
/// Inspection hall: length along x, m.
pub const HALL_LENGTH: f64 = 30.0;
/// Inspection hall: width along y, m.
pub const HALL_WIDTH: f64 = 12.0;
/// Inspection hall: x of the inner face of the wall behind the default start, m.
pub const HALL_X_MIN: f64 = -2.0;
/// Inspection hall: wall height, m.
pub const HALL_WALL_HEIGHT: f64 = 3.0;
/// Inspection hall: wall thickness, m.
pub const HALL_WALL_THICKNESS: f64 = 0.2;

/// The named scenarios.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ScenarioKind {
    /// Flat ground, nothing else.
    Flat,
    /// A rectangular step block (0.14 m high by default) across the route.
    Step,
    /// An AS68-like rail profile (0.18 m high by default) across the route.
    Rail,
    /// A drop: the robot starts on a platform whose edge (0.14 m high by default) is across
    /// the route, and drives down onto the floor beyond it.
    Drop,
    /// An industrial hall (about 30 x 12 m) with walls, pillars, cabinets, a conveyor
    /// structure, a rail across the route and an inspection point.
    Inspection,
}

impl ScenarioKind {
    /// Every scenario, in the order they are listed to the user.
    pub const ALL: [ScenarioKind; 5] = [
        ScenarioKind::Flat,
        ScenarioKind::Step,
        ScenarioKind::Rail,
        ScenarioKind::Drop,
        ScenarioKind::Inspection,
    ];

    /// The scenario's name.
    pub fn name(self) -> &'static str {
        match self {
            ScenarioKind::Flat => "flat",
            ScenarioKind::Step => "step",
            ScenarioKind::Rail => "rail",
            ScenarioKind::Drop => "drop",
            ScenarioKind::Inspection => "inspection",
        }
    }

    /// Default obstacle height, m (0 for `flat`).
    pub fn default_height(self) -> f64 {
        match self {
            ScenarioKind::Flat => 0.0,
            ScenarioKind::Step | ScenarioKind::Drop => 0.14,
            ScenarioKind::Rail | ScenarioKind::Inspection => 0.18,
        }
    }

    /// Default x of the obstacle (near face of the step, centre line of the rail, the
    /// platform's edge), m.
    pub fn default_distance(self) -> f64 {
        match self {
            ScenarioKind::Flat => 0.0,
            ScenarioKind::Step | ScenarioKind::Rail | ScenarioKind::Drop => 1.2,
            ScenarioKind::Inspection => 8.0,
        }
    }
}

impl fmt::Display for ScenarioKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for ScenarioKind {
    type Err = SimError;

    fn from_str(s: &str) -> Result<Self, SimError> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| SimError::UnknownScenario {
                name: s.to_string(),
                valid: Self::ALL.map(ScenarioKind::name).join(", "),
            })
    }
}

/// A scenario and its parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scenario {
    /// Which world.
    pub kind: ScenarioKind,
    /// Obstacle height (the drop's depth), m (ignored by `flat`).
    pub obstacle_height: f64,
    /// x of the obstacle in the world frame, m: the near face of the step, the centre line of
    /// the rail, the platform's edge (ignored by `flat`).
    pub obstacle_distance: f64,
    /// Friction coefficient of the ground and obstacles against the tracks, in (0, 2].
    pub friction: f64,
}

impl Scenario {
    /// `kind` with its default parameters.
    pub fn new(kind: ScenarioKind) -> Self {
        Self {
            kind,
            obstacle_height: kind.default_height(),
            obstacle_distance: kind.default_distance(),
            friction: DEFAULT_FRICTION,
        }
    }

    /// The scenario called `name` (`flat`, `step`, `rail`, `drop`, `inspection`) with its
    /// defaults.
    pub fn named(name: &str) -> Result<Self, SimError> {
        Ok(Self::new(name.parse()?))
    }

    /// Sets the obstacle height, m.
    pub fn with_height(mut self, height: f64) -> Self {
        self.obstacle_height = height;
        self
    }

    /// Sets the obstacle position (x, m).
    pub fn with_distance(mut self, distance: f64) -> Self {
        self.obstacle_distance = distance;
        self
    }

    /// Sets the ground friction coefficient.
    pub fn with_friction(mut self, friction: f64) -> Self {
        self.friction = friction;
        self
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), SimError> {
        if !(self.friction.is_finite() && self.friction > 0.0 && self.friction <= MAX_FRICTION) {
            return Err(SimError::invalid(
                "ground friction",
                self.friction,
                format!("must lie in (0, {MAX_FRICTION}]"),
            ));
        }
        if self.kind != ScenarioKind::Flat {
            let h = check_min("obstacle height (m)", self.obstacle_height, 0.0, true)?;
            if h > 1.0 {
                return Err(SimError::invalid(
                    "obstacle height (m)",
                    h,
                    "must be at most 1 m",
                ));
            }
            if !self.obstacle_distance.is_finite() || self.obstacle_distance.abs() > 20.0 {
                return Err(SimError::invalid(
                    "obstacle distance (m)",
                    self.obstacle_distance,
                    "must be finite and within 20 m of the origin",
                ));
            }
        }
        Ok(())
    }

    /// Builds the fixed world into `world`.
    pub(crate) fn build(&self, world: &mut PhysicsWorld) -> Terrain {
        let mut builder = TerrainBuilder {
            world,
            body: None,
            friction: self.friction as f32,
            obstacles: Vec::new(),
        };
        let body = builder.world.insert_body(RigidBodyBuilder::fixed());
        builder.body = Some(body);
        let h = self.obstacle_height;
        let x0 = self.obstacle_distance;
        let mut inspection_point = None;
        match self.kind {
            ScenarioKind::Flat => builder.ground(Vector3::zeros(), 60.0, 60.0),
            ScenarioKind::Step => {
                builder.ground(Vector3::zeros(), 60.0, 60.0);
                builder.block(
                    Vector3::new(x0 + STEP_LENGTH / 2.0, 0.0, h / 2.0),
                    Vector3::new(STEP_LENGTH, OBSTACLE_WIDTH, h),
                );
            }
            ScenarioKind::Rail => {
                builder.ground(Vector3::zeros(), 60.0, 60.0);
                builder.rail(x0, 0.0, OBSTACLE_WIDTH, h);
            }
            ScenarioKind::Drop => {
                builder.floor(Vector3::new(0.0, 0.0, -h), 60.0, 60.0);
                builder.block(
                    Vector3::new(x0 - PLATFORM_LENGTH / 2.0, 0.0, -h / 2.0),
                    Vector3::new(PLATFORM_LENGTH, PLATFORM_WIDTH, h),
                );
            }
            ScenarioKind::Inspection => {
                inspection_point = Some(builder.hall(x0, h));
            }
        }
        Terrain {
            obstacles: builder.obstacles,
            inspection_point,
        }
    }
}

/// What the simulator keeps of the built terrain.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Terrain {
    /// Every fixed collider but the ground: what the chassis must not touch.
    pub obstacles: Vec<ColliderHandle>,
    /// The inspection point of the `inspection` scenario (world frame, m, on the floor).
    pub inspection_point: Option<Vector3<f64>>,
}

/// Adds boxes to the fixed body of the terrain.
struct TerrainBuilder<'a> {
    world: &'a mut PhysicsWorld,
    body: Option<RigidBodyHandle>,
    friction: f32,
    obstacles: Vec<ColliderHandle>,
}

impl TerrainBuilder<'_> {
    fn cuboid(&mut self, center: Vector3<f64>, size: Vector3<f64>) -> ColliderHandle {
        let collider = ColliderBuilder::cuboid(
            (size.x / 2.0) as f32,
            (size.y / 2.0) as f32,
            (size.z / 2.0) as f32,
        )
        .translation(crate::convert::vec_to_rapier(&center))
        .friction(self.friction)
        .friction_combine_rule(CoefficientCombineRule::Min);
        match self.body {
            Some(body) => self.world.insert_collider(collider, Some(body)),
            None => self.world.insert_collider(collider, None),
        }
    }

    /// The ground slab, its top face at z = 0, centred at `center` (x, y).
    fn ground(&mut self, center: Vector3<f64>, length: f64, width: f64) {
        self.floor(Vector3::new(center.x, center.y, 0.0), length, width);
    }

    /// A ground slab 1 m thick, the centre of its top face at `top`.
    fn floor(&mut self, top: Vector3<f64>, length: f64, width: f64) {
        self.cuboid(
            Vector3::new(top.x, top.y, top.z - 0.5),
            Vector3::new(length, width, 1.0),
        );
    }

    /// An obstacle box standing at `center` (its centre) with `size`.
    fn block(&mut self, center: Vector3<f64>, size: Vector3<f64>) {
        let handle = self.cuboid(center, size);
        self.obstacles.push(handle);
    }

    /// An AS68-like rail of height `h` along y, centred at (`x`, `y`), `length` long.
    fn rail(&mut self, x: f64, y: f64, length: f64, h: f64) {
        let foot = RAIL_BASE_FRACTION * h;
        let head = RAIL_HEAD_FRACTION * h;
        let web = h - foot - head;
        self.block(
            Vector3::new(x, y, foot / 2.0),
            Vector3::new(RAIL_BASE_WIDTH, length, foot),
        );
        self.block(
            Vector3::new(x, y, foot + web / 2.0),
            Vector3::new(RAIL_WEB_WIDTH, length, web),
        );
        self.block(
            Vector3::new(x, y, h - head / 2.0),
            Vector3::new(RAIL_HEAD_WIDTH, length, head),
        );
    }

    /// The inspection hall; returns the inspection point.
    fn hall(&mut self, rail_x: f64, rail_h: f64) -> Vector3<f64> {
        let (x_min, x_max) = (HALL_X_MIN, HALL_X_MIN + HALL_LENGTH);
        let (y_min, y_max) = (-HALL_WIDTH / 2.0, HALL_WIDTH / 2.0);
        let xc = (x_min + x_max) / 2.0;
        let (t, wall_h) = (HALL_WALL_THICKNESS, HALL_WALL_HEIGHT);
        self.ground(
            Vector3::new(xc, 0.0, 0.0),
            HALL_LENGTH + 2.0 * t,
            HALL_WIDTH + 2.0 * t,
        );
        // Walls: inner faces on the hall's boundary.
        for x in [x_min - t / 2.0, x_max + t / 2.0] {
            self.block(
                Vector3::new(x, 0.0, wall_h / 2.0),
                Vector3::new(t, HALL_WIDTH + 2.0 * t, wall_h),
            );
        }
        for y in [y_min - t / 2.0, y_max + t / 2.0] {
            self.block(
                Vector3::new(xc, y, wall_h / 2.0),
                Vector3::new(HALL_LENGTH, t, wall_h),
            );
        }
        // Pillars in two rows beside the route.
        for i in 0..4 {
            let x = 4.0 + 6.0 * f64::from(i);
            for y in [-3.5, 3.5] {
                self.block(
                    Vector3::new(x, y, wall_h / 2.0),
                    Vector3::new(0.4, 0.4, wall_h),
                );
            }
        }
        // Electrical cabinets against the side walls.
        for x in [3.0, 8.0, 13.0] {
            self.block(
                Vector3::new(x, y_max - 0.3, 1.0),
                Vector3::new(1.2, 0.6, 2.0),
            );
        }
        for x in [18.0, 23.0] {
            self.block(
                Vector3::new(x, y_min + 0.3, 1.0),
                Vector3::new(1.2, 0.6, 2.0),
            );
        }
        // A belt conveyor along the hall: the belt deck on legs, with its drive station.
        let (cy, deck_z) = (-5.0, 0.9);
        self.block(
            Vector3::new(14.0, cy, deck_z),
            Vector3::new(22.0, 0.8, 0.12),
        );
        for i in 0..8 {
            let x = 3.5 + 3.0 * f64::from(i);
            for dy in [-0.35, 0.35] {
                self.block(
                    Vector3::new(x, cy + dy, (deck_z - 0.06) / 2.0),
                    Vector3::new(0.08, 0.08, deck_z - 0.06),
                );
            }
        }
        self.block(Vector3::new(25.6, cy, 0.6), Vector3::new(1.0, 1.0, 1.2));
        // The rail across the whole route.
        self.rail(rail_x, 0.0, HALL_WIDTH, rail_h);
        // The inspection point: in front of a gauge panel beside the route.
        let panel = Vector3::new(20.0, 1.6, 0.75);
        self.block(panel, Vector3::new(0.8, 0.3, 1.5));
        Vector3::new(panel.x, 0.0, 0.0)
    }
}
