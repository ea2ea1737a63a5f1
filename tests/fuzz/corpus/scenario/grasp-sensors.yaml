# The grasp with a measured state and actuator dynamics (DESIGN.md section 10.7): the
# trade-off scenario of the noise-aware optimiser. Everything else is deploy/scenarios/grasp.yaml.
#   build/release/bin/uvms-compose up deploy/scenarios/grasp-sensors.yaml
#   build/release/bin/uvms-sim --scenario deploy/scenarios/grasp-sensors.yaml   (no DDS)
#
# What changes against the ideal grasp, and why:
#  - sensors and actuators on, with their defaults (docs/sensors.md lists each value's source);
#  - vehicle gains and weights: with a 23 t heave inertia (added mass included) and 2 kN
#    thrusters, 2 mm of depth noise times the paper's p = 225 1/s^2 is 10 kN: no sensor-fed loop
#    can be that stiff. The vehicle starts at p = 1 1/s^2, v = 2 1/s with c_e = 1 (the default
#    c_e = 1000 makes the H-infinity gain about -1000 1/s^2 whatever the level factor); the arm
#    keeps the defaults;
#  - the sampled-loop bound allows poles down to 0.5 1/s (0.99 at 1 kHz means 10 1/s, far too
#    fast for the vehicle with these sensors);
#  - the observer's bandwidth at most 20 1/s (gains.lambda_max): the bandwidth rule takes the
#    largest value within its bounds, and at 100 1/s the arm's NDO rings with these sensors and
#    drives (ee RMS 342 mm with gains.lambda_max=100 against 6.44 mm, uvms-sim, seed 1);
#  - a strong disturbance period from 15 s to 22 s (four times the last step of grasp.yaml on
#    surge, sway and heave, 40 N m on every joint), then back to the 10 s values: the optimiser
#    should lower the gains while the estimate uses up the torque margin, and raise them after.
name: grasp-sensors
clock: lockstep
seed: 1
vehicle: 0
duration_s: 30

model:
  params_file: model/uvms_params.yaml

uncertainty:
  enabled: true
  fraction: 0.15

initial:
  position: [0, 0, 0]
  rpy_deg: [0, 0, 0]
  q_m_deg: [0, -45, -45, 0, 0, 0]

disturbance:
  enabled: true
  steps:
    - {t_s: 5,  value: [200, 200, 200, 50, 50, 50, 0, 0, 0, 0, 0, 0]}
    - {t_s: 10, value: [200, 200, 200, 50, 50, 50, 10, 10, 10, 10, 10, 10]}
    - {t_s: 15, value: [-800, 900, -400, -150, 90, 120, 40, 40, 40, 40, 40, 40]}
    - {t_s: 22, value: [200, 200, 200, 50, 50, 50, 10, 10, 10, 10, 10, 10]}

plant:
  dt_s: 0.001
  tau_max: [2000, 2000, 2000, 2000, 2000, 2000, 500, 500, 500, 500, 500, 500]

sensors:
  enabled: true           # depth, horizontal fix, AHRS, DVL, encoders: docs/sensors.md

actuators:
  enabled: true           # thrusters T = 0.05 s, joint drives 5 ms, rate limits: docs/sensors.md

hinf:
  weights: custom
  vehicle: {c_e: 1, c_de: 1, rho: 1}
  arm: {c_e: 1000, c_de: 1, rho: 1}

gains:
  p: [1, 1, 1, 1, 1, 1, 225, 225, 225, 225, 225, 225]
  v: [2, 2, 2, 2, 2, 2, 30, 30, 30, 30, 30, 30]
  lambda_max: 20

controller:
  law: proposed

optimizer:
  algorithm: wolf_pack
  instances: 1
  period_s: 0.1
  max_evals: 20000
  max_spectral_radius: 0.9995
  noise_band_sigmas: 3

recorder:
  plots: true

target:
  object_position: [-0.6, 1.2, 4.0]
  path_duration_s: 20

dds:
  vendor: cyclonedds        # or fastdds; a process entry's vendor: overrides it
  domain: 0
  profiles_file: qos/fastdds_profiles.xml
  participant_profile: uvms_participant
  liveness_timeout_s: 2.0

processes:
  - name: recorder
    command: uvms-recorder
  - name: plant
    command: uvms-plant
    ends_run: true
  - name: observer
    command: uvms-observer
  - name: controller
    command: uvms-controller
  - name: optimizer
    command: uvms-optimizer
    restart: on-failure
