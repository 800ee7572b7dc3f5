"""MCAP recording in the rosbag2 layout (no ROS graph needed to write)."""
from .mcap_recorder import McapRecorder, Qos, message_definition, qos_metadata, recover

__all__ = ["McapRecorder", "Qos", "message_definition", "qos_metadata", "recover"]
