# The grasp of deploy/scenarios/grasp.yaml on a mixed-vendor graph (DESIGN.md section 10.4):
# plant and recorder on Cyclone DDS, observer, controller and optimiser on Fast DDS, on one
# domain. In lockstep its figures equal grasp.yaml's to the last bit (tests/deploy/
# closed_loop_test.cpp checks it against the in-process harness).
#   build/release/bin/uvms-compose up deploy/scenarios/grasp-mixed.yaml
#
# Keys left out take their defaults; `uvms-compose defaults` lists every key with unit,
# default and range, and each run's scenario.resolved.yaml holds the complete file.
name: grasp-mixed
clock: lockstep
seed: 1
vehicle: 0
duration_s: 30

model:
  params_file: model/uvms_params.yaml   # true parameters, every value with its source

uncertainty:            # the nominal model of controller, observer and optimiser
  enabled: true
  fraction: 0.15        # paper: 15 %; each parameter group x (1 +/- 0.15), seeded signs
  seed: 0               # 0: from the scenario seed; uvms-compose writes the drawn factors

initial:
  position: [0, 0, 0]
  rpy_deg: [0, 0, 0]
  q_m_deg: [0, -45, -45, 0, 0, 0]

disturbance:            # the paper's Fig. 6 shows steps without values: these are ours
  enabled: true
  steps:
    - {t_s: 5,  value: [200, 200, 200, 50, 50, 50, 0, 0, 0, 0, 0, 0]}
    - {t_s: 10, value: [200, 200, 200, 50, 50, 50, 10, 10, 10, 10, 10, 10]}
    - {t_s: 15, value: [-200, 150, -100, -50, 30, 40, 10, 10, 10, 10, 10, 10]}
  current: [0, 0, 0]

plant:
  dt_s: 0.001
  tau_max: [2000, 2000, 2000, 2000, 2000, 2000, 500, 500, 500, 500, 500, 500]   # eq. 39

controller:
  law: proposed             # proposed | ctc_ndo | ctc_hinf | ctc | smc | pid | hinf_kleinman

optimizer:                # DESIGN.md section 7; `uvms-compose defaults` lists every key
  algorithm: wolf_pack      # the paper's algorithm (Table 4); gwo | pso | ga | aco | kleinman | reference
  instances: 1              # optimiser processes (islands, one core each); 0 = fixed default gains
  period_s: 0.1             # lockstep: one solve per 0.1 s of simulated time
  max_evals: 20000          # evaluations per solve (lockstep budget; never wall time)

recorder:
  plots: true               # uvms-compose renders RUN_DIR/plots/ from RUN_DIR/run.db at the end

target:
  object_position: [-0.6, 1.2, 4.0]
  path_duration_s: 20

dds:
  vendor: cyclonedds        # the graph's default; the entries below name theirs
  domain: 0                 # tests use 100..199 and the benchmarks 200..230
  profiles_file: qos/fastdds_profiles.xml
  participant_profile: uvms_participant
  liveness_timeout_s: 2.0

# What uvms-compose starts, in this order. The optimiser entry is started optimizer.instances
# times (optimizer, optimizer-1, ...), each pinned to one core. The recorder comes first so
# that it hears every sample from state 0 on.
processes:
  - name: recorder
    command: uvms-recorder
    vendor: cyclonedds
  - name: plant
    command: uvms-plant
    vendor: cyclonedds
    ends_run: true
  - name: observer
    command: uvms-observer
    vendor: fastdds
  - name: controller
    command: uvms-controller
    vendor: fastdds
  - name: optimizer
    command: uvms-optimizer
    vendor: fastdds
    restart: on-failure     # a crashed optimiser comes back; the controller keeps its gains meanwhile
