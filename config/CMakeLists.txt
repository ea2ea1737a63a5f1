# uvms_config: scenario schema, strict YAML reader/writer, --set overrides,
# common node options and metrics JSON helpers.
add_library(uvms_config STATIC
  defaults_printer.cpp
  fleet.cpp
  loader.cpp
  metrics.cpp
  network.cpp
  node_cli.cpp
  overrides.cpp
  scenario.cpp
  study.cpp
  schema.cpp
  yaml_reader.cpp
)
# Includes are spelled "config/scenario.hpp", so export the project root.
target_include_directories(uvms_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(uvms_config PUBLIC yaml-cpp nlohmann_json::nlohmann_json CLI11::CLI11)
target_compile_features(uvms_config PUBLIC cxx_std_20)

if(DEFINED UVMS_DATA_SUBDIR)
  set(_uvms_data_subdir ${UVMS_DATA_SUBDIR})
else()
  set(_uvms_data_subdir share/uvms)
endif()
target_compile_definitions(uvms_config PRIVATE
  UVMS_INSTALLED_DATA_DIR="${CMAKE_INSTALL_PREFIX}/${_uvms_data_subdir}")
uvms_target_defaults(uvms_config)
