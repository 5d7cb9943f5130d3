"""The python peers of the rosi-bag interop tests.

`peer_bag.py read BAG.mcap`: reads every message of the bag with Foxglove's `mcap` reader
(decoding with `mcap-ros2-support` from the bag's ros2msg schemas) and with `rosbags`
(`AnyReader`, with an empty type store, so every type comes from the bag's schemas too) and
prints one JSON object: per reader the profile, the messages per topic, and the bits of a few
decoded fields of the first message of some topics (f64 as their IEEE 754 bits, so NaN and -0
compare exactly).

`peer_bag.py write DIR`: writes a rosbag2 (MCAP storage) with `rosbags` as ROS 2 tools would:
sensor_msgs Imu, JointState and PointCloud2 on the ROSI profile's topics, 2 s at 20 Hz, wall
clock stamps; prints the message counts as JSON.

`peer_bag.py to-db3 BAG.mcap DIR`: writes every message of the bag, with its topic, type (from
the bag's schemas), QoS and receive time, into a rosbag2 of SQLite storage (`.db3`, storage
version 8, as `ros2 bag record` writes it) with `rosbags`; prints the message counts as JSON.
"""

import json
import struct
import sys
from pathlib import Path


def bits(x):
    return struct.unpack('<Q', struct.pack('<d', float(x)))[0]


def probe(topic, msg):
    """Bits of a few fields of `msg` (the same the Rust test reads)."""
    if topic == '/joint_states':
        return {'name': list(msg.name), 'position': [bits(v) for v in msg.position]}
    if topic == '/rosi/controller_status':
        return {'state': int(msg.state), 'command': [bits(v) for v in msg.command],
                'reference': bits(msg.reference)}
    if topic == '/rosi/sensors/imu':
        q = msg.orientation
        return {'orientation': [bits(q.x), bits(q.y), bits(q.z), bits(q.w)]}
    if topic == '/velodyne_points':
        return {'width': int(msg.width), 'fields': [f.name for f in msg.fields]}
    return None


def read_mcap(path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    counts, first = {}, {}
    with open(path, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        summary = reader.get_summary()
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            assert schema.encoding == 'ros2msg' and channel.message_encoding == 'cdr'
            assert 'offered_qos_profiles' in channel.metadata, channel.topic
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic not in first:
                first[channel.topic] = probe(channel.topic, decoded)
    return {
        'profile': header.profile,
        'statistics_messages': summary.statistics.message_count,
        'counts': counts,
        'first': {k: v for k, v in first.items() if v is not None},
    }


def read_rosbags(path):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    counts, first = {}, {}
    with AnyReader([Path(path)], default_typestore=get_typestore(Stores.EMPTY)) as reader:
        for connection, _timestamp, raw in reader.messages():
            msg = reader.deserialize(raw, connection.msgtype)
            counts[connection.topic] = counts.get(connection.topic, 0) + 1
            if connection.topic not in first:
                first[connection.topic] = probe(connection.topic, msg)
    return {'counts': counts, 'first': {k: v for k, v in first.items() if v is not None}}


def write(directory):
    import numpy as np
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_JAZZY)
    T = ts.types
    Time, Header = T['builtin_interfaces/msg/Time'], T['std_msgs/msg/Header']
    Quaternion, Vector3 = T['geometry_msgs/msg/Quaternion'], T['geometry_msgs/msg/Vector3']
    Imu, JointState = T['sensor_msgs/msg/Imu'], T['sensor_msgs/msg/JointState']
    PointCloud2, PointField = T['sensor_msgs/msg/PointCloud2'], T['sensor_msgs/msg/PointField']
    names = [f'wheel_joint_{i}' for i in range(1, 5)] + [f'flipper_joint_{i}' for i in range(1, 5)]
    start, period, n = 1_700_000_000 * 10**9, 50_000_000, 40
    counts = {}
    with Writer(Path(directory), version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conns = {
            '/rosi/sensors/imu': writer.add_connection('/rosi/sensors/imu', Imu.__msgtype__, typestore=ts),
            '/joint_states': writer.add_connection('/joint_states', JointState.__msgtype__, typestore=ts),
            '/velodyne_points': writer.add_connection('/velodyne_points', PointCloud2.__msgtype__, typestore=ts),
        }
        for k in range(n):
            t = start + k * period
            header = lambda frame: Header(stamp=Time(sec=t // 10**9, nanosec=t % 10**9), frame_id=frame)
            zeros = np.zeros(9, dtype=np.float64)
            imu = Imu(header=header('imu_link'), orientation=Quaternion(x=0.0, y=0.0, z=0.0, w=1.0),
                      orientation_covariance=zeros, angular_velocity=Vector3(x=0.0, y=0.0, z=0.0),
                      angular_velocity_covariance=zeros,
                      linear_acceleration=Vector3(x=0.0, y=0.0, z=9.81),
                      linear_acceleration_covariance=zeros)
            joints = JointState(header=header('base_link'), name=names,
                                position=np.array([0.0] * 4 + [0.3] * 4, dtype=np.float64),
                                velocity=np.zeros(8, dtype=np.float64),
                                effort=np.zeros(0, dtype=np.float64))
            points = np.array([[1.0 + i * 0.01, 0.5, -0.2, 10.0] for i in range(100)], dtype=np.float32)
            fields = [PointField(name=name, offset=4 * i, datatype=PointField.FLOAT32, count=1)
                      for i, name in enumerate(['x', 'y', 'z', 'intensity'])]
            cloud = PointCloud2(header=header('velodyne'), height=1, width=len(points), fields=fields,
                                is_bigendian=False, point_step=16, row_step=16 * len(points),
                                data=np.frombuffer(points.tobytes(), dtype=np.uint8),
                                is_dense=True)
            for topic, msg in [('/rosi/sensors/imu', imu), ('/joint_states', joints), ('/velodyne_points', cloud)]:
                writer.write(conns[topic], t, ts.serialize_cdr(msg, msg.__msgtype__))
                counts[topic] = counts.get(topic, 0) + 1
    return {'counts': counts}


def to_db3(source, directory):
    from rosbags.highlevel import AnyReader
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    counts = {}
    with AnyReader([Path(source)], default_typestore=get_typestore(Stores.EMPTY)) as reader, \
            Writer(Path(directory), version=8, storage_plugin=StoragePlugin.SQLITE3) as writer:
        conns = {}
        for c in reader.connections:
            qos = c.ext.offered_qos_profiles if hasattr(c.ext, 'offered_qos_profiles') else ''
            conns[c.id] = writer.add_connection(c.topic, c.msgtype, typestore=reader.typestore,
                                                offered_qos_profiles=qos)
        for c, timestamp, raw in reader.messages():
            writer.write(conns[c.id], timestamp, raw)
            counts[c.topic] = counts.get(c.topic, 0) + 1
    return {'counts': counts}


def main():
    command, path = sys.argv[1], sys.argv[2]
    if command == 'read':
        print(json.dumps({'mcap': read_mcap(path), 'rosbags': read_rosbags(path)}))
    elif command == 'write':
        print(json.dumps(write(path)))
    elif command == 'to-db3':
        print(json.dumps(to_db3(path, sys.argv[3])))
    else:
        raise SystemExit(f'unknown command {command!r}')


if __name__ == '__main__':
    main()
