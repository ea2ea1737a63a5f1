# uvms_node: the node layer: the common shell of every node process (scenario, participant,
# health, signals, metrics), the fixed-rate loop of clock: realtime, and the translation of
# messages that carry library types (uvms/gains <-> control::GainSet).
add_library(uvms_node STATIC node.cpp health.cpp rate_loop.cpp gains_follower.cpp peer_liveness.cpp
            intake.cpp)
target_link_libraries(uvms_node PUBLIC uvms_dds uvms_config uvms_lockstep CLI11::CLI11 nlohmann_json::nlohmann_json)
uvms_target_defaults(uvms_node)
