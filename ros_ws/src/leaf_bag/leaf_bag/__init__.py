"""rosbag2-compatible MCAP bags without ROS: writer, reader, info, reindex, export.

Nothing in this package imports ``rclpy`` or message classes (the ``cli`` module imports the
recorder/player nodes lazily, only for ``record`` and ``play``).
"""

from leaf_bag.errors import BagError
from leaf_bag.metadata import BagMetadata, FileInfo, TopicInfo
from leaf_bag.reader import BagMessage, BagReader
from leaf_bag.writer import BagWriter

__all__ = [
    "BagError",
    "BagMetadata",
    "BagMessage",
    "BagReader",
    "BagWriter",
    "FileInfo",
    "TopicInfo",
]
