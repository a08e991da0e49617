<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>shepherd_evolution</name>
  <version>0.1.0</version>
  <description>CMA-ES evolution of shepherd controllers, the evolution node and the shepherd command-line interface.</description>
  <maintainer email="shepherd-dev@example.com">shepherd developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>action_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>shepherd_controller</exec_depend>
  <exec_depend version_gte="0.2.0">shepherd_msgs</exec_depend>
  <exec_depend>shepherd_sim</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-imageio</exec_depend>
  <exec_depend>python3-pil</exec_depend>
  <exec_depend>mcap-ros2-support</exec_depend>
  <!-- rosdep/shepherd.yaml: no key in ros/rosdistro yet -->
  <exec_depend>python3-cma-pip</exec_depend>
  <exec_depend>python3-foxglove-sdk-pip</exec_depend>
  <exec_depend>python3-imageio-ffmpeg-pip</exec_depend>
  <exec_depend>python3-mcap-pip</exec_depend>
  <exec_depend>python3-ray-pip</exec_depend>

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-pytest-xdist</test_depend>
  <!-- tests/ (this package runs tests/evolution, figures, ros and the top level) -->
  <test_depend>python3-protobuf</test_depend>
  <test_depend>python3-rosbags-pip</test_depend>
  <test_depend>python3-websockets</test_depend>
  <test_depend>python3-catkin-pkg</test_depend>
  <test_depend>python3-colcon-common-extensions</test_depend>
  <test_depend>python3-rosdep</test_depend>
  <test_depend>python3-rosdistro-modules</test_depend>
  <test_depend>python3-rospkg</test_depend>
  <test_depend>nodejs</test_depend>
  <test_depend>npm</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
