"""Leafwind's own ``ros2`` command for installs that only have the rclpy PyPI wheels.

It provides the verbs the project uses with the real command's syntax (see docs/ros2cli.md).
The setup never installs it where a real ``ros2`` is on PATH.
"""
