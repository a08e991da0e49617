"""The e-puck of Webots (webots_ros2_epuck) running the shepherd's nodes from its camera.

Full ROS 2 installs only (launch_ros is not on PyPI):

    ros2 launch webots_ros2_epuck robot_launch.py              # Webots with one e-puck
    ros2 launch shepherd_controller webots_epuck.launch.py [namespace:=epuck_0]
        [controller:=table1] [image_topic:=/camera/image_raw] [cmd_vel_topic:=/cmd_vel]

epuck.launch.py with Webots' topics (camera /camera/image_raw, bgra8; /cmd_vel) and the
parameters of config/webots_epuck.yaml (the simulated camera: 52 x 39 px over 0.84 rad).
"""
import os

try:
    from ament_index_python.packages import get_package_share_directory
    from launch import LaunchDescription
    from launch.actions import DeclareLaunchArgument, IncludeLaunchDescription
    from launch.launch_description_sources import PythonLaunchDescriptionSource
    from launch.substitutions import LaunchConfiguration
except ImportError:  # a PyPI-wheels workspace: the file stays importable, launching needs ROS
    LaunchDescription = None


def generate_launch_description():
    if LaunchDescription is None:
        raise RuntimeError('webots_epuck.launch.py needs launch and launch_ros (a full ROS 2 '
                           'install)')
    share = get_package_share_directory('shepherd_controller')
    defaults = {'namespace': 'epuck_0', 'controller': 'table1',
                'image_topic': '/camera/image_raw', 'cmd_vel_topic': '/cmd_vel',
                'params_file': os.path.join(share, 'config', 'webots_epuck.yaml')}
    return LaunchDescription(
        [DeclareLaunchArgument(k, default_value=v) for k, v in defaults.items()]
        + [IncludeLaunchDescription(
            PythonLaunchDescriptionSource(os.path.join(share, 'launch', 'epuck.launch.py')),
            launch_arguments=[(k, LaunchConfiguration(k)) for k in defaults]
            + [('start_robot', 'false')])])
