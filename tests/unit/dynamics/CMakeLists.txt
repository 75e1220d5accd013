skyarm_add_test(test_dynamics_model
  SOURCES model_test.cpp reference_model.cpp
  LIBS skyarm_dynamics
  LABELS unit)
skyarm_add_test(test_dynamics_plant
  SOURCES plant_test.cpp
  LIBS skyarm_dynamics
  LABELS unit)
