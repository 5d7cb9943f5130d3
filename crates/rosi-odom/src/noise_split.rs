//! How much of the disagreement between an odometry and its ground truth is the ground truth's
//! own: the "three-cornered hat" of clock comparison (Gray and Allan, 1974), applied to
//! relations.
//!
//! Three independent measurements `g`, `a`, `b` of the same relative poses disagree pairwise
//! with variances `V(g - a) = s_g^2 + s_a^2`, `V(g - b) = s_g^2 + s_b^2` and
//! `V(a - b) = s_a^2 + s_b^2`, so each spread follows from the three differences alone, e.g.
//! `s_g^2 = (V(g - a) + V(g - b) - V(a - b)) / 2`. On a log whose relations were made by a
//! mapper from the same laser scans as `a`, the errors of `g` and `a` are positively correlated,
//! which makes the ground truth's spread come out smaller than it is, not larger. Scan
//! matching with the wheel odometry as its prior is not independent of the wheel odometry: use
//! scan matching alone for one of `a`, `b`.

use std::fmt;

use rosi_kinematics::{Pose2, wrap_angle};

use crate::relations::Relation;
use crate::trajectory::Trajectory;

/// The spreads (standard deviations) of one measurement's relation errors, per component of the
/// relative pose in the frame of its first pose. `None` where the three differences do not
/// resolve a spread: its variance came out negative, which correlated errors or too few
/// relations can do.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spread {
    /// Along the robot's heading at `t1` (x), m.
    pub along: Option<f64>,
    /// Across it (y, left), m.
    pub across: Option<f64>,
    /// Heading, rad.
    pub heading: Option<f64>,
}

/// The three spreads of [`three_cornered_hat`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseSplit {
    /// The relations' time limit: `t2 - t1 <= max_dt`, s.
    pub max_dt: f64,
    /// Relations used: those within the time limit that both trajectories cover.
    pub count: usize,
    /// The ground truth's relations.
    pub truth: Spread,
    /// The first trajectory's.
    pub first: Spread,
    /// The second trajectory's.
    pub second: Spread,
}

impl NoiseSplit {
    /// Writes a header line and one line per measurement, labelled by `names` (ground truth,
    /// first, second): its spreads along and across the heading (m) and of the heading (deg),
    /// `-` where unresolved.
    pub fn write(&self, f: &mut impl fmt::Write, names: [&str; 3]) -> fmt::Result {
        writeln!(
            f,
            "noise split    <= {} s n={} (three-cornered hat; each one's own spread along / across \
             the heading at t1 and of the heading; - unresolved)",
            self.max_dt, self.count
        )?;
        let m = |v: Option<f64>| v.map_or("-".to_owned(), |v| format!("{v:.4} m"));
        let deg =
            |v: Option<f64>| v.map_or("-".to_owned(), |v| format!("{:.3} deg", v.to_degrees()));
        for (name, s) in names.iter().zip([&self.truth, &self.first, &self.second]) {
            let (along, across, heading) = (m(s.along), m(s.across), deg(s.heading));
            writeln!(f, "  {name:<14} {along} / {across} / {heading}")?;
        }
        Ok(())
    }
}

/// Splits the disagreement of `first`, `second` and the ground truth over the relations with
/// `t2 - t1 <= max_dt` (s) into the spread of each; poses at the relation times are
/// interpolated. `None` with fewer than 3 relations covered by both trajectories.
pub fn three_cornered_hat(
    first: &Trajectory,
    second: &Trajectory,
    relations: &[Relation],
    max_dt: f64,
) -> Option<NoiseSplit> {
    let triples: Vec<[Pose2; 3]> = relations
        .iter()
        .filter(|r| r.within(max_dt))
        .filter_map(|r| {
            let measured = |t: &Trajectory| Some(r.measured_by(t)?.planar());
            Some([r.delta.planar(), measured(first)?, measured(second)?])
        })
        .collect();
    if triples.len() < 3 {
        return None;
    }
    // Variance of the difference of measurements i and j in one component.
    let variance = |i: usize, j: usize, component: fn(&Pose2, &Pose2) -> f64| -> f64 {
        let d: Vec<f64> = triples.iter().map(|t| component(&t[i], &t[j])).collect();
        let n = d.len() as f64;
        let mean = d.iter().sum::<f64>() / n;
        d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n
    };
    let components: [fn(&Pose2, &Pose2) -> f64; 3] = [
        |p, q| p.x - q.x,
        |p, q| p.y - q.y,
        |p, q| wrap_angle(p.yaw - q.yaw),
    ];
    // spreads[k][c]: measurement k (truth, first, second), component c.
    let mut spreads = [[None; 3]; 3];
    for (c, component) in components.into_iter().enumerate() {
        let v01 = variance(0, 1, component);
        let v02 = variance(0, 2, component);
        let v12 = variance(1, 2, component);
        let own = [v01 + v02 - v12, v01 + v12 - v02, v02 + v12 - v01];
        for (k, v) in own.into_iter().enumerate() {
            spreads[k][c] = (v >= 0.0).then(|| (v / 2.0).sqrt());
        }
    }
    let spread = |s: [Option<f64>; 3]| Spread {
        along: s[0],
        across: s[1],
        heading: s[2],
    };
    Some(NoiseSplit {
        max_dt,
        count: triples.len(),
        truth: spread(spreads[0]),
        first: spread(spreads[1]),
        second: spread(spreads[2]),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::se2;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};
    use rosi_kinematics::Pose;

    /// A trajectory through `steps` (increments in the frame of the pose before), from the origin,
    /// one pose per second.
    fn chained(steps: &[Pose2]) -> Trajectory {
        let mut t = Trajectory::new();
        let mut pose = Pose2::default();
        t.push(0.0, se2::to_pose(&pose));
        for (i, s) in steps.iter().enumerate() {
            pose = se2::compose(&pose, s);
            t.push(i as f64 + 1.0, se2::to_pose(&pose));
        }
        t
    }

    #[test]
    fn recovers_the_spread_of_each_of_three_noisy_measurements() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let n = 4000;
        let truth: Vec<Pose2> = (0..n)
            .map(|i| Pose2::new(0.3, 0.0, 0.2 * (i as f64 * 0.05).sin()))
            .collect();
        // Spreads (along m, across m, heading rad) of the ground truth and two estimates.
        let sigmas = [
            [0.04, 0.015, 0.004],
            [0.02, 0.01, 0.005],
            [0.03, 0.01, 0.015],
        ];
        let mut noisy = |s: &[f64; 3]| -> Vec<Pose2> {
            let [x, y, yaw] = s.map(|s| Normal::new(0.0, s).expect("finite sigma"));
            truth
                .iter()
                .map(|p| {
                    Pose2::new(
                        p.x + x.sample(&mut rng),
                        p.y + y.sample(&mut rng),
                        p.yaw + yaw.sample(&mut rng),
                    )
                })
                .collect()
        };
        let relations: Vec<Relation> = noisy(&sigmas[0])
            .iter()
            .enumerate()
            .map(|(i, d)| Relation {
                t1: i as f64,
                t2: i as f64 + 1.0,
                delta: se2::to_pose(d),
            })
            .collect();
        let first = chained(&noisy(&sigmas[1]));
        let second = chained(&noisy(&sigmas[2]));
        let split = three_cornered_hat(&first, &second, &relations, 5.0).expect("split");
        assert_eq!(split.count, n);
        // A variance from n samples is within about sqrt(2 / n) = 2.2 % of its own (one sigma);
        // each spread combines three, so 10 % of a spread is a bound that holds with margin.
        for (spread, s) in [split.truth, split.first, split.second].iter().zip(sigmas) {
            for (got, want) in [spread.along, spread.across, spread.heading].iter().zip(s) {
                let got = got.expect("resolved");
                assert!((got - want).abs() < 0.1 * want, "{split:?}");
            }
        }
        // Relations longer than the limit, or outside a trajectory, are not used.
        assert!(three_cornered_hat(&first, &second, &relations, 0.5).is_none());
        let late = [Relation {
            t1: n as f64 + 1.0,
            t2: n as f64 + 2.0,
            delta: Pose::identity(),
        }];
        assert!(three_cornered_hat(&first, &second, &late, 5.0).is_none());
    }

    #[test]
    fn a_spread_the_differences_cannot_resolve_is_none() {
        // The two estimates agree with each other exactly and both disagree with the truth by
        // alternating signs: V(a - b) = 0, so the truth takes all the spread and the estimates'
        // own spreads are zero; a V(a - b) larger than the other two together makes the truth's
        // negative.
        let steps: Vec<Pose2> = (0..10).map(|_| Pose2::new(1.0, 0.0, 0.0)).collect();
        let relations: Vec<Relation> = (0..10)
            .map(|i| Relation {
                t1: i as f64,
                t2: i as f64 + 1.0,
                delta: se2::to_pose(&Pose2::new(1.0 + 0.1 * (-1f64).powi(i), 0.0, 0.0)),
            })
            .collect();
        let a = chained(&steps);
        let split = three_cornered_hat(&a, &a, &relations, 5.0).expect("split");
        assert!(
            (split.truth.along.expect("resolved") - 0.1).abs() < 1e-9,
            "{split:?}"
        );
        assert!(split.first.along.expect("resolved") < 1e-9, "{split:?}");
        // b disagrees with a by +-0.3 m and with the truth by +-0.2 m (in phase with it):
        // V(g - a) = 0.01, V(g - b) = 0.04, V(a - b) = 0.09, so s_g^2 = -0.02 / 2 and
        // s_b^2 = 0.12 / 2.
        let b = chained(
            &(0..10)
                .map(|i| Pose2::new(1.0 + 0.3 * (-1f64).powi(i), 0.0, 0.0))
                .collect::<Vec<_>>(),
        );
        let split = three_cornered_hat(&a, &b, &relations, 5.0).expect("split");
        assert_eq!(split.truth.along, None, "{split:?}");
        assert!(
            (split.second.along.expect("resolved") - 0.06f64.sqrt()).abs() < 1e-9,
            "{split:?}"
        );
    }
}
