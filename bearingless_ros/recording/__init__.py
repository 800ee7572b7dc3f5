"""MCAP recording in the rosbag2 layout (no ROS graph needed to write)."""
from .mcap_recorder import (OWN_METADATA, McapRecorder, Qos, bag_metadata, message_definition, qos_metadata,
                            recover, type_hash)

__all__ = ["OWN_METADATA", "McapRecorder", "Qos", "bag_metadata", "message_definition", "qos_metadata", "recover",
           "type_hash"]
