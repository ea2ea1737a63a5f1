# uvms-bag: info, export and diff over recordings built in-process, bad input through the
# built executable, and play to a reader on a private domain.
if(TARGET uvms_bag_tools)
  add_executable(bag_test bag_test.cpp)
  target_link_libraries(bag_test PRIVATE uvms_bag_tools uvms_test_support
                                         nlohmann_json::nlohmann_json GTest::gtest_main)
  uvms_target_defaults(bag_test)
  add_dependencies(bag_test uvms-bag)
  # BagLibrary.* runs in-process; the others start uvms-bag (and DDS) as child processes.
  gtest_discover_tests(bag_test TEST_FILTER "BagLibrary.*" PROPERTIES TIMEOUT 300)
  gtest_discover_tests(bag_test TEST_FILTER "BagCli.*:BagPlay.*:-BagPlay.RateOne*"
                       PROPERTIES LABELS "integration" TIMEOUT 300)
  # The --rate 1 timing test judges wall-clock behaviour: not alongside CPU-heavy tests.
  gtest_discover_tests(bag_test TEST_FILTER "BagPlay.RateOne*"
                       PROPERTIES LABELS "integration" TIMEOUT 300 RUN_SERIAL TRUE)
endif()

# recorder/plots.py's self-test on a synthetic export (no C++ tools; Debian's python3 with
# numpy and matplotlib, which deploy/setup installs).
add_test(NAME Plots.SelfTestOnASyntheticExport
         COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/recorder/plots_test.py)
set_tests_properties(Plots.SelfTestOnASyntheticExport PROPERTIES LABELS "unit" TIMEOUT 300)
