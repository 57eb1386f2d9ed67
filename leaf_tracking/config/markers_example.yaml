# Marker configuration for `track` / `tracker_node` (format: docs/tracking.md).
# Positions are those of the first frame tracked, x = image column, y = image row [px]
# (find them with `track VIDEO --list-blobs`). These numbers match `synth_video DIR` at 640x480.
fps: 900.0                      # the camera's true frame rate (a container's fps is not trusted)
defaults: {radius_px: 4.0, polarity: dark}   # dark dots on a bright leaf, or bright on dark
markers:
  natural_base: [189.8, 221.1]
  natural_center: [269.4, 213.4]
  natural_tip: [349.1, 205.7]
  artificial_base: [189.8, 251.1]
  artificial_center: [269.4, 243.4]
  artificial_tip: {x: 349.1, y: 235.7, radius_px: 4.0}
calibration:
  mm_per_px: 0.1                # or stick: {p1: [x, y], p2: [x, y], length_mm: 30.0}
  origin_px: [150.0, 240.0]     # the petiole joint O
  axis_angle_deg: 0.0           # world +x, counter-clockwise from image +x
tracking: {}                    # tolerances, see docs/tracking.md (defaults are fine)
