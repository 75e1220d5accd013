# The Foxglove WebSocket bridge (components/bridge/node.h): websocketpp on standalone asio
# (Debian's libwebsocketpp-dev and libasio-dev, header-only), no TLS.
find_path(SKYARM_WEBSOCKETPP_INCLUDE websocketpp/server.hpp REQUIRED)
find_path(SKYARM_ASIO_INCLUDE asio.hpp REQUIRED)
find_package(Threads REQUIRED)
add_library(skyarm_foxglove_server STATIC foxglove_server.cpp)
target_include_directories(skyarm_foxglove_server PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(skyarm_foxglove_server SYSTEM PRIVATE ${SKYARM_WEBSOCKETPP_INCLUDE} ${SKYARM_ASIO_INCLUDE})
target_compile_definitions(skyarm_foxglove_server PRIVATE ASIO_STANDALONE _WEBSOCKETPP_CPP11_STL_)
target_link_libraries(skyarm_foxglove_server PUBLIC spdlog::spdlog nlohmann_json::nlohmann_json Threads::Threads)

add_library(skyarm_bridge_node STATIC node.cpp views.cpp)
target_link_libraries(skyarm_bridge_node PUBLIC skyarm_component_common skyarm_recording skyarm_foxglove_server)
add_executable(bridge main.cpp)
target_link_libraries(bridge PRIVATE skyarm_bridge_node)
