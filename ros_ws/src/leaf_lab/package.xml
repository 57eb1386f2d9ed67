<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>leaf_lab</name>
  <version>0.1.0</version>
  <description>Recorder, player, model-vs-measurement comparison, virtual rig, launch files and the ros2 command for wheel-only installs.</description>
  <maintainer email="dev@leafwind.org">Leafwind developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>leaf_interfaces</exec_depend>
  <exec_depend>leaf_common</exec_depend>
  <exec_depend>leaf_bag</exec_depend>
  <exec_depend>leaf_sim</exec_depend>
  <exec_depend>leaf_tracking</exec_depend>
  <exec_depend>leaf_electrometer</exec_depend>

  <exec_depend>python3-foxglove-sdk</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-websockets</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
