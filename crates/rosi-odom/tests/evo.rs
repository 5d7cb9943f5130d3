//! The TUM files of `rosi_odom::tum` read by the real `evo` (PyPI, installed by
//! `crates/rosi-odom/ci/install-peers.sh`), and evo's APE and RPE set against ours.

#[path = "../../../tests/support/peers.rs"]
mod peers;

use std::path::{Path, PathBuf};
use std::process::Command;

use peers::{peer_python, require};
use rosi_kinematics::Pose;
use rosi_odom::metrics::{ape, rpe};
use rosi_odom::trajectory::Trajectory;
use rosi_odom::tum::write_tum;

/// Writes `trajectory` as TUM at `path`.
fn write(path: &Path, trajectory: &Trajectory) {
    let file = std::fs::File::create(path).expect("create");
    write_tum(std::io::BufWriter::new(file), trajectory).expect("write");
}

/// What evo reads of `truth` and `estimate` and its APE and RPE over `delta` m (JSON).
fn evo(python: &Path, truth: &Trajectory, estimate: &Trajectory, delta: f64) -> serde_json::Value {
    let dir = tempfile::tempdir().expect("temp dir");
    let (ref_path, est_path) = (
        dir.path().join("truth.tum"),
        dir.path().join("estimate.tum"),
    );
    write(&ref_path, truth);
    write(&est_path, estimate);
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("ci/peer_evo.py");
    let out = Command::new(python)
        .arg(script)
        .arg(&ref_path)
        .arg(&est_path)
        .arg(delta.to_string())
        .output()
        .expect("python runs");
    assert!(
        out.status.success(),
        "peer_evo.py: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("JSON")
}

/// The python with evo, or `None` after saying why there is none (a failure under
/// `ROSI_REQUIRE_PEERS=1`).
fn evo_python() -> Option<PathBuf> {
    require(peer_python(
        "evo.core.metrics, evo.tools.file_interface",
        "crates/rosi-odom/ci/install-peers.sh",
    ))
}

fn number(value: &serde_json::Value) -> f64 {
    value.as_f64().expect("a number")
}

/// A 3D path at 10 Hz that turns, climbs and rolls: the truth; and an estimate of it in
/// another frame (a rigid offset, which the alignment takes out), drifting in scale and
/// heading, which it does not.
fn trajectories() -> (Trajectory, Trajectory) {
    let offset = Pose::from_xyz_rpy([3.0, -2.0, 0.5], [0.05, -0.1, 1.2]);
    let (mut truth, mut estimate) = (Trajectory::new(), Trajectory::new());
    for k in 0..600 {
        let t = 100.0 + 0.1 * k as f64;
        let s = 0.1 * t - 10.0;
        let pose = |scale: f64, yaw_drift: f64| {
            Pose::from_xyz_rpy(
                [
                    scale * 2.0 * s.sin(),
                    scale * 1.5 * (0.7 * s).cos(),
                    0.05 * s,
                ],
                [
                    0.1 * (2.0 * s).sin(),
                    0.05 * s.cos(),
                    0.5 * s + yaw_drift * s,
                ],
            )
        };
        truth.push(t, pose(1.0, 0.0));
        estimate.push(t, offset.compose(&pose(1.02, 0.01)));
    }
    (truth, estimate)
}

/// evo reads every pose and stamp we write, and its APE (rigid alignment, no scale) is ours
/// to within what the files' 6 decimals (1 um, 1e-9 in the quaternion) leave.
#[test]
fn evo_reads_our_tum_files_and_agrees_on_ape() {
    let Some(python) = evo_python() else {
        return;
    };
    let (truth, estimate) = trajectories();
    let json = evo(&python, &truth, &estimate, 1.0);
    assert_eq!(json["ref_poses"], 600, "{json}");
    assert_eq!(json["est_poses"], 600, "{json}");
    assert_eq!(json["associated"], 600, "{json}");
    assert!(
        (number(&json["ref_first_stamp"]) - 100.0).abs() < 1e-6,
        "{json}"
    );
    assert!(
        (number(&json["ref_last_stamp"]) - 159.9).abs() < 1e-6,
        "{json}"
    );
    // The pose as evo reads it: the position, and the quaternion in evo's (w, x, y, z).
    let last = truth.poses().last().expect("poses").pose;
    let q = nalgebra::UnitQuaternion::from_rotation_matrix(&last.rotation);
    let read = |key: &str| -> Vec<f64> {
        json[key]
            .as_array()
            .expect("an array")
            .iter()
            .map(number)
            .collect()
    };
    for (evo, ours) in read("ref_last_position")
        .iter()
        .zip(last.translation.iter())
    {
        assert!(
            (evo - ours).abs() < 1e-6,
            "position: evo {evo}, ours {ours}"
        );
    }
    let wxyz = read("ref_last_quat_wxyz");
    // q and -q are one rotation.
    let sign = if (wxyz[0] - q.w).abs() < 1e-3 {
        1.0
    } else {
        -1.0
    };
    for (evo, ours) in wxyz.iter().zip([q.w, q.i, q.j, q.k]) {
        assert!(
            (evo - sign * ours).abs() < 1e-8,
            "quaternion: evo {evo}, ours {ours}"
        );
    }
    let ours = ape(&estimate, &truth);
    assert!(ours.rmse > 0.01, "the estimate is off: {ours:?}");
    let theirs = &json["ape"];
    for (name, value) in [("rmse", ours.rmse), ("mean", ours.mean), ("max", ours.max)] {
        let evo = number(&theirs[name]);
        assert!(
            (evo - value).abs() < 1e-5,
            "APE {name}: evo {evo}, ours {value}"
        );
    }
}

/// RPE over 1 m of the truth's path (evo's `--pairs_from_reference`; by default evo measures
/// the path on the estimate): evo takes consecutive pairs, we take every start. On a straight
/// run in steps of 1/64 m (exact in binary, so both sums reach 1 m at the same pose) with a
/// constant scale error every pair is alike, and the means agree.
#[test]
fn evo_and_we_agree_on_rpe_where_every_pair_is_alike() {
    let Some(python) = evo_python() else {
        return;
    };
    let (mut truth, mut estimate) = (Trajectory::new(), Trajectory::new());
    for k in 0..400 {
        let x = k as f64 / 64.0;
        truth.push(k as f64 * 0.1, Pose::from_xyz_rpy([x, 0.0, 0.0], [0.0; 3]));
        estimate.push(
            k as f64 * 0.1,
            Pose::from_xyz_rpy([0.97 * x, 0.0, 0.0], [0.0; 3]),
        );
    }
    let json = evo(&python, &truth, &estimate, 1.0);
    let ours = rpe(&estimate, &truth, 1.0);
    let evo_mean = number(&json["rpe"]["mean"]);
    assert_eq!(json["rpe"]["pairs"], 6, "{json}");
    // 3 % of a metre; the files round each position to 1 um.
    assert!((ours.translation.mean - 0.03).abs() < 1e-9, "{ours:?}");
    assert!(
        (evo_mean - ours.translation.mean).abs() < 2e-6,
        "RPE mean: evo {evo_mean}, ours {}",
        ours.translation.mean
    );
}
