"""Recordings of PICO's sensors, read into the course's IO types.

A recording is the laser scans, each paired with the latest odometry reading at or
before it, in time order: what `read_laser_data` and `read_odometry_data` would have
returned on the robot. Two sources:

- a NumPy `.npz` of scans (keys NPZ_KEYS; the shared 2019-05-07 file is 243 scans of a
  standing PICO) with no odometry;
- a ROS 1 `.bag` read through rosbags' AnyReader: `sensor_msgs/LaserScan` and, when the
  bag has it, `nav_msgs/Odometry`, on the course's usual topics or those named.

rosbags is an optional dependency (the `replay` extra): it is imported only when a bag
is read, so the npz path and the rest of the stack never need it. Everything the user
hands in is checked here; a `RecordingError` says what is wrong in one line, before
anything has run.
"""
from __future__ import annotations

import math
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from emc.io import LaserData, OdometryData

NPZ_KEYS = ("ranges", "stamps", "angle_min", "angle_max", "angle_increment", "range_min", "range_max")
LASER_TOPICS = ("/scan", "/pico/laser", "/laser")    # tried in this order when no --laser-topic is given
ODOM_TOPICS = ("/odom", "/pico/odom")
LASER_TYPE = "sensor_msgs/msg/LaserScan"             # rosbags' names of the ROS 1 types
ODOM_TYPE = "nav_msgs/msg/Odometry"
SUFFIXES = (".npz", ".bag")
INSTALL_HINT = 'pip install "pico-emc[replay]"'
NS = 1e-9                                            # rosbags' timestamps are nanoseconds


class RecordingError(ValueError):
    """A recording that cannot be replayed; the message says why, in one line."""


@dataclass(frozen=True)
class Recording:
    path: Path
    frames: list[tuple[LaserData, OdometryData | None]]  # each scan with the latest odometry at or before it
    has_odometry: bool        # False: the robot is taken to stand still at the odometry origin
    laser_topic: str | None = None   # the bag's topics read (None for an npz)
    odom_topic: str | None = None

    @property
    def stamps(self) -> np.ndarray:
        return np.array([scan.timestamp for scan, _ in self.frames])

    @property
    def duration(self) -> float:
        """Seconds from the first scan to the last."""
        return float(self.frames[-1][0].timestamp - self.frames[0][0].timestamp)


def load(path: str | Path, laser_topic: str | None = None, odom_topic: str | None = None) -> Recording:
    """The recording at `path` (.npz or .bag); topics apply to bags only."""
    p = Path(path)
    if not p.exists():
        raise RecordingError(f"{p}: no such file")
    if p.suffix.lower() not in SUFFIXES:
        raise RecordingError(f"{p}: unknown recording type {p.suffix or '(no suffix)'!r} "
                             f"(expected one of {', '.join(SUFFIXES)})")
    if not p.is_file():
        raise RecordingError(f"{p}: not a file")
    recording = load_npz(p) if p.suffix.lower() == ".npz" else load_bag(p, laser_topic, odom_topic)
    if not recording.frames:
        raise RecordingError(f"{p}: no laser scans")
    return recording


def pair(scans: Sequence[LaserData], odometry: Sequence[OdometryData]) -> list[tuple[LaserData, OdometryData | None]]:
    """Sort both by time and give each scan the latest odometry reading at or before it
    (None before the first one): the robot reads both every tick and keeps the newest."""
    scans = sorted(scans, key=lambda s: s.timestamp)
    odometry = sorted(odometry, key=lambda o: o.timestamp)
    stamps = np.array([o.timestamp for o in odometry])
    frames: list[tuple[LaserData, OdometryData | None]] = []
    for scan in scans:
        k = int(np.searchsorted(stamps, scan.timestamp, side="right")) - 1
        frames.append((scan, odometry[k] if k >= 0 else None))
    return frames


# ------------------------------------------------------------------------------ npz
def load_npz(path: Path) -> Recording:
    try:
        with np.load(path, allow_pickle=False) as data:
            missing = [k for k in NPZ_KEYS if k not in data.files]
            if missing:
                raise RecordingError(f"{path}: missing key(s) {', '.join(missing)} (an npz recording has "
                                     f"{', '.join(NPZ_KEYS)})")
            arrays = {k: np.asarray(data[k]) for k in NPZ_KEYS}
    except RecordingError:
        raise
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise RecordingError(f"{path}: not a readable npz file ({exc})") from None
    ranges, stamps = arrays["ranges"], arrays["stamps"]
    if ranges.ndim != 2 or stamps.ndim != 1 or len(stamps) != len(ranges):
        raise RecordingError(f"{path}: ranges must be (scans, beams) and stamps (scans,), "
                             f"got {ranges.shape} and {stamps.shape}")
    try:
        geometry = {k: float(arrays[k]) for k in NPZ_KEYS[2:]}
        ranges, stamps = ranges.astype(np.float32), stamps.astype(float)
    except (TypeError, ValueError) as exc:
        raise RecordingError(f"{path}: the beam geometry and ranges must be numbers ({exc})") from None
    _check_geometry(path, geometry, ranges.shape[1])
    if not np.all(np.isfinite(stamps)):
        raise RecordingError(f"{path}: stamps must be finite")
    scans = [LaserData(geometry["range_min"], geometry["range_max"], geometry["angle_min"], geometry["angle_max"],
                       geometry["angle_increment"], float(t), r) for r, t in zip(ranges, stamps)]
    return Recording(path, pair(scans, []), has_odometry=False)


def _check_geometry(path: Path, g: dict[str, float], beams: int) -> None:
    if not all(math.isfinite(v) for v in g.values()):
        raise RecordingError(f"{path}: the beam geometry must be finite, got {g}")
    if not g["angle_increment"] > 0 or not 0 <= g["range_min"] < g["range_max"] or beams < 1:
        raise RecordingError(f"{path}: needs angle_increment > 0, 0 <= range_min < range_max and beams, "
                             f"got {g} and {beams} beams")


# ------------------------------------------------------------------------------ bags
def load_bag(path: Path, laser_topic: str | None = None, odom_topic: str | None = None) -> Recording:
    try:
        from rosbags.highlevel import AnyReader, AnyReaderError
        from rosbags.typesys import Stores, get_typestore
    except ImportError:
        raise RecordingError(f"{path}: reading ROS bags needs the rosbags package: {INSTALL_HINT}") from None
    try:
        # ROS 1 bags carry their message definitions; the Noetic store only backs up a bag without
        with AnyReader([path], default_typestore=get_typestore(Stores.ROS1_NOETIC)) as reader:
            topics = {name: info.msgtype for name, info in reader.topics.items()}
            laser = _choose(path, topics, laser_topic, LASER_TOPICS, LASER_TYPE, "laser", required=True)
            odom = _choose(path, topics, odom_topic, ODOM_TOPICS, ODOM_TYPE, "odom", required=False)
            wanted = [c for c in reader.connections if c.topic in (laser, odom)]
            scans: list[LaserData] = []
            odometry: list[OdometryData] = []
            for connection, stamp_ns, raw in reader.messages(connections=wanted):
                msg = reader.deserialize(raw, connection.msgtype)
                if connection.topic == laser:
                    scans.append(_laser(msg, stamp_ns))
                else:
                    odometry.append(_odometry(msg, stamp_ns))
    except RecordingError:
        raise
    except (AnyReaderError, OSError, ValueError, KeyError, AttributeError) as exc:
        raise RecordingError(f"{path}: not a readable ROS bag ({type(exc).__name__}: {exc})") from None
    return Recording(path, pair(scans, odometry), has_odometry=bool(odometry), laser_topic=laser, odom_topic=odom)


def _choose(path: Path, topics: dict[str, str | None], asked: str | None, defaults: Sequence[str],
            msgtype: str, what: str, required: bool) -> str | None:
    """The topic to read: the one asked for (it must be there), else the first default present.
    `what` names the sensor as the --WHAT-topic option does."""
    available = ", ".join(f"{t} ({m})" for t, m in sorted(topics.items())) or "none"
    if asked is not None:
        candidates = [asked]
        if asked not in topics:
            raise RecordingError(f"{path}: no {what} topic {asked!r} (topics: {available})")
    else:
        candidates = [t for t in defaults if t in topics]
        if not candidates:
            if required:
                raise RecordingError(f"{path}: no {what} topic (looked for {', '.join(defaults)}; topics: "
                                     f"{available}); name it with --{what}-topic")
            return None
    topic = candidates[0]
    if topics[topic] != msgtype:
        raise RecordingError(f"{path}: topic {topic} holds {topics[topic]}, not {msgtype}")
    return topic


def _stamp(msg: Any, stamp_ns: int) -> float:
    """The message's header stamp (when the data was taken), else the time it was recorded."""
    stamp = msg.header.stamp
    t = stamp.sec + stamp.nanosec * NS
    return float(t) if t > 0 else stamp_ns * NS


def _laser(msg: Any, stamp_ns: int) -> LaserData:
    return LaserData(float(msg.range_min), float(msg.range_max), float(msg.angle_min), float(msg.angle_max),
                     float(msg.angle_increment), _stamp(msg, stamp_ns), np.asarray(msg.ranges, dtype=np.float32))


def _odometry(msg: Any, stamp_ns: int) -> OdometryData:
    """The planar pose: x, y and the yaw of the orientation quaternion."""
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    yaw = math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
    return OdometryData(float(p.x), float(p.y), yaw, _stamp(msg, stamp_ns))
