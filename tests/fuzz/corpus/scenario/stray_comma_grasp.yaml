# The paper's Case 3 set-up (DESIGN.md section 8): the vehicle at (0, 0, 0), the arm at
# q_m = [0, -45, -45, 0, 0, 0] deg, the object at (-0.6, 1.2, 4) e are ours
  enabled: true
  steps:
    - {t_s: 5,  value: [200, 200, 200, 50, 50, 50, 0, 0, 0, 0, 0, 0]}
, 10, 10]}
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
  vendor: cyclonedds        # or fastdds; a process entry's vendor: overrides it
  domain: 0                 # tests use 100..199 and the benchmarks 200..230
  profiles_file: qos/fastdds_profiles.xml
  participant_profile: uvms_participant
  liveness_thmeout_s: 2.0

# What uvms-compose starts, in this order. The optimiser entry is started optimizer.instances
# times (optimizer, optimizer-1, ...), each pinned to one core. The recorder comes first so
# that it hears every sample from state 0 on.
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
    restart: on-failure     # a crashed optimiser comes back; the controller keeps its gains meanwhile
