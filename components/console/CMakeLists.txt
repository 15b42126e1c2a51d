# The operator console (README.md): a Node with an embedded HTTP server serving one page.
# Debian packages: libcpp-httplib-dev (HTTP server; its pkg-config flags must match the
# compiled library's, hence PkgConfig), nlohmann-json3-dev (JSON), OpenCV imgcodecs (JPEG).
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(nlohmann_json 3.10 REQUIRED)

# The page is embedded at build time (never committed in generated form).
set(console_web_files index.html console.js console.css)
set(console_web_cpp ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp)
list(TRANSFORM console_web_files PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/web/ OUTPUT_VARIABLE console_web_paths)
add_custom_command(
  OUTPUT ${console_web_cpp}
  COMMAND ${CMAKE_COMMAND} -DOUT=${console_web_cpp} "-DFILES=${console_web_files}"
          -DWEB_DIR=${CMAKE_CURRENT_SOURCE_DIR}/web -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_web.cmake
  DEPENDS ${console_web_paths} ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_web.cmake
  COMMENT "Embedding the console page"
  VERBATIM)

nsteer_add_component(console
  SOURCES src/console_node.cpp src/console_model.cpp src/command_gate.cpp src/http_server.cpp src/page.cpp
          ${console_web_cpp}
  MAIN src/main.cpp
  DEPS PkgConfig::CPP_HTTPLIB nlohmann_json::nlohmann_json opencv_core opencv_imgcodecs Threads::Threads)
# Generated file: no -Werror on its (huge) initialisers.
set_source_files_properties(${console_web_cpp} PROPERTIES COMPILE_OPTIONS "-Wno-overlength-strings")
