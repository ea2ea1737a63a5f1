include(GoogleTest)

# Shared helpers: private DDS domains, child processes, field fill/compare.
add_library(uvms_test_support STATIC support/test_support.cpp support/malloc_counter.cpp)
target_include_directories(uvms_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(uvms_test_support PRIVATE
  UVMS_TEST_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
  UVMS_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(uvms_test_support PUBLIC uvms_msgs)
uvms_target_defaults(uvms_test_support)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/config/CMakeLists.txt)
  add_subdirectory(config)
endif()
add_subdirectory(model)
add_subdirectory(observer)
add_subdirectory(controller)
add_subdirectory(dds)
add_subdirectory(node)
add_subdirectory(plant)
add_subdirectory(optimizer)
add_subdirectory(lockstep)
add_subdirectory(sim)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/recorder/CMakeLists.txt)
  add_subdirectory(recorder)
endif()

add_executable(uvms-test-node support/test_node.cpp)
target_link_libraries(uvms-test-node PRIVATE uvms_node)
uvms_target_defaults(uvms-test-node)
add_subdirectory(deploy)
add_subdirectory(fuzz)
