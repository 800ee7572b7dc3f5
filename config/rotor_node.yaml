# Parameters of the rotor node (ros2 run bearingless_ros rotor_node --ros-args --params-file <this file>).
# Every parameter is documented with its unit and range in docs/ros.md and in its descriptor
# (ros2 param describe /rotor_node <name>).
rotor_node:
  ros__parameters:
    config_file: ""              # empty: the shipped config/bo105_bmr.yaml (config/bo105_rotor.yaml: 4 blades)
    time_step: 3.92e-4           # s (1 degree of azimuth at 425 RPM)
    publish_rate: 100.0          # Hz of simulated time
    diagnostics_rate: 2.0        # Hz of simulated time
    markers_rate: 10.0           # Hz of simulated time
    pacing: 1.0                  # simulated s per wall s; 0 = as fast as possible
    publish_clock: false         # true: act as the time source (/clock)
    duration: 0.0                # s of simulated time; 0 = until shut down
    record_path: ""              # MCAP file; empty = no recording
    qos_depth: 10                # history depth of every publisher
    input_queue_depth: 1000      # history depth of the load / rotor_speed subscriptions (drained every batch)
    initial_rotor_speed: 0.0     # rad/s of the initial steady state
    rotor_speed_command: -1.0    # rad/s; -1 = spin up to the model's nominal speed
    rotor_acceleration: 0.0      # rad/s^2 peak of speed ramps; 0 = from the model's spin_up_time
    max_rotor_speed: 0.0         # rad/s; 0 = 1.5 x nominal
    max_load_force: 1.0e5        # N
    max_load_moment: 1.0e5       # N m
    rho_inf: 0.5
    newton_tolerance: 1.0e-6
    convergence: predicted       # checked | predicted
