//! The obstacle profile (rosi-odom) on scans of the simulated 2D laser (rosi-sim): rapier ray
//! casts against the step and rail scenarios' colliders, with the laser's 1 cm range noise,
//! read from the bus message the way a node would (beam geometry and range limits from the
//! message, the mounting pose from the sensor configuration).
//!
//! Truth: the step's near face stands at `obstacle_distance`; the rail's head (its upper
//! quarter, `RAIL_HEAD_WIDTH` wide, centred on `obstacle_distance`) half a head nearer. The
//! distance is measured from below base_link, whose x the simulation reports. Targets of the
//! issue: height within 1 cm, distance within 2 cm.

// Tests fail by panicking.
#![allow(clippy::panic)]

use rosi_kinematics::Pose2;
use rosi_odom::profile::{Obstacle, ObstacleKind, ProfileConfig, obstacle_in_scan};
use rosi_sim::{
    LaserConfig, RAIL_HEAD_WIDTH, Scenario, ScenarioKind, SensorConfig, Sim, SimConfig,
};

/// Obstacles of each kind: the thesis' step (0.14 m) and rail (0.18 m), lower and higher.
const CASES: [(ScenarioKind, f64); 6] = [
    (ScenarioKind::Step, 0.10),
    (ScenarioKind::Step, 0.14),
    (ScenarioKind::Step, 0.20),
    (ScenarioKind::Rail, 0.12),
    (ScenarioKind::Rail, 0.18),
    (ScenarioKind::Rail, 0.22),
];

/// Distances ahead of the obstacles at rest, m: the choice's window (0.7-2.0 m) and beyond.
const AT_REST: [f64; 5] = [0.7, 1.0, 1.5, 2.0, 2.5];

/// Drops (the `drop` scenario's platform edge), the default 0.14 m, shallower and deeper.
const DROPS: [(ScenarioKind, f64); 3] = [
    (ScenarioKind::Drop, 0.10),
    (ScenarioKind::Drop, 0.14),
    (ScenarioKind::Drop, 0.20),
];

/// What one scan gave.
struct Seen {
    /// The estimate (`None`: no obstacle found).
    found: Option<Obstacle>,
    /// True distance from below base_link to the near edge, m.
    distance: f64,
    /// Body pitch when the scan was taken, rad.
    pitch: f64,
}

/// The obstacle profile of the simulator's latest laser scan, read from the message.
fn profile(sim: &Sim, laser: &LaserConfig) -> Option<Obstacle> {
    let scan = sim.laser_scan().expect("a laser");
    obstacle_in_scan(scan, &laser.mount, &ProfileConfig::default())
        .expect("the floor ahead is in view")
}

/// x of the obstacle's near edge in the world (truth), m.
fn edge(scenario: &Scenario) -> f64 {
    match scenario.kind {
        ScenarioKind::Rail => scenario.obstacle_distance - 0.5 * RAIL_HEAD_WIDTH,
        _ => scenario.obstacle_distance,
    }
}

/// The simulation with its 2D laser (no VLP-16), the robot `gap` m before the obstacle's near
/// edge with its flippers at the simulation's default (tips raised 20 degrees), settled onto
/// the ground (0.5 s).
fn settled(scenario: Scenario, gap: f64, seed: u64) -> (Sim, LaserConfig) {
    let sensors = SensorConfig::default().with_lidar(None);
    let laser = sensors.laser.expect("the default sensors have a 2D laser");
    let config = SimConfig::new(scenario)
        .with_seed(seed)
        .with_start(Pose2::new(edge(&scenario) - gap, 0.0, 0.0))
        .with_sensors(sensors);
    let mut sim = Sim::new(config).expect("a valid configuration");
    for _ in 0..(0.5 / sim.dt()) as usize {
        sim.step();
    }
    (sim, laser)
}

/// What the latest scan of `sim` gives.
fn seen_now(sim: &Sim, laser: &LaserConfig) -> Seen {
    Seen {
        found: profile(sim, laser),
        distance: edge(sim.scenario()) - sim.pose().translation.x,
        pitch: sim.pose().rotation.euler_angles().1,
    }
}

/// The robot at rest `gap` m before the obstacle: the estimate from a scan taken at rest (the
/// second after settling).
fn seen(scenario: Scenario, gap: f64, seed: u64) -> Seen {
    let (mut sim, laser) = settled(scenario, gap, seed);
    let mut scans = 0;
    while scans < 2 {
        scans += usize::from(sim.step().laser_scan);
    }
    seen_now(&sim, &laser)
}

/// The kind each scenario's obstacle should be given.
fn kind_of(kind: ScenarioKind) -> ObstacleKind {
    match kind {
        ScenarioKind::Rail => ObstacleKind::Bump,
        ScenarioKind::Drop => ObstacleKind::StepDown,
        _ => ObstacleKind::StepUp,
    }
}

/// The height of the obstacle's top above the floor the robot stands on (negative for a
/// drop, as the profile gives it), m, for an obstacle `height` m high or deep.
fn top(kind: ScenarioKind, height: f64) -> f64 {
    if kind == ScenarioKind::Drop {
        -height
    } else {
        height
    }
}

/// The `q` quantile (0..1) of the values, by rank.
fn quantile(values: &[f64], q: f64) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// The absolute errors of the estimates of a test, m.
#[derive(Default)]
struct Errors {
    heights: Vec<f64>,
    distances: Vec<f64>,
    /// The true distance of each scan's obstacle, m.
    ahead: Vec<f64>,
}

/// The tolerances of a test: in height, m, and in distance for an obstacle this far ahead, m.
struct Tolerance {
    height: f64,
    distance: fn(f64) -> f64,
}

/// The targets for steps and rails: height within 1 cm, distance within 2 cm.
const TARGETS: Tolerance = Tolerance {
    height: 0.01,
    distance: |_| 0.02,
};

impl Errors {
    /// Adds the estimate `o` of an obstacle whose top is `height` m above the floor seen as
    /// `s`; returns its signed errors in height and distance, m.
    fn add(&mut self, height: f64, s: &Seen, o: &Obstacle) -> (f64, f64) {
        let (dh, dd) = (o.height - height, o.distance - s.distance);
        self.heights.push(dh.abs());
        self.distances.push(dd.abs());
        self.ahead.push(s.distance);
        (dh, dd)
    }

    /// Prints the statistics and asserts them: 95 % of the scans within both tolerances, and
    /// no gross error (none beyond twice either; a wrong surface, such as a rail's far side or
    /// its floor, is off by the 7.5 cm of its head or more).
    fn assert_within(&self, tolerance: &Tolerance) {
        let (heights, distances) = (&self.heights, &self.distances);
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let scans = || heights.iter().zip(distances).zip(&self.ahead);
        let within = scans()
            .filter(|&((&h, &d), &a)| h < tolerance.height && d < (tolerance.distance)(a))
            .count();
        let (h95, d95) = (quantile(heights, 0.95), quantile(distances, 0.95));
        let (h_worst, d_worst) = (quantile(heights, 1.0), quantile(distances, 1.0));
        println!(
            "{} scans: height mean {:.4} m, p95 {h95:.4} m, worst {h_worst:.4} m; distance mean \
             {:.4} m, p95 {d95:.4} m, worst {d_worst:.4} m; {within} within tolerance",
            heights.len(),
            mean(heights),
            mean(distances)
        );
        assert!(
            within as f64 >= 0.95 * heights.len() as f64,
            "{within} of {} within",
            heights.len()
        );
        for ((&h, &d), &a) in scans() {
            assert!(
                h < 2.0 * tolerance.height && d < 2.0 * (tolerance.distance)(a),
                "{h} m, {d} m off at {a} m"
            );
        }
    }
}

/// Every obstacle of `cases` at each of `gaps` (m) for noise seeds 1-3, at rest: `check`
/// gets the scenario kind, the obstacle height (m), the gap, what was seen and the estimate
/// (an obstacle must be found).
fn at_rest(
    cases: &[(ScenarioKind, f64)],
    gaps: &[f64],
    mut check: impl FnMut(ScenarioKind, f64, f64, &Seen, &Obstacle),
) {
    for &(kind, height) in cases {
        for &gap in gaps {
            for seed in 1..=3 {
                let s = seen(Scenario::new(kind).with_height(height), gap, seed);
                let o = s
                    .found
                    .unwrap_or_else(|| panic!("{kind} {height} m at {gap} m: no obstacle"));
                check(kind, height, gap, &s, &o);
            }
        }
    }
}

/// Steps and rails of three heights each, 0.7-2.5 m ahead of the robot standing level on the
/// floor, three noise seeds: 90 scans. Beyond about 2.5 m the far side of a rail lies in its
/// shadow (the laser is 0.43 m above the floor) and the rail reads as a rise of unknown
/// extent (see the last test); nearer than about 0.65 m the raised front flippers touch the
/// obstacle and tilt the robot (see the next test).
///
/// Asserted: every kind right, and [`Errors::assert_within`] the issue's [`TARGETS`]. On
/// 2026-12-23: heights mean 0.17 cm, 95th percentile 0.43 cm, worst 1.06 cm (a 0.20 m step at
/// 0.7 m), distances mean 0.38 cm, worst 2.11 cm (a 0.12 m rail at 2 m, whose head is a 3 cm
/// face hit by two or three beams there); 88 of the 90 within both targets.
#[test]
fn the_simulated_laser_measures_steps_and_rails() {
    let mut errors = Errors::default();
    at_rest(&CASES, &AT_REST, |kind, height, gap, s, o| {
        let (dh, dd) = errors.add(top(kind, height), s, o);
        println!(
            "{kind} {height:.2} m, {:.3} m ahead: {:?} height {:.4} ({dh:+.4}) m, distance \
             {:.4} ({dd:+.4}) m",
            s.distance, o.kind, o.height, o.distance
        );
        assert_eq!(o.kind, kind_of(kind), "{kind} {height} m at {gap} m: {o:?}");
        assert!(
            s.pitch.abs() < 0.5f64.to_radians(),
            "not level: {}",
            s.pitch
        );
    });
    errors.assert_within(&TARGETS);
}

/// Half a metre before the obstacle the raised front flippers rest on it and the robot leans
/// back (2-5 cm lower floor at the laser), and the floor in view before it is a strip of
/// 10-20 cm: the obstacle is still found, of the right kind, and its height within 2 cm. The
/// floor used to be the best supported horizontal line; there the obstacle's top is longer
/// than that strip, and taken for the floor it hid every step at 0.5-0.7 m ("no obstacle").
#[test]
fn an_obstacle_close_ahead_is_not_taken_for_the_floor() {
    at_rest(&CASES, &[0.5, 0.6], |kind, height, gap, _, o| {
        assert_eq!(o.kind, kind_of(kind), "{kind} {height} m at {gap} m: {o:?}");
        assert!(
            (o.height - height).abs() < 0.02,
            "{kind} {height} m at {gap} m: {o:?}"
        );
    });
}

/// Driving toward the obstacle at the rail preset's 0.13 m/s, flippers held, from 2.5 m to
/// 0.7 m before it: every scan on the way (10 Hz, about 135 per obstacle) with the
/// body moving. Asserted as at rest; on 2026-12-23, 805 scans: heights mean 0.15 cm, 95th
/// percentile 0.39 cm, worst 0.83 cm; distances mean 0.38 cm, 95th percentile 1.05 cm, worst
/// 2.41 cm; 801 within both targets. The 4 others are rails 1.3-2.2 m ahead, where a rail's
/// head gets one to three returns, with their distances 2.0-2.4 cm off. (With the top of a
/// head no beam reached taken from the face's second-highest returns, before the same day:
/// 795 within, heights worst 1.62 cm, six rails 2.1-2.4 m ahead 1.05-1.62 cm low.)
#[test]
fn the_profile_holds_on_the_approach() {
    on_the_approach(&CASES).assert_within(&TARGETS);
}

/// The errors of every scan on the way to each obstacle of `cases`, driving at 0.13 m/s from
/// 2.5 m to 0.7 m before it; each scan must find the obstacle, of its kind.
fn on_the_approach(cases: &[(ScenarioKind, f64)]) -> Errors {
    let mut errors = Errors::default();
    for &(kind, height) in cases {
        let (mut sim, laser) = settled(Scenario::new(kind).with_height(height), 2.6, 7);
        sim.set_body_velocity(0.13, 0.0).expect("a valid speed");
        loop {
            if !sim.step().laser_scan {
                continue;
            }
            let s = seen_now(&sim, &laser);
            if s.distance < 0.7 {
                break;
            }
            if s.distance > 2.5 {
                continue;
            }
            let o = s
                .found
                .unwrap_or_else(|| panic!("{kind} {height} m at {:.3} m: none", s.distance));
            assert_eq!(
                o.kind,
                kind_of(kind),
                "{kind} {height} m at {:.3} m: {o:?}",
                s.distance
            );
            let (dh, dd) = errors.add(top(kind, height), &s, &o);
            if dh.abs() >= 0.01 || dd.abs() >= 0.02 {
                println!(
                    "{kind} {height:.2} m, {:.3} m ahead, pitch {:.2} deg: height {dh:+.4} m, \
                     distance {dd:+.4} m",
                    s.distance,
                    s.pitch.to_degrees()
                );
            }
        }
    }
    errors
}

/// The tolerances of a drop. Its depth as a step's height. Its edge is seen only as the last
/// floor return before the drop's shadow, and lies anywhere up to the next beam's return had
/// the floor gone on: half the beams' spacing on the floor (0.36 deg from 0.43 m up: 1.7 cm
/// at 1 m, 6 cm at 2 m, 9 cm at 2.5 m) plus the range noise along the floor (1 cm).
const DROP_TOLERANCE: Tolerance = Tolerance {
    height: 0.01,
    distance: |ahead| {
        let laser_height: f64 = 0.43;
        0.5 * (ahead * ahead + laser_height * laser_height) / laser_height * 0.36f64.to_radians()
            + 0.01
    },
};

/// Drops of 0.10, 0.14 and 0.20 m, 0.7-2.5 m ahead at rest (three noise seeds) and on the
/// approach: every scan a step down, within [`DROP_TOLERANCE`]. On 2026-12-18, at rest 45
/// scans: depths worst 0.98 cm, distances worst 4.24 cm (2.5 m ahead), 43 within; on the
/// approach 402 scans: depths mean 0.24 cm, worst 1.55 cm, distances mean 1.06 cm, worst
/// 4.78 cm, 385 (96 %) within. (Before a fix in the profile, the floor's far end at a 0.10 m
/// drop 0.97 m ahead read as a bump of no extent there.)
#[test]
fn the_profile_measures_drops() {
    let mut errors = Errors::default();
    at_rest(&DROPS, &AT_REST, |kind, height, gap, s, o| {
        assert_eq!(o.kind, kind_of(kind), "{kind} {height} m at {gap} m: {o:?}");
        errors.add(top(kind, height), s, o);
    });
    errors.assert_within(&DROP_TOLERANCE);
    on_the_approach(&DROPS).assert_within(&DROP_TOLERANCE);
}

/// 3-3.5 m ahead a rail's far side lies in its shadow (the laser is 0.43 m above the floor):
/// it is a rise of unknown extent or, where the floor beyond is seen, a bump, never a step;
/// a step is a step.
#[test]
fn a_rail_whose_far_side_is_hidden_is_not_called_a_step() {
    at_rest(&CASES, &[3.0, 3.5], |kind, height, gap, _, o| {
        let expected: &[ObstacleKind] = match kind {
            ScenarioKind::Rail => &[ObstacleKind::Bump, ObstacleKind::Rise],
            _ => &[ObstacleKind::StepUp],
        };
        assert!(
            expected.contains(&o.kind),
            "{kind} {height} m at {gap} m: {o:?}"
        );
    });
}
