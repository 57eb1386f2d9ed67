"""The one node layer of the suite (imports rclpy; the cores of every package do not).

- ``spec``: parameter tables as data (``Param``, ``ParamTable``), checked without rclpy
- ``params``: ``declare_params`` -- declares a table once, one validation path at start-up and
  at run time, side effects after the set, atomic multi-parameter changes
- ``main``: ``run_node`` -- SIGINT/SIGTERM, clean shutdown, exit codes, errors as one line
- ``spin``: the executor (``executor`` parameter, default events) and one turn of the loop
- ``diagnostics``: ``Diagnostics`` -- /diagnostics statuses built the same way everywhere
- ``qos``: the QoS profiles of the suite's topics
- ``heartbeat``: the plumbing node every package ships as ``heartbeat``

docs/nodes.md is the user-facing description.
"""
