"""The evo peer of crates/rosi-odom/tests/evo.rs: reads two TUM trajectories with evo and
prints, as JSON, what evo makes of them: the poses and stamps it read, and its APE (positions
rigidly aligned, no scale: `evo_ape tum REF EST -a`) and RPE (translation, `evo_rpe tum REF
EST --delta D --delta_unit m --pairs_from_reference`: evo's consecutive pairs, each D m of
the reference's path) statistics.

Usage: peer_evo.py REF.tum EST.tum DELTA_M
"""

import copy
import json
import sys

from evo.core import geometry, metrics, sync
from evo.tools import file_interface


def main() -> None:
    ref_path, est_path, delta = sys.argv[1], sys.argv[2], float(sys.argv[3])
    ref = file_interface.read_tum_trajectory_file(ref_path)
    est = file_interface.read_tum_trajectory_file(est_path)
    read = {
        "ref_poses": ref.num_poses,
        "est_poses": est.num_poses,
        "ref_first_stamp": float(ref.timestamps[0]),
        "ref_last_stamp": float(ref.timestamps[-1]),
        # The last pose as evo holds it: position and unit quaternion (w, x, y, z).
        "ref_last_position": ref.positions_xyz[-1].tolist(),
        "ref_last_quat_wxyz": ref.orientations_quat_wxyz[-1].tolist(),
    }
    ref, est = sync.associate_trajectories(ref, est)
    stats = metrics.StatisticsType
    aligned = copy.deepcopy(est)
    try:
        aligned.align(ref, correct_scale=False)
        ape = metrics.APE(metrics.PoseRelation.translation_part)
        ape.process_data((ref, aligned))
        ape_stats = {
            "rmse": ape.get_statistic(stats.rmse),
            "mean": ape.get_statistic(stats.mean),
            "max": ape.get_statistic(stats.max),
        }
    except geometry.GeometryException as e:
        # A straight path leaves the rotation about it free: evo does not align it.
        ape_stats = {"refused": str(e)}
    rpe = metrics.RPE(
        metrics.PoseRelation.translation_part,
        delta=delta,
        delta_unit=metrics.Unit.meters,
        all_pairs=False,
        pairs_from_reference=True,
    )
    rpe.process_data((ref, est))
    print(
        json.dumps(
            {
                **read,
                "associated": ref.num_poses,
                "ape": ape_stats,
                "rpe": {
                    "pairs": len(rpe.error),
                    "mean": rpe.get_statistic(stats.mean),
                },
            }
        )
    )


if __name__ == "__main__":
    main()
