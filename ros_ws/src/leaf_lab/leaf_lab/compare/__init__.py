"""Model-vs-measurement comparison core (no rclpy, no message types).

`ingest` turns messages (duck-typed) into rows of `CompareData`; `window.compute_window` computes
one `WindowMetrics` from it; the live node and the offline `analyze` call exactly these two.
"""
