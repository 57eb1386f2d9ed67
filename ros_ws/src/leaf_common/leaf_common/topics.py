"""The suite's topic names, in one place (CONTRIBUTING.md's topic table).

Plain strings, no rclpy: the offline tools (analyze, bag export) use them too. Nodes take
remaps, so these are the defaults a lab changes with ``-r /from:=/to``, not fixed wiring.
"""

MODEL_JOINT_STATES = "/model/joint_states"
MODEL_STATE = "/model/state"
MODEL_CONTACTS = "/model/contacts"
MODEL_ELECTRICAL = "/model/electrical"  # sim_node: predicted TENG output (SampleBlock)
WIND = "/wind"
CAMERA_IMAGE = "/camera/image_raw"
TRACKING_MARKERS = "/tracking/markers"
TRACKING_LEAVES = "/tracking/leaves"
TRACKING_JOINT_STATES = "/tracking/joint_states"
TRACKING_DEBUG_IMAGE = "/tracking/debug_image"
ELECTROMETER_SAMPLES = "/electrometer/samples"
ELECTROMETER_EVENTS = "/electrometer/events"
SCOPE_SAMPLES = "/scope/samples"
SCOPE_EVENTS = "/scope/events"
RIG_WORLD_STATE = "/rig/world/state"
COMPARE_METRICS = "/compare/metrics"
DIAGNOSTICS = "/diagnostics"
CLOCK = "/clock"
