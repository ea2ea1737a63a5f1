include(GoogleTest)

add_executable(config_test
  defaults_test.cpp
  loader_test.cpp
  metrics_test.cpp
  node_cli_test.cpp
  overrides_test.cpp
  schema_test.cpp
  study_test.cpp
  writer_test.cpp
)
target_link_libraries(config_test PRIVATE uvms_config GTest::gtest_main)
target_compile_definitions(config_test PRIVATE UVMS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
uvms_target_defaults(config_test)
gtest_discover_tests(config_test)
