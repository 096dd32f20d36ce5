# The demo robot (SPEC §21): plugins sim, localization, navigator and agent. See docs/demo.md.
#
# Interfaces (type::id, writer):
#   MotorInterface::Motor             sim         base state, odometry; takes TransRot & co.
#   Laser360Interface::Laser          sim         360 beams, 1° apart, counter-clockwise
#   Position3DInterface::Odometry     sim         odometry pose, frame odom
#   Position3DInterface::SimPose      sim         ground-truth pose, frame map
#   SwitchInterface::Bumper           sim         enabled while touching an obstacle
#   Position3DInterface::Pose         localization  estimated pose, frame map
#   NavigatorInterface::Navigator     navigator   goals, status (final, error_code, dest_*)
#   NavPathInterface::NavPath         navigator   planned path, nodes "x,y" in frame map
#   SwitchInterface::Agent            agent       enabled while the agent patrols

demo:
  # The world: a bundled map name (office) or a path to a map YAML file
  # (format in docs/demo.md). The sim, localization, navigator and web view all read it.
  map: office

  sim:
    # How simulated time advances: auto = in fixed steps when the main loop runs with the
    # inline executor and desired_loop_time 0, else in real time; real; step
    time_mode: auto

    # Simulated seconds per wall-clock second in real-time mode (may change at run time)
    real_time_factor: 1.0

    # Simulated seconds per main loop iteration in step mode
    step: 0.05

    # Seed of the laser noise generator
    seed: 1

    # Start pose "x,y,ori" in the map frame; empty = the map's start pose
    start_pose: ""

    # Radius of the robot's disc; metres
    robot_radius: 0.22

    # Speed limits of the base; m/s and rad/s
    max_velocity: 1.0
    max_rotation: 2.5

    # Acceleration limits; m/s^2 (deceleration: when slowing down) and rad/s^2
    acceleration: 1.0
    deceleration: 2.5
    rot_acceleration: 4.0

    # The base stops when no motion command came for this long, 0 = never; seconds of
    # simulated time
    command_timeout: 1.0

    laser:
      # Range of the laser; beams without a return within it read 0.0; metres
      max_range: 8.0

      # Standard deviation of the range noise; metres
      noise: 0.01

      # Frame name written to Laser360Interface::Laser (its pose on the robot: the static
      # transform /fawkes/tf/static/laser below)
      frame: laser

  localization:
    # Odometry noise: standard deviation per metre driven and per radian turned
    noise: 0.05

    # Seed of the odometry noise generator
    seed: 2

    # Correct the pose by matching laser scans against the map
    scan_matching: true

    # Match every n-th iteration (1 = every iteration)
    match_every: 1

    # Laser beams used per match (spread evenly over the 360)
    beams: 90

    # Cell size of the map's distance field used for matching; metres
    resolution: 0.05

    # Initial pose "x,y,ori"; empty = /demo/sim/start_pose, else the map's start pose
    initial_pose: ""

  navigator:
    # Radius of the robot the planner and the obstacle avoidance assume; metres
    robot_radius: 0.25

    # Cell size of the planning grid; metres
    resolution: 0.1

    # Cells closer than this to an obstacle cost extra (keeps paths off the walls); metres
    inflation: 0.7

    # Default speed limits (SetMaxVelocityMessage / SetMaxRotationMessage change them);
    # m/s and rad/s
    max_velocity: 0.8
    max_rotation: 1.5

    # Default clearance kept from laser end points (SetSecurityDistanceMessage); metres
    security_distance: 0.08

    # Default goal tolerances (the *WithTolerance messages override them); metres, radians
    translation_tolerance: 0.15
    orientation_tolerance: 0.1

    # Distance of the look-ahead point on the path; metres
    lookahead: 0.6

    # Seconds without getting closer to the goal before re-planning around what the laser
    # sees
    stuck_time: 5.0

    # Seconds of no admissible forward motion (an obstacle ahead) before re-planning
    blocked_time: 1.5

    # Re-plans without progress before a goal fails with ERROR_OBSTRUCTION
    max_replans: 3

    # Frame of CartesianGoto(WithTolerance) goals: map, or robot (relative to the robot,
    # as the interface's comment says)
    goto_frame: map

  agent:
    # Patrol waypoints: "x,y" or "x,y,ori" in the map frame, or place names of the map
    waypoints: [kitchen, workshop, office_south, meeting_room, lab, office_north]

    # Start over after the last waypoint
    loop: true

    # Pause at each waypoint; seconds
    dwell: 1.0

    # After another command took over the navigator, resume the patrol this long after it
    # ended; seconds
    resume_after: 10.0

    # Patrol from the start (SwitchInterface::Agent enables and disables it at run time)
    enabled: true

# The demo's frames (docs/tf.md): map -> odom (localization), odom -> base_link (sim
# odometry), and the laser's mount on the robot, published by the static_transforms plugin.
fawkes:
  tf:
    static:
      laser:
        frame: base_link
        child_frame: laser
        # At the robot's centre, 0.3 m above the floor (the sim ray-casts from the centre)
        translation: [0.0, 0.0, 0.3]
        rotation: [0.0, 0.0, 0.0, 1.0]
