# Benchmarks (bench/README.md).
#  uvms-bench-roundtrip      round-trip latency of a uvms/state sample through the dds/ layer
#  uvms-bench-roundtrip-raw  the same ping-pong straight on the Fast DDS 2.9 API, same QoS
#  uvms-bench-roundtrip-raw-cyclone  the same straight on the Cyclone DDS 0.10 C API
# bench/dds_roundtrip.sh runs them side by side with Cyclone's ddsperf ping/pong.

add_executable(uvms-bench-roundtrip dds_roundtrip.cpp)
target_link_libraries(uvms-bench-roundtrip PRIVATE uvms_dds uvms_msgs CLI11::CLI11
                                                   nlohmann_json::nlohmann_json Threads::Threads)
uvms_target_defaults(uvms-bench-roundtrip)

add_executable(uvms-bench-roundtrip-raw raw_fastdds_roundtrip.cpp)
target_include_directories(uvms-bench-roundtrip-raw PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(uvms-bench-roundtrip-raw PRIVATE uvms_msgs fastrtps fastcdr CLI11::CLI11
                                                       nlohmann_json::nlohmann_json
                                                       Threads::Threads)
uvms_target_defaults(uvms-bench-roundtrip-raw)

add_executable(uvms-bench-roundtrip-raw-cyclone raw_cyclone_roundtrip.cpp)
target_include_directories(uvms-bench-roundtrip-raw-cyclone PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(uvms-bench-roundtrip-raw-cyclone PRIVATE uvms_msgs uvms_msgs_cyclone
                                                               CLI11::CLI11
                                                               nlohmann_json::nlohmann_json
                                                               Threads::Threads)
uvms_target_defaults(uvms-bench-roundtrip-raw-cyclone)

# One plant step (RK4 with the composite-rigid-body mass matrix), allocations per step.
add_executable(uvms-bench-plant-step plant_step_bench.cpp)
target_compile_definitions(uvms-bench-plant-step PRIVATE UVMS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(uvms-bench-plant-step PRIVATE uvms_plant uvms_model_io benchmark::benchmark_main)
uvms_target_defaults(uvms-bench-plant-step)

# The control side (bench/README.md, "Control-side benchmarks"): control law, controller
# (reference + law), reference generator, NDO, one whole in-process harness step with its
# real-time factor; allocations per step.
add_executable(uvms-bench-control control_bench.cpp)
target_compile_definitions(uvms-bench-control PRIVATE UVMS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(uvms-bench-control PRIVATE uvms_sim uvms_controller uvms_observer
                                                 uvms_model_io uvms_config
                                                 benchmark::benchmark_main)
uvms_target_defaults(uvms-bench-control)

# The optimiser (bench/README_optimizer.md): one evaluation of the cost, wolf_pack with Table 4's
# full budget cold and warm across the 15 s disturbance step, the pagmo baselines side by side.
# bench/optimizer_scaling.sh measures solves per second with 1 and 2 instances (uvms-optimizer
# solve-bench).
if(TARGET uvms_optimizer_tools)
  add_executable(uvms-bench-optimizer optimizer_bench.cpp)
  target_compile_definitions(uvms-bench-optimizer PRIVATE UVMS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(uvms-bench-optimizer PRIVATE uvms_optimizer_tools benchmark::benchmark_main)
  uvms_target_defaults(uvms-bench-optimizer)
endif()
