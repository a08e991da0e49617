"""One real e-puck (epuck_ros2 on a Pi-puck) running the shepherd's nodes from its camera.

Full ROS 2 installs only (launch_ros is not on PyPI):

    ros2 launch epuck_ros2 robot_launch.py camera:=true        # on the robot: driver + camera
    ros2 launch shepherd_controller epuck.launch.py [namespace:=epuck_0] [controller:=table1]
        [image_topic:=/image_raw] [cmd_vel_topic:=/cmd_vel] [params_file:=FILE.yaml]
        [start_robot:=false]

In `namespace` it starts line_of_sight_node (camera image -> LineOfSight; parameters
config/epuck.yaml: the e-puck camera's field of view, colour classes, best-effort image QoS,
watchdog) and controller_node with output:=twist, remapped onto the driver's topics:
camera/image_raw -> image_topic (epuck_ros2: /image_raw, rgb8) and cmd_vel -> cmd_vel_topic
(epuck_ros2: /cmd_vel). start_robot:=true also includes epuck_ros2's robot_launch.py with
camera:=true. webots_epuck.launch.py is this file with Webots' topics and camera.
"""
import os

try:
    from ament_index_python.packages import get_package_share_directory
    from launch import LaunchDescription
    from launch.actions import DeclareLaunchArgument, IncludeLaunchDescription
    from launch.conditions import IfCondition
    from launch.launch_description_sources import PythonLaunchDescriptionSource
    from launch.substitutions import LaunchConfiguration
    from launch_ros.actions import Node
except ImportError:  # a PyPI-wheels workspace: the file stays importable, launching needs ROS
    LaunchDescription = None


def generate_launch_description():
    if LaunchDescription is None:
        raise RuntimeError('epuck.launch.py needs launch and launch_ros (a full ROS 2 install)')
    share = get_package_share_directory('shepherd_controller')
    arg = LaunchConfiguration
    remap_cmd_vel = ('cmd_vel', arg('cmd_vel_topic'))
    actions = [
        DeclareLaunchArgument('namespace', default_value='epuck_0',
                              description='namespace of the shepherd nodes of this robot'),
        DeclareLaunchArgument('controller', default_value='table1',
                              description='preset name or controller YAML file'),
        DeclareLaunchArgument('image_topic', default_value='/image_raw',
                              description='camera topic of the robot (sensor_msgs/Image)'),
        DeclareLaunchArgument('cmd_vel_topic', default_value='/cmd_vel',
                              description='velocity topic of the robot driver'),
        DeclareLaunchArgument('params_file',
                              default_value=os.path.join(share, 'config', 'epuck.yaml'),
                              description='line_of_sight_node parameters (YAML)'),
        DeclareLaunchArgument('start_robot', default_value='false',
                              description="also launch epuck_ros2's driver and camera"),
        Node(package='shepherd_controller', executable='line_of_sight_node',
             namespace=arg('namespace'), parameters=[arg('params_file')],
             remappings=[('camera/image_raw', arg('image_topic')), remap_cmd_vel],
             output='screen'),
        Node(package='shepherd_controller', executable='controller_node',
             namespace=arg('namespace'),
             parameters=[{'controller': arg('controller'), 'output': 'twist'}],
             remappings=[remap_cmd_vel], output='screen'),
    ]
    try:
        robot = os.path.join(get_package_share_directory('epuck_ros2'), 'launch',
                             'robot_launch.py')
    except Exception:  # epuck_ros2 not installed here: start_robot:=true cannot work
        return LaunchDescription(actions)
    actions.append(IncludeLaunchDescription(
        PythonLaunchDescriptionSource(robot), launch_arguments={'camera': 'true'}.items(),
        condition=IfCondition(arg('start_robot'))))
    return LaunchDescription(actions)
