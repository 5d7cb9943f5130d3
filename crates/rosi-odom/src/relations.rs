//! The relations metric of Kuemmerle et al. (2009) as stated in `radish/README.md`: for each
//! ground-truth relation `(t1, t2, delta_gt)`, `delta_est = inverse(pose(t1)) * pose(t2)`; the
//! errors are `|trans(delta_est) - trans(delta_gt)|` (m) and the absolute rotation angle of
//! `rot(delta_gt)^T rot(delta_est)` (rad).

use std::collections::HashMap;
use std::io::BufRead;
use std::path::Path;

use rosi_kinematics::{Pose, rotation_angle};

use crate::error::OdomError;
use crate::metrics::ErrorStats;
use crate::trajectory::Trajectory;

/// One ground-truth relation: the pose at `t2` expressed in the pose at `t1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Relation {
    /// First time, s.
    pub t1: f64,
    /// Second time, s.
    pub t2: f64,
    /// Relative pose, m and rotation.
    pub delta: Pose,
}

impl Relation {
    /// Whether the relation spans at most `max_dt` (s).
    pub fn within(&self, max_dt: f64) -> bool {
        (self.t2 - self.t1).abs() <= max_dt
    }

    /// The relative pose `trajectory` measures over the relation, `inverse(pose(t1)) *
    /// pose(t2)` with the poses interpolated; `None` where a time falls outside it.
    pub fn measured_by(&self, trajectory: &Trajectory) -> Option<Pose> {
        Some(
            trajectory
                .at(self.t1)?
                .inverse()
                .compose(&trajectory.at(self.t2)?),
        )
    }
}

/// Parses a relations file: lines `t1 t2 x y z roll pitch yaw`; blank and `#` lines skipped.
pub fn parse_relations(reader: impl BufRead) -> Result<Vec<Relation>, OdomError> {
    let mut out = Vec::new();
    for (index, line) in reader.lines().enumerate() {
        let line = line.map_err(|e| OdomError::io("<relations>", e))?;
        let text = line.trim();
        if text.is_empty() || text.starts_with('#') {
            continue;
        }
        let v: Vec<f64> = text
            .split_ascii_whitespace()
            .map(|f| f.parse::<f64>().ok().filter(|x| x.is_finite()))
            .collect::<Option<_>>()
            .filter(|v: &Vec<f64>| v.len() == 8)
            .ok_or_else(|| OdomError::Parse {
                path: "<relations>".into(),
                line: index + 1,
                reason: format!("expected 8 numbers `t1 t2 x y z roll pitch yaw`, got '{text}'"),
            })?;
        out.push(Relation {
            t1: v[0],
            t2: v[1],
            delta: Pose::from_xyz_rpy([v[2], v[3], v[4]], [v[5], v[6], v[7]]),
        });
    }
    Ok(out)
}

/// Reads a relations file.
pub fn read_relations(path: &Path) -> Result<Vec<Relation>, OdomError> {
    let file = std::fs::File::open(path).map_err(|e| OdomError::io(path, e))?;
    parse_relations(std::io::BufReader::new(file)).map_err(|e| e.in_file(path))
}

/// The relations metric over a trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RelationsReport {
    /// Translational error, m.
    pub translation: ErrorStats,
    /// Rotational error, rad.
    pub rotation: ErrorStats,
    /// Relations whose times fall outside the trajectory (not counted).
    pub skipped: usize,
}

impl RelationsReport {
    /// The report of `(translation, rotation)` errors (m, rad).
    fn from_errors(errors: &[(f64, f64)], skipped: usize) -> Self {
        let (trans, rot): (Vec<f64>, Vec<f64>) = errors.iter().copied().unzip();
        Self {
            translation: ErrorStats::from_errors(&trans),
            rotation: ErrorStats::from_errors(&rot),
            skipped,
        }
    }
}

/// `trans M +- S m   rot M +- S deg` (mean +- standard deviation), or, where no relation was
/// scored, `none scored` (with the count outside the trajectory, if any), not a mean of zero
/// that would read as exact.
impl std::fmt::Display for RelationsReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (t, r) = (&self.translation, &self.rotation);
        match (t.count, self.skipped) {
            (0, 0) => return write!(f, "none scored"),
            (0, skipped) => return write!(f, "none scored ({skipped} outside the trajectory)"),
            _ => {}
        }
        write!(
            f,
            "trans {:.4} +- {:.4} m   rot {:.3} +- {:.3} deg",
            t.mean,
            t.std,
            r.mean.to_degrees(),
            r.std.to_degrees()
        )
    }
}

/// The error of relative pose `estimate` against `truth`: translation (m) and rotation angle
/// (rad).
fn relation_error(estimate: &Pose, truth: &Pose) -> (f64, f64) {
    (
        (estimate.translation - truth.translation).norm(),
        rotation_angle(&(truth.rotation.inverse() * estimate.rotation)),
    )
}

/// Evaluates `trajectory` on the relations with `t2 - t1 <= max_dt` (s; `f64::INFINITY` for
/// all). Poses at the relation times are interpolated.
pub fn evaluate_relations(
    trajectory: &Trajectory,
    relations: &[Relation],
    max_dt: f64,
) -> RelationsReport {
    let mut errors = Vec::new();
    let mut skipped = 0;
    for r in relations.iter().filter(|r| r.within(max_dt)) {
        let Some(estimate) = r.measured_by(trajectory) else {
            skipped += 1;
            continue;
        };
        errors.push(relation_error(&estimate, &r.delta));
    }
    RelationsReport::from_errors(&errors, skipped)
}

/// The ground truth's own consistency: for every triangle of relations `a -> b`, `b -> c` and
/// `a -> c` (times matched exactly), the error of `a -> c` against `a -> b` composed with
/// `b -> c`, scored as [`evaluate_relations`] scores an estimate. With independent errors of
/// equal spread in the three relations, a triangle's translational error is about sqrt(3)
/// times one relation's, and that much noise is in any estimate's score on this ground truth.
pub fn triangle_inconsistency(relations: &[Relation]) -> RelationsReport {
    let by_times: HashMap<(u64, u64), &Relation> = relations
        .iter()
        .map(|r| ((r.t1.to_bits(), r.t2.to_bits()), r))
        .collect();
    let mut from: HashMap<u64, Vec<&Relation>> = HashMap::new();
    for r in relations {
        from.entry(r.t1.to_bits()).or_default().push(r);
    }
    let mut errors = Vec::new();
    for ab in relations {
        for bc in from.get(&ab.t2.to_bits()).into_iter().flatten() {
            if let Some(ac) = by_times.get(&(ab.t1.to_bits(), bc.t2.to_bits())) {
                errors.push(relation_error(&ab.delta.compose(&bc.delta), &ac.delta));
            }
        }
    }
    RelationsReport::from_errors(&errors, 0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_scores_relations() {
        let text = "0 1 1.0 0 0 0 0 0.1\n1 3 1.0 0 0 0 0 0\n";
        let rel = parse_relations(text.as_bytes()).expect("parse");
        assert_eq!(rel.len(), 2);
        let mut t = Trajectory::new();
        t.push(0.0, Pose::identity());
        t.push(1.0, Pose::from_xyz_rpy([1.0, 0.0, 0.0], [0.0, 0.0, 0.1]));
        t.push(
            3.0,
            Pose::from_xyz_rpy(
                [1.0 + 1.1 * 0.1f64.cos(), 1.1 * 0.1f64.sin(), 0.0],
                [0.0, 0.0, 0.1],
            ),
        );
        let all = evaluate_relations(&t, &rel, f64::INFINITY);
        assert_eq!(all.translation.count, 2);
        assert!((all.translation.mean - 0.05).abs() < 1e-9, "{all:?}");
        assert!(all.rotation.max < 1e-9);
        assert_eq!(
            all.to_string(),
            "trans 0.0500 +- 0.0500 m   rot 0.000 +- 0.000 deg"
        );
        let short = evaluate_relations(&t, &rel, 1.5);
        assert_eq!(short.translation.count, 1);
        assert!(short.translation.max < 1e-9);
        // Relations beyond the trajectory are not scored, and the report says so.
        let beyond = parse_relations("5 6 1.0 0 0 0 0 0\n".as_bytes()).expect("parse");
        let none = evaluate_relations(&t, &beyond, f64::INFINITY);
        assert_eq!((none.translation.count, none.skipped), (0, 1));
        assert_eq!(none.to_string(), "none scored (1 outside the trajectory)");
        let err = parse_relations("0 1 2\n".as_bytes());
        assert!(matches!(err, Err(OdomError::Parse { line: 1, .. })));
        // Read from a file, the error names it.
        let path = std::env::temp_dir().join(format!("rosi-relations-{}", std::process::id()));
        std::fs::write(&path, "0 1 2 0 0 0 0 0\n1 2 x 0 0 0 0 0\n").expect("write");
        let err = read_relations(&path)
            .expect_err("line 2 is malformed")
            .to_string();
        std::fs::remove_file(&path).ok();
        assert!(
            err.starts_with(&format!("{}: line 2: expected 8 numbers", path.display())),
            "{err}"
        );
    }

    #[test]
    fn measures_the_inconsistency_of_triangles() {
        let text = "0 1 1.0 0 0 0 0 0.5\n1 2 1.0 0 0 0 0 0\n0 2 1.8776 0.4794 0 0 0 0.5\n2 3 1 0 0 0 0 0\n";
        let rel = parse_relations(text.as_bytes()).expect("parse");
        let report = triangle_inconsistency(&rel);
        assert_eq!(report.translation.count, 1);
        // a -> c should be (1 + cos 0.5, sin 0.5) = (1.87758, 0.47943).
        assert!(report.translation.max < 1e-4, "{report:?}");
        assert!(report.rotation.max < 1e-12);
        let lone = parse_relations("0 1 1.0 0 0 0 0 0\n".as_bytes()).expect("parse");
        assert_eq!(triangle_inconsistency(&lone).to_string(), "none scored");
        let text = "0 1 1.0 0 0 0 0 0\n1 2 1.0 0 0 0 0 0.1\n0 2 2.03 0.04 0 0 0 0\n";
        let report = triangle_inconsistency(&parse_relations(text.as_bytes()).expect("parse"));
        assert!((report.translation.mean - 0.05).abs() < 1e-12, "{report:?}");
        assert!((report.rotation.mean - 0.1).abs() < 1e-12, "{report:?}");
    }
}
