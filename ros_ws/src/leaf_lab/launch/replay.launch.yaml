# Re-analysis of a recorded wind test: the player publishes the bag (and /clock), the
# comparison runs on sim time and writes its summary when the bag ends.
#   ros2 launch leaf_lab replay.launch.yaml bag:=runs/wind_test_01 report_dir:=runs/replay_01
# Valid for the real `ros2 launch` and for Leafwind's own.
launch:
# Stopping (as the real launch reads it): SIGINT, then SIGTERM after sigterm_timeout s, SIGKILL
# sigkill_timeout s later. compare_node writes its summary and draws figures when it stops,
# which takes several seconds on a loaded machine: launch's 5 s would cut it short.
- arg: {name: sigterm_timeout, default: "30", description: "seconds from SIGINT to SIGTERM when stopping"}
- arg: {name: sigkill_timeout, default: "10", description: "seconds from SIGTERM to SIGKILL when stopping"}
- arg: {name: bag, description: "bag directory or .mcap file to replay"}
- arg: {name: report_dir, default: "replay_report", description: "folder of the comparison summary"}
- arg: {name: rate, default: "1.0", description: "playback rate factor"}
- arg: {name: live_view, default: "false", description: "true: Foxglove WebSocket on 127.0.0.1:8765"}

- node:
    pkg: leaf_bag
    exec: player
    name: player
    output: screen
    on_exit: shutdown
    args: "$(var bag) --clock --rate $(var rate) --exclude-topics /compare/metrics /clock"
- node:
    pkg: leaf_lab
    exec: compare_node
    name: compare_node
    output: screen
    on_exit: shutdown
    param:
    - {name: use_sim_time, value: true}
    - {name: output_dir, value: "$(var report_dir)"}
    - {name: offset_mode, value: estimate}
    - {name: label, value: "replay of $(var bag)"}
- node:
    pkg: leaf_lab
    exec: live_view
    name: live_view
    output: screen
    if: "$(var live_view)"
    param:
    - {name: use_sim_time, value: true}
