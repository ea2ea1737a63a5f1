# Message types, generated at build time from uvms.idl (never committed):
#  - uvms_msgs:          Fast DDS C++ types + TopicDataTypes (fastddsgen) + field visitors
#  - uvms_msgs_cyclone:  Cyclone DDS C types and descriptors (idlc) for the dds/ Cyclone backend,
#                        which converts member by member (uvms_cyclone.hpp, gen_fields.py)
set(UVMS_IDL ${CMAKE_CURRENT_SOURCE_DIR}/uvms.idl)
set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/gen/uvms_msgs)

find_program(FASTDDSGEN fastddsgen REQUIRED)
set(fastdds_out ${gen_dir}/uvms.h ${gen_dir}/uvms.cxx ${gen_dir}/uvmsPubSubTypes.h
    ${gen_dir}/uvmsPubSubTypes.cxx)
add_custom_command(
  OUTPUT ${fastdds_out}
  COMMAND ${CMAKE_COMMAND} -DFASTDDSGEN=${FASTDDSGEN} -DIDL=${UVMS_IDL} -DOUT=${gen_dir}
          -P ${PROJECT_SOURCE_DIR}/cmake/run_fastddsgen.cmake
  DEPENDS ${UVMS_IDL} ${PROJECT_SOURCE_DIR}/cmake/run_fastddsgen.cmake
  COMMENT "fastddsgen uvms.idl"
  VERBATIM)

add_custom_command(
  OUTPUT ${gen_dir}/uvms_fields.hpp ${gen_dir}/uvms_cyclone.hpp
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/gen_fields.py ${UVMS_IDL} ${gen_dir}
  DEPENDS ${UVMS_IDL} ${CMAKE_CURRENT_SOURCE_DIR}/gen_fields.py
  COMMENT "field visitors and Cyclone converters from uvms.idl"
  VERBATIM)

add_library(uvms_msgs STATIC ${fastdds_out} ${gen_dir}/uvms_fields.hpp ${gen_dir}/uvms_cyclone.hpp)
# Generated headers are SYSTEM so the project's warning flags do not apply to them.
target_include_directories(uvms_msgs SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/gen
                                                   ${gen_dir})
target_link_libraries(uvms_msgs PUBLIC fastcdr fastrtps)
set_target_properties(uvms_msgs PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Cyclone DDS: idlc -> C sources.
set(cyclone_dir ${CMAKE_CURRENT_BINARY_DIR}/gen/cyclone)
find_program(IDLC idlc REQUIRED)
add_custom_command(
  OUTPUT ${cyclone_dir}/uvms.c ${cyclone_dir}/uvms.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${cyclone_dir}
  COMMAND ${IDLC} -Wno-implicit-extensibility -x final -o ${cyclone_dir} ${UVMS_IDL}
  DEPENDS ${UVMS_IDL}
  COMMENT "idlc uvms.idl"
  VERBATIM)
add_library(uvms_msgs_cyclone STATIC ${cyclone_dir}/uvms.c)
# Only uvms.c sees the folder itself; C++ includes "cyclone/uvms.h" (the fastddsgen header is
# also uvms.h).
target_include_directories(uvms_msgs_cyclone PRIVATE ${cyclone_dir})
target_include_directories(uvms_msgs_cyclone SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/gen)
target_link_libraries(uvms_msgs_cyclone PUBLIC CycloneDDS::ddsc)
set_target_properties(uvms_msgs_cyclone PROPERTIES POSITION_INDEPENDENT_CODE ON)

