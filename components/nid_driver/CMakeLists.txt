nsteer_add_component(nid_driver
  SOURCES src/nid_driver_node.cpp src/gertbot_backend.cpp src/sim_backend.cpp
  MAIN src/main.cpp
  DEPS nsteer::devices_gertbot nsteer::sim_actuators)
