<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>fracsim_msgs</name>
  <version>0.1.0</version>
  <description>Message types of fracsim, the real-time simulator of fractional-order vibration models
    (half-car, quarter-car, mass-spring-damper, fractional Van der Pol, third-order oscillator).</description>
  <maintainer email="fracsim@example.invalid">fracsim developers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>builtin_interfaces</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
