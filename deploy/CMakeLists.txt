# uvms-compose: the launcher (up, validate, defaults, study).
add_executable(uvms-compose compose/compose_main.cpp compose/supervisor.cpp compose/study_runner.cpp)
target_link_libraries(uvms-compose PRIVATE uvms_node uvms_dds uvms_config uvms_model_io CLI11::CLI11
  nlohmann_json::nlohmann_json)
target_compile_definitions(uvms-compose PRIVATE UVMS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
uvms_target_defaults(uvms-compose)
install(TARGETS uvms-compose RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES study_report.py DESTINATION ${UVMS_DATA_SUBDIR})
install(DIRECTORY studies DESTINATION ${UVMS_DATA_SUBDIR})
install(PROGRAMS security/make_security.sh DESTINATION ${UVMS_DATA_SUBDIR}/security)
