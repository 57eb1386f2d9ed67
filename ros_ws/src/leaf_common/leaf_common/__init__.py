"""Shared by every Leafwind package: the node layer and the physics cores used in several places.

Core modules here (``teng`` ...) never import rclpy; the node layer modules do.
"""
