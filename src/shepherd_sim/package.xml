<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>shepherd_sim</name>
  <version>0.1.0</version>
  <description>Shepherding simulator: a ROS-free batched core (differential-drive e-pucks, line-of-sight sensor, sheep model) and the ROS 2 simulator nodes.</description>
  <maintainer email="shepherd-dev@example.com">shepherd developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend version_gte="0.2.0">shepherd_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <!-- rosdep/shepherd.yaml: no key in ros/rosdistro yet -->
  <exec_depend>python3-pymunk-pip</exec_depend>
  <!-- engine enki: Enki's library and headers (shepherd's binding is built on first use) -->
  <exec_depend>enki</exec_depend>

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
