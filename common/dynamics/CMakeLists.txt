# The plant model (M, C, G by exact AutoDiff) and its RK4 integrator: Eigen only.
add_library(skyarm_dynamics STATIC model.cpp plant.cpp kinematics.cpp)
target_link_libraries(skyarm_dynamics PUBLIC Eigen3::Eigen)
target_include_directories(skyarm_dynamics PUBLIC ${PROJECT_SOURCE_DIR})
