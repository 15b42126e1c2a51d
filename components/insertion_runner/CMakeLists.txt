nsteer_add_component(insertion_runner
  SOURCES src/insertion_runner_node.cpp
  MAIN src/main.cpp
  DEPS nsteer::msgs nsteer::schema)
