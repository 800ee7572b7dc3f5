# Parameters of the rotor node (ros2 run bearingless_ros rotor_node --ros-args --params-file <this file>).
# Every parameter is documented with its unit and range in docs/ros.md and in its descriptor
# (ros2 param describe /rotor_node <name>).
rotor_node:
  ros__parameters:
    config_file: ""              # empty: the shipped config/bo105_bmr.yaml (config/bo105_rotor.yaml: 4 blades)
    time_step: 3.92e-4           # s (1 degree of azimuth at 425 RPM)
    publish_rate: 100.0          # Hz of simulated time: the state topics (poses, clevis and hub wrenches)
    detail_rate: 10.0            # Hz of simulated time: section loads, dampers, pitch links, aero, swashplate
    diagnostics_rate: 2.0        # Hz of simulated time
    markers_rate: 10.0           # Hz of simulated time
    pacing: 1.0                  # simulated s per wall s; 0 = as fast as possible
    # blades: [0, 1]             # a node of a rotor split over processes steps these (default: every blade)
    start_time: 0.0              # s since 1970 that is simulated time 0; 0 = the node's own start
    publish_clock: false         # true: act as the time source (/clock)
    duration: 0.0                # s of simulated time; 0 = until shut down
    record_path: ""              # MCAP file; empty = no recording
    record_split: false          # true: after a recorder fault (disk full, ...) go on into <name>_<k>.mcap
    record_max_bytes: 0          # split the recording into files of at most this many bytes; 0 = no limit
    record_max_duration: 0.0     # ... of at most this much recorded time (s); 0 = no limit
    qos_depth: 10                # history depth of every publisher
    input_queue_depth: 1000      # history depth of the input subscriptions (drained every batch)
    input_budget: 0.5            # behind the pacing in a flood: share of the time spent taking inputs
    initial_rotor_speed: 0.0     # rad/s of the initial steady state
    rotor_speed_command: -1.0    # rad/s; -1 = spin up to the model's nominal speed
    rotor_acceleration: 0.0      # rad/s^2 peak of speed ramps; 0 = from the model's spin_up_time
    max_rotor_speed: 0.0         # rad/s; 0 = 1.5 x nominal
    max_load_force: 1.0e5        # N
    max_load_moment: 1.0e5       # N m
    max_bulk_loads: 10000        # most points (loads) accepted in one loads cloud
    max_pitch: 0.35              # rad: largest |theta0|, |theta1c|, |theta1s| on swashplate
    pitch_rate: 1.0              # rad/s: peak rate of the pitch ramps towards a swashplate command
    max_hub_velocity: 100.0      # m/s: largest |linear velocity| on hub/twist (rotor_shaft frame)
    max_body_rate: 2.0           # rad/s: largest |angular velocity| on hub/twist
    max_hub_acceleration: 100.0  # m/s^2: largest |linear acceleration| on hub/accel
    max_body_acceleration: 50.0  # rad/s^2: largest |angular acceleration| on hub/accel
    max_airload_force: 1.0e5     # N/m: largest |f| at any point of an airload cloud
    max_airload_moment: 1.0e5    # N m/m: largest |m| at any point of an airload cloud
    max_airload_points: 10000    # most points accepted in one airload cloud
    inflow_interval: 0           # steps between rotor-inflow updates (inflow_coupling: rotor); 0 = the model's
    initial_state: rest          # rest | trim: start trimmed in steady flight (trim_* parameters, docs/ros.md)
    trim_thrust_coefficient: 0.0 # initial_state trim: C_T target (or trim_thrust, N)
    trim_advance_ratio: 0.0      # initial_state trim: advance ratio of the flight
    rho_inf: 0.5
    newton_tolerance: 1.0e-6
    convergence: predicted       # checked | predicted
