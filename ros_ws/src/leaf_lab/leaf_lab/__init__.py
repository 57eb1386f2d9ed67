"""Recorder, player, model-vs-measurement comparison, virtual rig, launch files and the ros2
command for wheel-only installs."""
