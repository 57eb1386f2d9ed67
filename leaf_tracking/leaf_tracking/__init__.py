"""Headless marker tracking of high-speed camera frames of the leaf pair, and its ROS 2 nodes."""
