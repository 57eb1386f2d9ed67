"""rosbag2-compatible MCAP bags without ROS: writer, reader, info, reindex, export.

Nothing in this package imports ``rclpy`` or message classes (the ``cli`` module imports the
recorder/player nodes lazily, only for ``record`` and ``play``).
"""

from leaf_lab.bag.errors import BagError
from leaf_lab.bag.metadata import BagMetadata, FileInfo, TopicInfo
from leaf_lab.bag.reader import BagMessage, BagReader
from leaf_lab.bag.writer import BagWriter

__all__ = ["BagError", "BagMetadata", "BagMessage", "BagReader", "BagWriter", "FileInfo",
           "TopicInfo"]
