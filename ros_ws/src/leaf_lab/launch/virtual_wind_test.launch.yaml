# Virtual wind test: the whole pipeline without hardware.
# Numbers go through $(eval float(...)) so that "duration:=20" is a double for the nodes.
#   world sim (its own leaf parameters) -> virtual camera -> tracker
#   world gap -> virtual Keithley 6517B (SCPI on loopback) -> electrometer driver
#   model sim (the leaf_sim defaults) + compare_node + recorder (+ optional Foxglove live view)
# Valid for the real `ros2 launch` and for Leafwind's own.
#   ros2 launch leaf_lab virtual_wind_test.launch.yaml wind_speed:=6.0 duration:=20 bag:=runs/t1
launch:
# Stopping (as the real launch reads it): SIGINT, then SIGTERM after sigterm_timeout s, SIGKILL
# sigkill_timeout s later. compare_node writes its summary and draws figures when it stops,
# which takes several seconds on a loaded machine: launch's 5 s would cut it short.
- arg: {name: sigterm_timeout, default: "30", description: "seconds from SIGINT to SIGTERM when stopping"}
- arg: {name: sigkill_timeout, default: "10", description: "seconds from SIGTERM to SIGKILL when stopping"}
- arg: {name: wind_speed, default: "6.0", description: "mean wind speed U [m/s]"}
- arg: {name: duration, default: "0.0", description: "seconds of wind after start-up; 0 = until Ctrl-C"}
- arg: {name: mu, default: "1.0", description: "artificial-leaf mass factor (model and world)"}
- arg: {name: kappa, default: "1.0", description: "artificial-petiole stiffness factor (model and world)"}
- arg: {name: lamina, default: "rigid", description: "lamina model of the model sim: rigid (Eq. 1-4) or flexible (bending laminae; docs/model.md)"}
- arg: {name: lamina_segments, default: "3", description: "lamina:=flexible: bending hinges per lamina (2..12)"}
- arg: {name: world_lamina, default: "rigid", description: "lamina model of the world sim: rigid or flexible (flexible needs lamina data in the world's YAMLs: world_like_model:=true has them, config/world_*.yaml do not)"}
- arg: {name: world_lamina_segments, default: "$(var lamina_segments)", description: "world_lamina:=flexible: hinges per lamina (default: the model's)"}
- arg: {name: bag, default: "wind_test", description: "output bag directory (must not exist)"}
- arg: {name: report_dir, default: "wind_test_report", description: "folder of the comparison summary"}
- arg: {name: world_like_model, default: "false", description: "true: the world uses the model's leaf parameters"}
- arg: {name: world_natural, default: "$(find-pkg-share leaf_lab)/config/world_natural.yaml", description: "world natural-leaf YAML"}
- arg: {name: world_artificial, default: "$(find-pkg-share leaf_lab)/config/world_artificial.yaml", description: "world artificial-leaf YAML"}
- arg: {name: camera_fps, default: "100.0", description: "virtual camera frame rate [frames/s] (the tracker keeps up with 100 here; docs/rig.md)"}
- arg: {name: camera_mm_per_px, default: "0.0", description: "virtual camera scale [mm/px]; 0 = the view from the leaves' reach (every marker in the frame, a flip included; origin args then ignored)"}
- arg: {name: camera_origin_u_px, default: "30.0", description: "column of the petiole joint in the frame [px]"}
- arg: {name: camera_origin_v_px, default: "130.0", description: "row of the petiole joint in the frame [px]"}
- arg: {name: scpi_port, default: "5025", description: "TCP port of the virtual electrometer on 127.0.0.1"}
- arg: {name: function, default: "voltage", description: "electrometer function: voltage, current or charge"}
- arg: {name: record_images, default: "false", description: "true: also record /camera/image_raw (~60 MB/s)"}
- arg: {name: live_view, default: "false", description: "true: Foxglove WebSocket on 127.0.0.1:8765"}

# The world: what the camera and the electrometer see.
- node:
    pkg: leaf_sim
    exec: sim_node
    name: world
    output: screen
    if: "$(var world_like_model)"
    on_exit: shutdown
    param:
    - {name: wind_speed, value: "$(eval 'float($(var wind_speed))')"}
    - {name: mu, value: "$(eval 'float($(var mu))')"}
    - {name: kappa, value: "$(eval 'float($(var kappa))')"}
    - {name: duration_s, value: "$(eval 'float($(var duration))')"}
    - {name: reset_grid_s, value: 0.5}
    - {name: frame_id, value: world}
    - {name: lamina, value: "$(var world_lamina)"}
    - {name: lamina_segments, value: "$(eval 'int($(var world_lamina_segments))')"}
    # /rig/world/state at the camera's fps: the camera renders only those (the first grid
    # state at or after each frame time, its own rule: the same frames as from all 500/s, for
    # any fps); the 500 Hz grid stays in the gap blocks the virtual 6517B reads. The other
    # 400 states/s went only to the recorder (~5 % of a core in the world; docs/rig.md)
    - {name: state_rate_hz, value: "$(eval 'float($(var camera_fps))')"}
    # only the gap blocks: the virtual 6517B integrates the TENG from them itself (its
    # /virtual_electrometer/truth has the charge per contact); the world's own TENG prediction
    # was read by nobody but the recorder (/rig/world/contacts then without charge figures)
    - {name: electrical, value: gap}
    remap:
    - {from: /model/state, to: /rig/world/state}
    - {from: /model/joint_states, to: /rig/world/joint_states}
    - {from: /model/contacts, to: /rig/world/contacts}
    # the world's TENG output is not the model's prediction: on /model/electrical the two
    # sims' blocks interleaved (compare_node read a charge series jumping between them)
    - {from: /model/electrical, to: /rig/world/electrical}
- node:
    pkg: leaf_sim
    exec: sim_node
    name: world
    output: screen
    unless: "$(var world_like_model)"
    on_exit: shutdown
    param:
    - {name: wind_speed, value: "$(eval 'float($(var wind_speed))')"}
    - {name: mu, value: "$(eval 'float($(var mu))')"}
    - {name: kappa, value: "$(eval 'float($(var kappa))')"}
    - {name: duration_s, value: "$(eval 'float($(var duration))')"}
    - {name: reset_grid_s, value: 0.5}
    - {name: natural_params_file, value: "$(var world_natural)"}
    - {name: artificial_params_file, value: "$(var world_artificial)"}
    - {name: frame_id, value: world}
    - {name: lamina, value: "$(var world_lamina)"}
    - {name: lamina_segments, value: "$(eval 'int($(var world_lamina_segments))')"}
    # /rig/world/state at the camera's fps: the camera renders only those (the first grid
    # state at or after each frame time, its own rule: the same frames as from all 500/s, for
    # any fps); the 500 Hz grid stays in the gap blocks the virtual 6517B reads. The other
    # 400 states/s went only to the recorder (~5 % of a core in the world; docs/rig.md)
    - {name: state_rate_hz, value: "$(eval 'float($(var camera_fps))')"}
    # only the gap blocks: the virtual 6517B integrates the TENG from them itself (its
    # /virtual_electrometer/truth has the charge per contact); the world's own TENG prediction
    # was read by nobody but the recorder (/rig/world/contacts then without charge figures)
    - {name: electrical, value: gap}
    remap:
    - {from: /model/state, to: /rig/world/state}
    - {from: /model/joint_states, to: /rig/world/joint_states}
    - {from: /model/contacts, to: /rig/world/contacts}
    # the world's TENG output is not the model's prediction: on /model/electrical the two
    # sims' blocks interleaved (compare_node read a charge series jumping between them)
    - {from: /model/electrical, to: /rig/world/electrical}

# The model under test.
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
    - {name: reset_grid_s, value: 0.5}
    - {name: lamina, value: "$(var lamina)"}
    - {name: lamina_segments, value: "$(eval 'int($(var lamina_segments))')"}

# Camera side: render the world, track it with the lab's tracker.
- node:
    pkg: leaf_lab
    exec: virtual_camera
    name: virtual_camera
    output: screen
    on_exit: shutdown
    param:
    - {name: fps, value: "$(eval 'float($(var camera_fps))')"}
    - {name: calibration_file, value: "$(var report_dir)/tracker_config.yaml"}
    - {name: reset_services, value: ["/world/reset", "/model/reset"]}
    - {name: reset_grid_s, value: 0.5}
    - {name: start_when_subscribed_by, value: tracker_node}
    # the live comparison and the bag must see the run from its first state
    - {name: start_after_subscribers, value: ["compare_node@/model/state", "compare_node@/tracking/leaves", "recorder@/model/state"]}
    - {name: mm_per_px, value: "$(eval 'float($(var camera_mm_per_px))')"}
    - {name: origin_u_px, value: "$(eval 'float($(var camera_origin_u_px))')"}
    - {name: origin_v_px, value: "$(eval 'float($(var camera_origin_v_px))')"}
- node:
    pkg: leaf_tracking
    exec: tracker_node
    name: tracker_node
    output: screen
    on_exit: shutdown
    param:
    - {name: config, value: "$(var report_dir)/tracker_config.yaml"}
    - {name: wait_for_config_s, value: 120.0}

# Electrical side: the virtual 6517B on loopback, read by the real driver over SCPI.
- node:
    pkg: leaf_electrometer
    exec: virtual_electrometer
    name: virtual_electrometer
    output: screen
    on_exit: shutdown
    param:
    - {name: port, value: "$(var scpi_port)"}
    - {name: gap_topic, value: /rig/world/state}
- node:
    pkg: leaf_electrometer
    exec: electrometer_node
    name: electrometer_node
    output: screen
    on_exit: shutdown
    param:
    - {name: resource, value: "TCPIP::127.0.0.1::$(var scpi_port)::SOCKET"}
    - {name: function, value: "$(var function)"}
    # each reading integrates over its whole 2 ms sample period (0.12 NPLC at the virtual
    # instrument's 60 Hz line), a boxcar before the sampling: at 0.01 NPLC the 0.17 ms aperture
    # caught the ~1 ms contact spike at one phase of the 2 ms grid, the same for every contact
    # of the periodic gust, and the charge per contact came out -8 ... +13 % by that phase
    - {name: nplc, value: 0.12}

# Model vs measurement, and everything into the bag.
- node:
    pkg: leaf_lab
    exec: compare_node
    name: compare_node
    output: screen
    on_exit: shutdown
    param:
    - {name: output_dir, value: "$(var report_dir)"}
    - {name: offset_mode, value: estimate}
    - {name: label, value: "virtual wind test, U = $(var wind_speed) m/s"}
# --include-unpublished-topics: subscribe also to topics known so far only from a
# subscriber, so that each is recorded from its first message (a best-effort
# publisher joining later is re-adapted to). The world's joint states are for a live view
# only (its /rig/world/state is recorded): unrecorded, the world does not publish them, which
# halves its publishing cost (docs/rig.md, issue 15).
- node:
    pkg: leaf_bag
    exec: recorder
    name: recorder
    output: screen
    on_exit: shutdown
    if: "$(var record_images)"
    args: "-a --include-unpublished-topics -o $(var bag) --compression-format zstd --exclude-regex /rig/world/joint_states"
- node:
    pkg: leaf_bag
    exec: recorder
    name: recorder
    output: screen
    on_exit: shutdown
    unless: "$(var record_images)"
    args: "-a --include-unpublished-topics -o $(var bag) --exclude-regex /camera/.*|/tracking/debug_image|/rig/world/joint_states"
- node:
    pkg: leaf_lab
    exec: live_view
    name: live_view
    output: screen
    if: "$(var live_view)"
