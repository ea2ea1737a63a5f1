# uvms_dds: the vendor-neutral typed DDS layer with its Fast DDS and Cyclone DDS backends,
# signal handling shared by every node, and the uvms-topic tool.
add_library(uvms_dds STATIC endpoint.cpp security.cpp fastdds_backend.cpp cyclone_backend.cpp signals.cpp
                            profiles.cpp network.cpp)
target_include_directories(uvms_dds PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(uvms_dds PRIVATE UVMS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(uvms_dds PUBLIC uvms_msgs Threads::Threads PRIVATE uvms_msgs_cyclone)
uvms_target_defaults(uvms_dds)

add_executable(uvms-topic tools/uvms_topic.cpp)
target_link_libraries(uvms-topic PRIVATE uvms_dds CLI11::CLI11)
uvms_target_defaults(uvms-topic)
install(TARGETS uvms-topic RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
