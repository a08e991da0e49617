# Defaults of every sim_node parameter (shepherd_sim.ros_params: node settings, then the
# ScenarioConfig and WorldConfig fields of shepherd_sim.config and the camera.* fields of
# shepherd_sim.camera.CameraConfig, with their units). The key
# /**/sim_node matches a sim_node in any namespace.
# Scenario, world, camera, mode, engine, seed, clock_topic, sensing and recorder_lead take effect
# at the next
# reset_world;
# the other parameters at once. Regenerate with
#   python -c "from shepherd_sim import ros_params as p; print(p.params_yaml(node_key='/**/sim_node', comments=True), end='')"
/**/sim_node:
  ros__parameters:
    engine: fast  # physics engine of the world (read at reset)
    mode: lockstep  # lockstep: tick k advances when all m commands for tick k arrived (or the missing robots are lost); realtime: a wall timer steps with the latest commands (read at reset)
    seed: 0  # seed of the trial built at start-up (reset_world sets it)
    timeout: 0.5  # lockstep: after this wall-clock time without all commands of a tick the sim warns and keeps waiting; a lost shepherd is waited for this long only [s]
    lost_after: 15.0  # lockstep: a shepherd without a command for this long is declared lost; only then on_missing applies and a missed deadline is counted [s]
    on_missing: hold  # a lost shepherd: hold = reuse its last command, stop = zero wheel speeds
    real_time_factor: 1.0  # realtime: simulated seconds per wall-clock second
    autostart: false  # run the trial to its end on start-up and after every reset, once all controllers are discovered
    discovery_timeout: 10.0  # at the start of a trial, wait this long at most for every controller to be connected [s]
    recorder_lead: 10  # lockstep: hold the next tick while a recorder (shepherd record) is more than this many ticks behind on one of the trial's per-tick topics; 0 = never wait (read at reset) [ticks]
    publish_every: 10  # period of the heavy visualisation topics (shepherds/poses, sheep/poses, markers) [ticks]
    frame_id: world  # frame of poses and markers
    clock_topic: /clock  # topic of the simulated clock; '' = do not publish (read at reset)
    sensing: direct  # direct: publish each shepherd's line_of_sight reading; camera: publish its camera/image_raw image instead (read at reset)
    n_shepherds: 10  # m, number of shepherds (m + n robots must fit the start disc)
    n_sheep: 20  # n, number of sheep
    sensor_states: 4  # sensor model: 4 (Eq. 1) or 6 with goal sensor (Eq. 8)
    duration: 1500.0  # trial length [s]
    start_radius: 2.0  # radius of the start disc [m]
    start_distance: 4.0  # distance of the start disc centre from the goal [m]
    start_bearing: 0.0  # direction of the start disc centre seen from the goal [rad]
    goal_x: 0.0  # goal centre x at t = 0 [m]
    goal_y: 0.0  # goal centre y at t = 0 [m]
    goal_radius: 0.222  # radius of the goal object [m]
    goal_region_radius: 1.0  # success region radius [m]
    sensor_noise: 0.0  # false-negative probability p (Noise Analysis)
    sensor_noise_on: all  # which readings p applies to
    goal_motion: static  # goal path (dynamic goal of the supplementary material)
    goal_speed: 0.0  # speed of the goal along its path [m/s]
    goal_heading: 0.0  # direction of a line path [rad]
    goal_path_radius: 1.0  # radius of a circle path (centre: goal at t = 0 minus this radius along x) [m]
    world:
      dt: 0.01  # physics step [s]
      control_period: 0.1  # control period (integer multiple of dt) [s]
      robot_radius: 0.037  # radius r of every robot [m]
      axle: 0.052  # distance between the wheels [m]
      shepherd_max_speed: 0.128  # shepherd wheel speed at |v| = 1 [m/s]
      sheep_max_speed: 0.064  # sheep wheel speed limit [m/s]
      wheel_noise: 0.05  # uniform wheel noise: v * (1 + U(-a, a))
      wheel_noise_model: per_control  # when wheel noise is drawn: once per control period (Enki World::step with physics oversampling) or every physics step
      integrator: midpoint  # heading used to move over a step: mid-step (Enki) or start of step (Euler)
      collisions: enki  # robot-robot contacts: Enki position projection or none
      collision_iterations: 1  # projection passes per physics step
      goal_solid: false  # robots collide with the goal object
      sensor_half_angle: 0.1  # half-width of the line-of-sight cone; 0 = a ray [rad]
      sensor_origin: front  # where the line of sight starts on the robot
      sensor_depth: centre  # which hit is "first": nearest centre (Enki) or surface
      sheep_turn_sign: -1.0  # -1: sheep turn towards the force, as in Ferrante's MDMC (Eq. 4 with fy to the right); +1: Eq. 4 with fy to the left
      sheep_force_unit: 0.01  # length unit of distances in Eq. 3 [m]
      sheep_k1: 2.0  # linear gain K1 (Eq. 4) [(cm/s)/force]
      sheep_k2: 1.3  # angular gain K2 (Eq. 4) [(cm/s)/force]
      sheep_u: 0.02  # constant forward speed u (Eq. 4) [m/s]
      c_shepherd: 450.0  # repulsion c_k of a shepherd (Eq. 3) [force*unit^2]
      c_sheep: 100.0  # repulsion c_k of a sheep (Eq. 3) [force*unit^2]
      sheep_shepherd_range: 0.5  # sheep ignore shepherds beyond this range (.inf = none) [m]
      sheep_sheep_range: 0.1  # sheep ignore other sheep beyond this range (.inf = none) [m]
      sheep_fear_overrides: true  # a shepherd within sheep_shepherd_range makes a sheep ignore other sheep
      sheep_occlusion: false  # sheep perceive only agents not hidden behind others
      sheep_min_speed: -.inf  # lower clip of the sheep forward speed (0 = never reverse) [m/s]
      enki_sensing: camera  # engine enki: Enki's camera or our line-of-sight code on its poses (camera / geometry)
      enki_wheel_noise: enki  # engine enki: Enki's own wheel noise every physics step, or ours (enki / model)
    camera:
      width: 15  # pixels per image row [px]
      fov: 0.0  # horizontal field of view; 0 = width * 2 * world.sensor_half_angle (one pixel per sensor cone) [rad]
      rows: 1  # image rows showing the scene [px]
      goal_rows: 1  # image rows on top showing only the goal (goal detector) [px]
      origin_offset: -1.0  # camera position ahead of the robot centre; < 0 = where world.sensor_origin puts the sensor [m]
      encoding: rgb8  # pixel encoding of the images
      background_color: '#808080'  # colour of empty pixels (#rrggbb)
      sheep_color: '#d62828'  # colour of sheep (#rrggbb)
      shepherd_color: '#2ca02c'  # colour of shepherds (#rrggbb)
      goal_color: '#1f4fe0'  # colour of the goal (#rrggbb)
