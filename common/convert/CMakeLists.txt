# Messages <-> Eigen: the only code that knows both the IDL types and the math core's types.
add_library(skyarm_convert STATIC convert.cpp)
target_include_directories(skyarm_convert PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(skyarm_convert PUBLIC skyarm_msgs skyarm_dynamics skyarm_control skyarm_sim)
