# Lab wind test with real hardware: high-speed camera images on a topic, a Keithley 6517B on
# Numbers go through $(eval float(...)) so that "duration:=20" is a double for the nodes.
# GPIB / serial / a TCP adapter, the model, the comparison and the recorder.
#   ros2 launch leaf_lab lab_wind_test.launch.yaml image_topic:=/hs_camera/image_raw \
#       tracker_config:=markers.yaml electrometer:=GPIB0::27::INSTR wind_speed:=4.1 bag:=wt_01
# Valid for the real `ros2 launch` and for Leafwind's own.
launch:
# Stopping (as the real launch reads it): SIGINT, then SIGTERM after sigterm_timeout s, SIGKILL
# sigkill_timeout s later. compare_node writes its summary and draws figures when it stops,
# which takes several seconds on a loaded machine: launch's 5 s would cut it short.
- arg: {name: sigterm_timeout, default: "30", description: "seconds from SIGINT to SIGTERM when stopping"}
- arg: {name: sigkill_timeout, default: "10", description: "seconds from SIGTERM to SIGKILL when stopping"}
- arg: {name: wind_speed, default: "6.0", description: "fan wind speed U for the model [m/s]"}
- arg: {name: mu, default: "1.0", description: "artificial-leaf mass factor of the model"}
- arg: {name: kappa, default: "1.0", description: "artificial-petiole stiffness factor of the model"}
- arg: {name: natural_params, default: "", description: "natural-leaf YAML of the model ('' = packaged N. oleander)"}
- arg: {name: artificial_params, default: "", description: "artificial-leaf YAML of the model ('' = packaged prototype)"}
- arg: {name: lamina, default: "rigid", description: "lamina model of the model: rigid (Eq. 1-4) or flexible (bending laminae; docs/model.md)"}
- arg: {name: lamina_segments, default: "3", description: "lamina:=flexible: bending hinges per lamina (2..12)"}
- arg: {name: image_topic, default: "/camera/image_raw", description: "the camera driver's sensor_msgs/Image topic"}
- arg: {name: tracker_config, description: "marker configuration YAML (docs/tracking.md)"}
- arg: {name: camera_fps, default: "900.0", description: "the camera's true frame rate [Hz]"}
- arg: {name: electrometer, default: "GPIB0::27::INSTR", description: "VISA resource of the 6517B (GPIB0::27::INSTR, ASRL/dev/ttyUSB0::INSTR, TCPIP::host::port::SOCKET)"}
- arg: {name: function, default: "voltage", description: "electrometer function: voltage, current or charge"}
- arg: {name: wind_topic_source, default: "model", description: "model (Eq. 8) or topic (anemometer on /wind)"}
- arg: {name: bag, default: "lab_wind_test", description: "output bag directory (must not exist)"}
- arg: {name: report_dir, default: "lab_wind_test_report", description: "folder of the comparison summary"}
- arg: {name: live_view, default: "false", description: "true: Foxglove WebSocket on 127.0.0.1:8765"}

- node:
    pkg: leaf_sim
    exec: sim_node
    name: model
    output: screen
    on_exit: shutdown
    param:
    - {name: wind_speed, value: "$(eval 'float($(var wind_speed))')"}
    - {name: mu, value: "$(eval 'float($(var mu))')"}
    - {name: kappa, value: "$(eval 'float($(var kappa))')"}
    - {name: natural_params_file, value: "$(var natural_params)"}
    - {name: artificial_params_file, value: "$(var artificial_params)"}
    - {name: wind_source, value: "$(var wind_topic_source)"}
    - {name: lamina, value: "$(var lamina)"}
    - {name: lamina_segments, value: "$(eval 'int($(var lamina_segments))')"}
- node:
    pkg: leaf_tracking
    exec: tracker_node
    name: tracker_node
    output: screen
    on_exit: shutdown
    param:
    - {name: config, value: "$(var tracker_config)"}
    - {name: fps, value: "$(eval 'float($(var camera_fps))')"}
    remap:
    - {from: /camera/image_raw, to: "$(var image_topic)"}
- node:
    pkg: leaf_electrometer
    exec: electrometer_node
    name: electrometer_node
    output: screen
    on_exit: shutdown
    param:
    - {name: resource, value: "$(var electrometer)"}
    - {name: function, value: "$(var function)"}
    # every poll sends the instrument's whole ring (the 6517B has no partial read): 0.5 s
    # blocks out of a 2 s ring keep the link at ~100 kB/s, as before issue 15; the driver's
    # 50 ms default out of 4 s would need ~2 MB/s, more than GPIB or RS-232 is known to carry
    # here (not measured on the instrument)
    - {name: block_s, value: 0.5}
    - {name: ring_s, value: 2.0}
- node:
    pkg: leaf_lab
    exec: compare_node
    name: compare_node
    output: screen
    on_exit: shutdown
    param:
    - {name: output_dir, value: "$(var report_dir)"}
    - {name: offset_mode, value: estimate}
    - {name: label, value: "lab wind test, U = $(var wind_speed) m/s"}
# --include-unpublished-topics: subscribe also to topics known so far only from a
# subscriber, so that each is recorded from its first message (a best-effort
# publisher joining later is re-adapted to).
- node:
    pkg: leaf_bag
    exec: recorder
    name: recorder
    output: screen
    on_exit: shutdown
    args: "-a --include-unpublished-topics -o $(var bag) --exclude-regex /tracking/debug_image"
- node:
    pkg: leaf_lab
    exec: live_view
    name: live_view
    output: screen
    if: "$(var live_view)"
