# uvms_lockstep: the step protocol shared by the in-process harness and the nodes (DESIGN.md
# section 10.3): the step and gains schedule, the gains book and its selection rule, the
# estimate k-1 rule, the degraded policy, the safe command, the optimiser's snapshots and
# migration. Pure library: no DDS, no clock.
add_library(uvms_lockstep STATIC gains.cpp protocol.cpp snapshot.cpp)
target_include_directories(uvms_lockstep PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(uvms_lockstep PUBLIC uvms_optimizer uvms_controller uvms_observer uvms_plant
                      uvms_config)
uvms_target_defaults(uvms_lockstep)
