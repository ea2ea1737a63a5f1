# uvms_sim: the in-process lockstep harness (plant + observer + reference + law, no DDS), also
# the public simulation API; uvms-sim runs a scenario with it.
add_library(uvms_sim STATIC simulation.cpp)
target_include_directories(uvms_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(uvms_sim PUBLIC uvms_lockstep uvms_plant uvms_observer uvms_controller uvms_optimizer uvms_model_io)
uvms_target_defaults(uvms_sim)

add_executable(uvms-sim sim_main.cpp)
target_link_libraries(uvms-sim PRIVATE uvms_sim uvms_config CLI11::CLI11 nlohmann_json::nlohmann_json)
uvms_target_defaults(uvms-sim)
install(TARGETS uvms-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
