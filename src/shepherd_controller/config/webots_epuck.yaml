# line_of_sight_node on Webots' e-puck (webots_ros2_epuck): camera 52 x 39 px over 0.84 rad
# (E-puck.proto defaults), bgra8 on /camera/image_raw. The robots' colours are their
# `camera` material colours in the world file (docs/HARDWARE.md).
/**:
  ros__parameters:
    fov: 0.84
    cone_half_angle: 0.1
    cone_centre: 0.0
    scene_rows: [0.4, 0.65]
    goal_rows: [0.0, 0.35]
    sensor_states: 4
    min_pixels: 3               # the cone is about 12 columns wide
    sheep_hsv: [340.0, 20.0, 0.5, 1.0, 0.25, 1.0]
    shepherd_hsv: [90.0, 150.0, 0.4, 1.0, 0.25, 1.0]
    goal_hsv: [200.0, 250.0, 0.5, 1.0, 0.25, 1.0]
    control_period: 0.1
    watchdog: 0.5
    image_reliability: best_effort
