<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>leaf_electrometer</name>
  <version>0.1.0</version>
  <description>Keithley 6517B electrometer and oscilloscope drivers, contact-event detection and a virtual electrometer.</description>
  <maintainer email="dev@leafwind.org">Leafwind developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>leaf_interfaces</exec_depend>
  <exec_depend>leaf_common</exec_depend>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-pyvisa</exec_depend>
  <exec_depend>python3-pyvisa-py</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
