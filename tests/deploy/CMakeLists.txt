add_executable(compose_test compose_test.cpp)
target_link_libraries(compose_test PRIVATE uvms_test_support nlohmann_json::nlohmann_json
                                           GTest::gtest_main)
uvms_target_defaults(compose_test)
add_dependencies(compose_test uvms-compose uvms-test-node uvms-topic)
gtest_discover_tests(compose_test PROPERTIES LABELS "integration" TIMEOUT 120)

# A hostile participant for the input-safety tests (rogue_test): a program of its own.
add_executable(uvms-rogue rogue.cpp)
target_link_libraries(uvms-rogue PRIVATE uvms_dds CLI11::CLI11)
uvms_target_defaults(uvms-rogue)

add_executable(rogue_test rogue_test.cpp)
target_link_libraries(rogue_test PRIVATE uvms_config uvms_test_support nlohmann_json::nlohmann_json
                                         GTest::gtest_main)
uvms_target_defaults(rogue_test)
add_dependencies(rogue_test uvms-rogue uvms-compose uvms-plant uvms-observer uvms-controller
                 uvms-optimizer uvms-recorder)
# Realtime runs judge wall-clock behaviour: not alongside CPU-heavy tests.
gtest_discover_tests(rogue_test PROPERTIES LABELS "integration" TIMEOUT 600 RUN_SERIAL TRUE)
gtest_discover_tests(rogue_test TEST_PREFIX "fastdds."
                     PROPERTIES LABELS "integration" TIMEOUT 600 RUN_SERIAL TRUE
                                ENVIRONMENT "UVMS_DDS_VENDOR=fastdds")

add_executable(closed_loop_test closed_loop_test.cpp)
target_link_libraries(closed_loop_test PRIVATE uvms_sim uvms_dds uvms_config uvms_test_support
                                               nlohmann_json::nlohmann_json GTest::gtest_main)
uvms_target_defaults(closed_loop_test)
add_dependencies(closed_loop_test uvms-compose uvms-plant uvms-observer uvms-controller uvms-optimizer)
gtest_discover_tests(closed_loop_test PROPERTIES LABELS "integration" TIMEOUT 600)

add_executable(gains_test gains_test.cpp)
target_link_libraries(gains_test PRIVATE uvms_controller uvms_dds uvms_config uvms_test_support
                                         nlohmann_json::nlohmann_json GTest::gtest_main)
uvms_target_defaults(gains_test)
add_dependencies(gains_test uvms-compose uvms-plant uvms-observer uvms-controller uvms-optimizer)
gtest_discover_tests(gains_test PROPERTIES LABELS "integration" TIMEOUT 300)

add_executable(faults_test faults_test.cpp)
target_link_libraries(faults_test PRIVATE uvms_dds uvms_bag uvms_config uvms_test_support
                                          nlohmann_json::nlohmann_json GTest::gtest_main)
uvms_target_defaults(faults_test)
add_dependencies(faults_test uvms-compose uvms-plant uvms-observer uvms-controller uvms-optimizer
                 uvms-recorder)
# Realtime fault runs judge wall-clock behaviour: not alongside CPU-heavy tests.
gtest_discover_tests(faults_test PROPERTIES LABELS "integration" TIMEOUT 600 RUN_SERIAL TRUE)
# ... and again with the whole graph on Fast DDS (the default vendor is Cyclone DDS).
gtest_discover_tests(faults_test TEST_PREFIX "fastdds."
                     PROPERTIES LABELS "integration" TIMEOUT 600 RUN_SERIAL TRUE
                                ENVIRONMENT "UVMS_DDS_VENDOR=fastdds")

add_executable(recording_test recording_test.cpp)
target_link_libraries(recording_test PRIVATE uvms_bag uvms_dds uvms_config uvms_test_support
                                             nlohmann_json::nlohmann_json GTest::gtest_main)
uvms_target_defaults(recording_test)
add_dependencies(recording_test uvms-compose uvms-plant uvms-observer uvms-controller
                 uvms-optimizer uvms-recorder)
if(TARGET uvms-bag)
  add_dependencies(recording_test uvms-bag)
endif()
# Realtime recording judges wall-clock behaviour: not alongside CPU-heavy tests.
gtest_discover_tests(recording_test PROPERTIES LABELS "integration" TIMEOUT 600 RUN_SERIAL TRUE)
gtest_discover_tests(recording_test TEST_PREFIX "fastdds."
                     PROPERTIES LABELS "integration" TIMEOUT 600 RUN_SERIAL TRUE
                                ENVIRONMENT "UVMS_DDS_VENDOR=fastdds")

add_executable(study_test study_test.cpp)
target_link_libraries(study_test PRIVATE uvms_test_support nlohmann_json::nlohmann_json GTest::gtest_main)
uvms_target_defaults(study_test)
add_dependencies(study_test uvms-compose uvms-plant uvms-observer uvms-controller uvms-optimizer
                 uvms-recorder)
if(TARGET uvms-bag)
  add_dependencies(study_test uvms-bag)
endif()
gtest_discover_tests(study_test PROPERTIES LABELS "integration" TIMEOUT 600)

# A run across two hosts: network namespaces made by the test (root; skipped without).
add_executable(multihost_test multihost_test.cpp)
target_link_libraries(multihost_test PRIVATE uvms_config uvms_test_support
                                             nlohmann_json::nlohmann_json GTest::gtest_main)
uvms_target_defaults(multihost_test)
add_dependencies(multihost_test uvms-compose uvms-plant uvms-observer uvms-controller
                 uvms-optimizer uvms-recorder)
gtest_discover_tests(multihost_test PROPERTIES LABELS "integration" TIMEOUT 600)
gtest_discover_tests(multihost_test TEST_PREFIX "fastdds."
                     PROPERTIES LABELS "integration" TIMEOUT 600
                                ENVIRONMENT "UVMS_DDS_VENDOR=fastdds")

# Fleets: each vehicle of a lockstep fleet against its run alone.
add_executable(fleet_test fleet_test.cpp)
target_link_libraries(fleet_test PRIVATE uvms_config uvms_test_support nlohmann_json::nlohmann_json
                                         GTest::gtest_main)
uvms_target_defaults(fleet_test)
add_dependencies(fleet_test uvms-compose uvms-plant uvms-observer uvms-controller uvms-optimizer
                 uvms-recorder)
# Four vehicles' real-time nodes (SCHED_FIFO) and the pool fill both cores: not alongside
# CPU-heavy tests (beside one, a controller's health heartbeats came late enough for its plant
# to count it gone and degrade).
gtest_discover_tests(fleet_test PROPERTIES LABELS "integration" TIMEOUT 600 RUN_SERIAL TRUE)
