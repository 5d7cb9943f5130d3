//! The obstacle profile on scans synthesised analytically: ROSI's laser rays intersected with a
//! known terrain profile (floor with a step up, a step down or a rail), with seeded Gaussian
//! range noise.

use nalgebra::{Point2, Vector2};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use rosi_bus::{Header, LaserScan};
use rosi_kinematics::RobotGeometry;
use rosi_odom::profile::{
    LaserSpec, Obstacle, ObstacleKind, ProfileConfig, ProfileError, find_obstacle,
    obstacle_in_scan, profile_points,
};

/// Range noise of the synthetic laser, m (Hokuyo class: about 1 cm).
const RANGE_SIGMA: f64 = 0.01;

/// Height of the floor in base_link with the flippers up (wheels on the floor), m.
fn floor_z(g: &RobotGeometry) -> f64 {
    g.modules[0].wheel_center.z - g.wheel_radius
}

/// The laser's position in base_link's x-z plane, m.
fn laser_xz(g: &RobotGeometry) -> Point2<f64> {
    Point2::new(g.sensors.laser.translation.x, g.sensors.laser.translation.z)
}

/// Ranges of every beam against the terrain polyline (base_link x, z), with noise.
fn scan(terrain: &[Point2<f64>], seed: u64) -> Vec<f64> {
    let g = RobotGeometry::rosi();
    let spec = LaserSpec::rosi();
    let mount = g.sensors.laser;
    let origin = Point2::new(mount.translation.x, mount.translation.z);
    let noise = Normal::new(0.0, RANGE_SIGMA).expect("normal");
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..spec.beams())
        .map(|i| {
            let psi = spec.beam_angle(i);
            let d3 = mount.transform_vector(&nalgebra::Vector3::new(psi.cos(), psi.sin(), 0.0));
            let dir = Vector2::new(d3.x, d3.z);
            let hit = terrain
                .windows(2)
                .filter_map(|s| ray_segment(origin, dir, s[0], s[1]))
                .fold(f64::INFINITY, f64::min);
            let r = hit + noise.sample(&mut rng);
            if hit.is_finite() && r < spec.max_range {
                r
            } else {
                spec.max_range
            }
        })
        .collect()
}

/// Distance along the unit ray `o + t d` to segment `a b`, if it hits it.
fn ray_segment(o: Point2<f64>, d: Vector2<f64>, a: Point2<f64>, b: Point2<f64>) -> Option<f64> {
    let e = b - a;
    let den = d.x * (-e.y) - d.y * (-e.x);
    if den.abs() < 1e-12 {
        return None;
    }
    let w = a - o;
    let t = (w.x * (-e.y) - w.y * (-e.x)) / den;
    let s = (d.x * w.y - d.y * w.x) / den;
    (t > 1e-9 && (0.0..=1.0).contains(&s)).then_some(t)
}

/// The obstacle found in the scan of `terrain` with noise seed `seed` (the scan has no
/// non-finite range, and an obstacle must be found).
fn obstacle_in(terrain: &[Point2<f64>], seed: u64) -> Obstacle {
    let g = RobotGeometry::rosi();
    let ranges = scan(terrain, seed);
    let (points, non_finite) = profile_points(&ranges, &LaserSpec::rosi(), &g.sensors.laser);
    assert_eq!(non_finite, 0);
    find_obstacle(&points, laser_xz(&g), &ProfileConfig::default())
        .expect("profile")
        .expect("an obstacle")
}

fn check(terrain: Vec<Point2<f64>>, kind: ObstacleKind, distance: f64, height: f64) {
    for seed in 0..10 {
        let o = obstacle_in(&terrain, seed);
        println!(
            "{kind:?} seed {seed}: distance {:.4} (err {:+.4}) height {:.4} (err {:+.4}) {:?}",
            o.distance,
            o.distance - distance,
            o.height,
            o.height - height,
            o.kind
        );
        assert_eq!(o.kind, kind, "{o:?}");
        assert!((o.height - height).abs() < 0.01, "{o:?}");
        assert!((o.distance - distance).abs() < 0.02, "{o:?}");
    }
}

#[test]
fn step_up_height_and_distance() {
    let z = floor_z(&RobotGeometry::rosi());
    for d in [0.9, 1.3] {
        let terrain = vec![
            Point2::new(-1.0, z),
            Point2::new(d, z),
            Point2::new(d, z + 0.14),
            Point2::new(10.0, z + 0.14),
        ];
        check(terrain, ObstacleKind::StepUp, d, 0.14);
    }
}

#[test]
fn step_down_depth_and_distance() {
    let z = floor_z(&RobotGeometry::rosi());
    let d = 1.0;
    let terrain = vec![
        Point2::new(-1.0, z),
        Point2::new(d, z),
        Point2::new(d, z - 0.14),
        Point2::new(10.0, z - 0.14),
    ];
    check(terrain, ObstacleKind::StepDown, d, -0.14);
}

/// A deeper drop, whose lower floor is seen only some 0.35 m beyond its edge, over many noise
/// seeds: a floor return at the edge that the noise puts a centimetre low must not be taken
/// for the lower floor (it once gave a 0.20 m drop as 1.5 cm deep). Asserted: 95 % within
/// 1 cm, none beyond 2 cm.
#[test]
fn a_deep_drop_is_measured_on_its_lower_floor() {
    let z = floor_z(&RobotGeometry::rosi());
    for d in [1.0, 1.15] {
        let terrain = vec![
            Point2::new(-1.0, z),
            Point2::new(d, z),
            Point2::new(d, z - 0.20),
            Point2::new(10.0, z - 0.20),
        ];
        let mut within = 0;
        for seed in 0..300 {
            let o = obstacle_in(&terrain, seed);
            assert_eq!(o.kind, ObstacleKind::StepDown, "seed {seed}: {o:?}");
            let error = (o.height + 0.20).abs();
            assert!(error < 0.02, "seed {seed}: {o:?}");
            within += usize::from(error < 0.01);
        }
        // On 2026-12-18: 298 of 300 within 1 cm at both distances, worst 1.16 cm (before the
        // fix one scan at 1.15 m was 18.5 cm off).
        assert!(within >= 285, "{within} of 300 within 1 cm");
    }
}

/// The thesis' rail: 0.18 m high, base 0.15 m wide (0.03 m thick), web 0.02 m, head
/// 0.075 m wide (0.045 m thick), centred at `c`.
fn rail(z: f64, c: f64) -> Vec<Point2<f64>> {
    let (base, web, head) = (0.075, 0.01, 0.0375);
    let (tb, th, hgt) = (0.03, 0.045, 0.18);
    vec![
        Point2::new(-1.0, z),
        Point2::new(c - base, z),
        Point2::new(c - base, z + tb),
        Point2::new(c - web, z + tb),
        Point2::new(c - web, z + hgt - th),
        Point2::new(c - head, z + hgt - th),
        Point2::new(c - head, z + hgt),
        Point2::new(c + head, z + hgt),
        Point2::new(c + head, z + hgt - th),
        Point2::new(c + web, z + hgt - th),
        Point2::new(c + web, z + tb),
        Point2::new(c + base, z + tb),
        Point2::new(c + base, z),
        Point2::new(10.0, z),
    ]
}

#[test]
fn rail_height_and_distance() {
    let z = floor_z(&RobotGeometry::rosi());
    for c in [1.0, 1.4] {
        check(rail(z, c), ObstacleKind::Bump, c - 0.0375, 0.18);
    }
}

#[test]
fn flat_floor_has_no_obstacle_and_bad_ranges_are_counted() {
    let g = RobotGeometry::rosi();
    let z = floor_z(&g);
    let mut ranges = scan(&[Point2::new(-1.0, z), Point2::new(10.0, z)], 3);
    ranges[10] = f64::NAN;
    ranges[11] = f64::INFINITY;
    let (points, non_finite) = profile_points(&ranges, &LaserSpec::rosi(), &g.sensors.laser);
    assert_eq!(non_finite, 2);
    assert_eq!(
        find_obstacle(&points, laser_xz(&g), &ProfileConfig::default()),
        Ok(None)
    );
    assert!(find_obstacle(&points[..3], laser_xz(&g), &ProfileConfig::default()).is_err());
}

#[test]
fn a_bus_scan_is_read_with_its_own_beam_geometry() {
    let g = RobotGeometry::rosi();
    let z = floor_z(&g);
    let terrain = vec![
        Point2::new(-1.0, z),
        Point2::new(1.2, z),
        Point2::new(1.2, z + 0.14),
        Point2::new(10.0, z + 0.14),
    ];
    let spec = LaserSpec::rosi();
    let ranges: Vec<f32> = scan(&terrain, 5).iter().map(|&r| r as f32).collect();
    let mut message = LaserScan::new(
        Header::default(),
        spec.beam_angle(0),
        spec.resolution,
        spec.min_range as f32,
        spec.max_range as f32,
        &ranges,
    )
    .expect("within the capacity");
    let config = ProfileConfig::default();
    // The message's single-precision ranges and limits ("no return" is the limit itself).
    let wide: Vec<f64> = ranges.iter().map(|&r| f64::from(r)).collect();
    let single = LaserSpec {
        min_range: f64::from(message.range_min),
        max_range: f64::from(message.range_max),
        ..spec
    };
    let (points, _) = profile_points(&wide, &single, &g.sensors.laser);
    let expected = find_obstacle(&points, laser_xz(&g), &config).expect("profile");
    let found = obstacle_in_scan(&message, &g.sensors.laser, &config).expect("profile");
    assert_eq!(found, expected);
    let o = found.expect("the step");
    assert_eq!(o.kind, ObstacleKind::StepUp);
    assert!(
        (o.distance - 1.2).abs() < 0.02 && (o.height - 0.14).abs() < 0.01,
        "{o:?}"
    );
    // Beam angles that do not advance, or are not numbers, are refused, not read.
    for (first, increment) in [(spec.beam_angle(0), 0.0), (f64::NAN, spec.resolution)] {
        message.angle_min = first;
        message.angle_increment = increment;
        assert!(matches!(
            obstacle_in_scan(&message, &g.sensors.laser, &config),
            Err(ProfileError::BadBeams { .. })
        ));
    }
}

/// The errors `error(obstacle)` of the obstacle of `terrain`, of kind `kind`, over the noise
/// seeds `seeds`.
fn errors(
    terrain: &[Point2<f64>],
    kind: ObstacleKind,
    seeds: std::ops::Range<u64>,
    error: impl Fn(&Obstacle) -> f64,
) -> Vec<f64> {
    seeds
        .map(|seed| {
            let o = obstacle_in(terrain, seed);
            assert_eq!(o.kind, kind, "seed {seed}: {o:?}");
            error(&o)
        })
        .collect()
}

/// The largest of `errors` in size, m, and how many are smaller than `tolerance` in size.
fn worst_and_within(errors: &[f64], tolerance: f64) -> (f64, usize) {
    let worst = errors.iter().fold(0.0f64, |w, e| w.max(e.abs()));
    (worst, errors.iter().filter(|e| e.abs() < tolerance).count())
}

/// The near face of a step 2 m ahead and of the rail's head 1.46 m ahead (the rail centred
/// 1.5 m ahead), where a beam meets the face every 1-1.3 cm and the noise along the floor is
/// 1 cm a return: the face is settled on the median of its returns, not on the nearest, which
/// the noise puts up to 3 cm short. Asserted: every one of 300 seeds within the 2 cm. On 2026-12-23: worst
/// 1.29 cm (step) and 1.75 cm (rail); settled from the nearest return (before that day) 296
/// and 297 within, worst 2.55 and 2.69 cm.
#[test]
fn a_face_is_not_settled_on_its_nearest_return() {
    let z = floor_z(&RobotGeometry::rosi());
    let step = vec![
        Point2::new(-1.0, z),
        Point2::new(2.0, z),
        Point2::new(2.0, z + 0.14),
        Point2::new(10.0, z + 0.14),
    ];
    for (terrain, kind, distance) in [
        (step, ObstacleKind::StepUp, 2.0),
        (rail(z, 1.5), ObstacleKind::Bump, 1.5 - 0.0375),
    ] {
        let distance_errors = errors(&terrain, kind, 0..300, |o| o.distance - distance);
        let (worst, within) = worst_and_within(&distance_errors, 0.02);
        println!("{kind:?} {distance} m: worst {worst:.4} m, {within} of 300 within 2 cm");
        assert_eq!(within, 300, "{kind:?}: worst {worst} m off");
    }
}

/// The thesis' rail 2.0-2.5 m ahead, where beams meet its face every 1.3-1.6 cm and mostly
/// none its head's top: its height is that of the last return on the face, which the next
/// beam passed over, not of the face's returns below it. Asserted: every one of 100 seeds at
/// each of six distances within the 1 cm. On 2026-12-23: worst 0.44 cm, mean error
/// -0.01 cm; from the face's second-highest returns (before that day) 572 of 600 within,
/// worst 1.54 cm, mean error -0.33 cm.
#[test]
fn a_rail_head_no_beam_reaches_is_measured_from_its_face() {
    let z = floor_z(&RobotGeometry::rosi());
    let centres = [2.0, 2.1, 2.2, 2.3, 2.4, 2.5];
    let height_errors: Vec<f64> = centres
        .iter()
        .flat_map(|&c| errors(&rail(z, c), ObstacleKind::Bump, 0..100, |o| o.height - 0.18))
        .collect();
    let (worst, within) = worst_and_within(&height_errors, 0.01);
    let n = height_errors.len();
    println!(
        "rail 2.0-2.5 m ahead: height worst {worst:.4} m, mean error {:+.4} m, {within} of {n} \
         within 1 cm",
        height_errors.iter().sum::<f64>() / n as f64
    );
    assert_eq!(within, n, "worst {worst} m off");
}
