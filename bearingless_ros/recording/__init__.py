"""MCAP recording in the rosbag2 layout (no ROS graph needed to write)."""
from .mcap_recorder import (OWN_METADATA, McapRecorder, Qos, RecorderFault, RecordFile, RecoverError,
                            bag_metadata, check_replaceable, message_definition, qos_metadata, recover,
                            type_hash)
from .splits import SPLIT_KEYS, SplitRecorder, split_path, split_set

__all__ = ["OWN_METADATA", "McapRecorder", "Qos", "RecorderFault", "RecordFile", "RecoverError", "SPLIT_KEYS",
           "SplitRecorder", "bag_metadata", "check_replaceable", "message_definition", "qos_metadata", "recover", "split_path", "split_set", "type_hash"]
