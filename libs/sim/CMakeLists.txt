# The simulated world (DESIGN.md §10): phantom motion, the world's own needle-tissue model, and
# the robot, NID and sensor models of the sim backends. Every src/*.cpp is part of the library.
# The actuator models (actuators.hpp: UR3 holder and NID, Eigen only) are their own target,
# nsteer::sim_actuators, so the Raspberry Pi's nid_driver (cross-built with every `make`,
# cmake/rpi_cross.cmake) compiles one file of this folder, not the world, the needle model and
# the sensors with it.
nsteer_add_library(sim_actuators SOURCES src/actuators.cpp PUBLIC_DEPS Eigen3::Eigen nsteer::runtime)
file(GLOB sim_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
list(REMOVE_ITEM sim_sources ${CMAKE_CURRENT_SOURCE_DIR}/src/actuators.cpp)
nsteer_add_library(sim SOURCES ${sim_sources}
                   PUBLIC_DEPS Eigen3::Eigen nsteer::sim_actuators nsteer::needle nsteer::geometry nsteer::sensing)
