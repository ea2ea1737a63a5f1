# uvms_bag: the recording file (SQLite; pure library, no DDS types) - recorder/bag.hpp.
# uvms-recorder: every project topic into DIR/run.db.  uvms-bag: info, play, export, diff, plot.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)

add_library(uvms_bag STATIC bag.cpp)
target_include_directories(uvms_bag PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(uvms_bag PUBLIC PkgConfig::SQLITE3)
uvms_target_defaults(uvms_bag)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/recorder_node.cpp)
  add_executable(uvms-recorder recorder_node.cpp)
  target_link_libraries(uvms-recorder PRIVATE uvms_bag uvms_node uvms_dds uvms_msgs)
  uvms_target_defaults(uvms-recorder)
  install(TARGETS uvms-recorder RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bag_main.cpp)
  # uvms_bag_tools: the subcommands as functions (bag_tools.hpp), shared with tests/recorder.
  add_library(uvms_bag_tools STATIC bag_tools.cpp)
  target_link_libraries(uvms_bag_tools PUBLIC uvms_bag uvms_dds uvms_msgs
                                              PRIVATE nlohmann_json::nlohmann_json)
  target_compile_definitions(uvms_bag_tools PRIVATE UVMS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  uvms_target_defaults(uvms_bag_tools)
  add_executable(uvms-bag bag_main.cpp)
  target_link_libraries(uvms-bag PRIVATE uvms_bag_tools uvms_bag uvms_dds uvms_msgs CLI11::CLI11
                                         nlohmann_json::nlohmann_json)
  target_compile_definitions(uvms-bag PRIVATE UVMS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  uvms_target_defaults(uvms-bag)
  install(TARGETS uvms-bag RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/plots.py)
  install(FILES plots.py DESTINATION ${UVMS_DATA_SUBDIR})
endif()
