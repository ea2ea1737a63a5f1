add_executable(lockstep_test lockstep_test.cpp)
target_link_libraries(lockstep_test PRIVATE uvms_lockstep uvms_model_io uvms_test_support
                                            GTest::gtest_main)
uvms_target_defaults(lockstep_test)
gtest_discover_tests(lockstep_test PROPERTIES LABELS "unit" TIMEOUT 300)
