# uvms_observer: the nonlinear disturbance observer (pure library: Eigen + the model).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/ndo.cpp)
  add_library(uvms_observer STATIC ndo.cpp estimator.cpp)
  target_include_directories(uvms_observer PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(uvms_observer PUBLIC uvms_model uvms_config Eigen3::Eigen)
  uvms_target_defaults(uvms_observer)
endif()

if(TARGET uvms_observer)
  add_executable(uvms-observer observer_node.cpp)
  target_link_libraries(uvms-observer PRIVATE uvms_observer uvms_controller uvms_plant uvms_model_io uvms_node)
  uvms_target_defaults(uvms-observer)
  install(TARGETS uvms-observer RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
