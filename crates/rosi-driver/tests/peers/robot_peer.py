"""A Cyclone DDS participant that plays ROSI for the rosi-driver interop test.

It publishes flipper positions, track speeds and IMU on the profile's topics with the ROS 2
type names (best effort, like sensor data; the IMU optionally stamped some time before its
publication, the track speeds optionally with stamps of 0), subscribes to the flipper and traction speed
commands (reliable), injects two bad messages on the flipper-position topic (one with three
joints, one truncated), then goes silent and watches the commands drop to zero.

Prints one JSON object on stdout: the commands seen while alive, and the arrival times of
commands after the last telemetry, relative to it. Run it only inside a network namespace.
"""

import argparse
import json
import math
import sys
import time
from dataclasses import dataclass

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import float64, int32, int64, sequence, uint32, array
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32
    nanosec: uint32


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time
    frame_id: str


@dataclass
class RosiJoint(IdlStruct, typename="rosi_interfaces::msg::dds_::RosiJoint_"):
    node_id: int64
    joint_var: float64


@dataclass
class RosiJointArray(IdlStruct, typename="rosi_interfaces::msg::dds_::RosiJointArray_"):
    header: Header
    joint_array: sequence[RosiJoint]


@dataclass
class TruncatedJointArray(IdlStruct, typename="rosi_interfaces::msg::dds_::RosiJointArray_"):
    """Same type name, header only: a payload too short for a RosiJointArray."""
    header: Header


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: float64
    y: float64
    z: float64
    w: float64


@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: float64
    y: float64
    z: float64


@dataclass
class Imu(IdlStruct, typename="sensor_msgs::msg::dds_::Imu_"):
    header: Header
    orientation: Quaternion
    orientation_covariance: array[float64, 9]
    angular_velocity: Vector3
    angular_velocity_covariance: array[float64, 9]
    linear_acceleration: Vector3
    linear_acceleration_covariance: array[float64, 9]


def dds_topic(ros_name):
    return "rt" + ros_name


def now_header():
    t = time.time()
    return Header(Time(int(t), int((t % 1) * 1e9)), "")


def earlier(h, seconds):
    """The header `h` stamped `seconds` earlier, to the nanosecond."""
    ns = h.stamp.sec * 1_000_000_000 + h.stamp.nanosec - round(seconds * 1e9)
    return Header(Time(ns // 1_000_000_000, ns % 1_000_000_000), h.frame_id)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--domain", type=int, required=True)
    p.add_argument("--arms", default="/rosi/telemetry/arms_joints_position")
    p.add_argument("--traction", default="/rosi/telemetry/traction_joints_velocity")
    p.add_argument("--imu", default="/rosi/sensors/imu")
    p.add_argument("--arms-cmd", default="/rosi/actuation/rotationalArms_speed")
    p.add_argument("--traction-cmd", default="/rosi/actuation/traction_speed")
    p.add_argument("--angles", required=True, help="raw flipper angles of nodes 1..4, rad, comma separated")
    p.add_argument("--rate", type=float, default=40.0)
    p.add_argument("--discovery-timeout", type=float, default=30.0)
    p.add_argument("--alive", type=float, default=1.5, help="s of steady state after the first non-zero command")
    p.add_argument("--silent", type=float, default=0.6, help="s to watch after going silent")
    p.add_argument("--imu-age", type=float, default=0.0,
                   help="s before its publication that each IMU message is stamped (its sample time)")
    p.add_argument("--zero-traction-stamps", action="store_true",
                   help="leave the track speeds' header stamps at 0, as a robot without stamps does")
    args = p.parse_args()
    angles = [float(a) for a in args.angles.split(",")]

    cdr1 = Policy.DataRepresentation(use_cdrv0_representation=True)
    sensor_qos = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(5), Policy.Durability.Volatile, cdr1)
    command_qos = Qos(Policy.Reliability.Reliable(duration(milliseconds=100)), Policy.History.KeepLast(50),
                      Policy.Durability.Volatile, cdr1)

    dp = DomainParticipant(args.domain)
    arms_w = DataWriter(dp, Topic(dp, dds_topic(args.arms), RosiJointArray), qos=sensor_qos)
    traction_w = DataWriter(dp, Topic(dp, dds_topic(args.traction), RosiJointArray), qos=sensor_qos)
    imu_w = DataWriter(dp, Topic(dp, dds_topic(args.imu), Imu), qos=sensor_qos)
    arms_r = DataReader(dp, Topic(dp, dds_topic(args.arms_cmd), RosiJointArray), qos=command_qos)
    traction_r = DataReader(dp, Topic(dp, dds_topic(args.traction_cmd), RosiJointArray), qos=command_qos)
    # A second participant: the same topic with a type of the same name but another layout.
    dp_bad = DomainParticipant(args.domain)
    truncated_w = DataWriter(dp_bad, Topic(dp_bad, dds_topic(args.arms), TruncatedJointArray), qos=sensor_qos)

    period = 1.0 / args.rate
    seen = {"arms": [], "traction": []}  # (t, [(node_id, joint_var)])

    def publish():
        h = now_header()
        arms_w.write(RosiJointArray(h, [RosiJoint(i + 1, a) for i, a in enumerate(angles)]))
        traction_h = Header(Time(0, 0), "") if args.zero_traction_stamps else h
        traction_w.write(RosiJointArray(traction_h, [RosiJoint(i + 1, 0.5) for i in range(4)]))
        imu_w.write(Imu(earlier(h, args.imu_age), Quaternion(0.0, 0.0, 0.0, 1.0), [0.0] * 9, Vector3(0.0, 0.0, 0.1), [0.0] * 9,
                        Vector3(0.0, 0.0, 9.81), [0.0] * 9))

    def collect():
        t = time.monotonic()
        for key, reader in (("arms", arms_r), ("traction", traction_r)):
            for s in reader.take(N=100):
                seen[key].append((t, [(j.node_id, j.joint_var) for j in s.joint_array]))

    def run_for(seconds, publishing, until=None):
        end = time.monotonic() + seconds
        next_pub = time.monotonic()
        last_pub = None
        while time.monotonic() < end:
            now = time.monotonic()
            if publishing and now >= next_pub:
                publish()
                last_pub = time.monotonic()
                next_pub += period
            collect()
            if until is not None and until():
                return True, last_pub
            time.sleep(0.0005)
        return False, last_pub

    def nonzero(key):
        return any(v != 0.0 for _, cmd in seen[key] for _, v in cmd)

    ok, _ = run_for(args.discovery_timeout, True, until=lambda: nonzero("arms") and nonzero("traction"))
    if not ok:
        print(json.dumps({"error": "no non-zero commands within the discovery timeout",
                          "arms": len(seen["arms"]), "traction": len(seen["traction"])}))
        return 1
    discovered = time.monotonic()
    # Steady state, with the two bad messages in the middle.
    run_for(args.alive / 2, True)
    h = now_header()
    arms_w.write(RosiJointArray(h, [RosiJoint(i + 1, a) for i, a in enumerate(angles[:3])]))
    truncated_w.write(TruncatedJointArray(h))
    _, last_pub = run_for(args.alive / 2, True)
    silent_from = last_pub
    run_for(args.silent, False)

    def summary(key):
        alive = [cmd for t, cmd in seen[key] if discovered <= t <= silent_from]
        after = [(round((t - silent_from) * 1e3, 3), any(v != 0.0 for _, v in cmd))
                 for t, cmd in seen[key] if t > silent_from]
        return {"alive": alive[-5:], "alive_count": len(alive), "after_silence": after}

    print(json.dumps({"period_ms": period * 1e3, "arms": summary("arms"), "traction": summary("traction")}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
