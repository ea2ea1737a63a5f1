# uvms_optimizer: the evaluation function of DESIGN.md section 7 and the algorithms on it
# (pure library: Eigen, the model, the controller's and observer's libraries, pagmo2; no DDS).
set(_sources)
foreach(f evaluation.cpp wolf_pack.cpp pagmo_algorithms.cpp kleinman.cpp reference_solver.cpp
          algorithms.cpp solver.cpp selection.cpp)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${f})
    list(APPEND _sources ${f})
  endif()
endforeach()
if(_sources)
  add_library(uvms_optimizer STATIC ${_sources})
  target_include_directories(uvms_optimizer PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(uvms_optimizer PUBLIC uvms_controller uvms_observer uvms_plant uvms_model uvms_config
                        Eigen3::Eigen Pagmo::pagmo)
  uvms_target_defaults(uvms_optimizer)
endif()

# Tools on the in-process harness: `uvms-optimizer compare` (Case 2) and the solve benchmark.
if(TARGET uvms_optimizer AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/compare.cpp)
  add_library(uvms_optimizer_tools STATIC compare.cpp)
  target_include_directories(uvms_optimizer_tools PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(uvms_optimizer_tools PUBLIC uvms_optimizer uvms_sim uvms_model_io
                        nlohmann_json::nlohmann_json)
  target_compile_definitions(uvms_optimizer_tools PRIVATE
    UVMS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  uvms_target_defaults(uvms_optimizer_tools)
endif()

if(TARGET uvms_optimizer_tools AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/optimizer_node.cpp)
  add_executable(uvms-optimizer optimizer_node.cpp)
  target_link_libraries(uvms-optimizer PRIVATE uvms_optimizer uvms_sim uvms_plant uvms_model_io
                        uvms_node)
  target_link_libraries(uvms-optimizer PRIVATE uvms_optimizer_tools CLI11::CLI11)
  target_compile_definitions(uvms-optimizer PRIVATE
    UVMS_SCENARIO_DEFAULT="${PROJECT_SOURCE_DIR}/deploy/scenarios/grasp.yaml")
  uvms_target_defaults(uvms-optimizer)
  install(TARGETS uvms-optimizer RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
install(FILES plot_compare.py DESTINATION ${UVMS_DATA_SUBDIR})
