# The Fast DDS side every component and tool links: the DdsExecutor, QoS profiles, raw
# (type-agnostic) topic types and discovery helpers. Every src/*.cpp is part of it.
file(GLOB dds_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(nsteer_dds STATIC ${dds_sources})
target_include_directories(nsteer_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
find_package(OpenSSL REQUIRED)  # security.cpp checks certificates and signed documents
target_link_libraries(nsteer_dds PUBLIC nsteer::msgs nsteer::runtime fastrtps PRIVATE OpenSSL::Crypto)
_nsteer_common(nsteer_dds)
add_library(nsteer::dds ALIAS nsteer_dds)
