# The message set: fastddsgen output generated at build time into <build>/gen (never committed),
# in one rule, because an included IDL is regenerated into the same folder by every file that
# includes it.
find_program(FASTDDSGEN fastddsgen REQUIRED)

set(NSTEER_IDL_MODULES common imaging sensing actuation estimation control system sim)
set(gen_dir ${CMAKE_BINARY_DIR}/gen)
set(idl_files "")
set(gen_sources "")
set(gen_outputs "")
foreach(m ${NSTEER_IDL_MODULES})
  list(APPEND idl_files ${CMAKE_CURRENT_SOURCE_DIR}/${m}.idl)
  foreach(suffix .cxx PubSubTypes.cxx)
    list(APPEND gen_sources ${gen_dir}/${m}${suffix})
  endforeach()
  foreach(suffix .h PubSubTypes.h)
    list(APPEND gen_outputs ${gen_dir}/${m}${suffix})
  endforeach()
endforeach()

add_custom_command(
  OUTPUT ${gen_sources} ${gen_outputs}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${gen_dir} ${gen_dir}/tmp
  # -t: the preprocessed IDL goes to this build's own temporary folder; in the default (/tmp,
  # fixed file names) two builds generating at once read each other's half-written files.
  # No -typeobject: endpoints announce no TypeObject (types match by name, the tools decode
  # through the embedded IDL texts), so the eight type-object sources (~10k generated
  # lines, 8–12 s each to compile at -O3) were built for nothing.
  COMMAND ${FASTDDSGEN} -replace -cs -t ${gen_dir}/tmp -d ${gen_dir} -I ${CMAKE_CURRENT_SOURCE_DIR} ${idl_files}
  DEPENDS ${idl_files}
  COMMENT "fastddsgen: generating the nsteer message set"
  VERBATIM)

# The IDL texts, embedded for the recorder (MCAP schemas) and the generic decoder.
set(idl_text_cpp ${gen_dir}/idl_texts.cpp)
add_custom_command(
  OUTPUT ${idl_text_cpp}
  COMMAND ${CMAKE_COMMAND} -DOUT=${idl_text_cpp} "-DMODULES=${NSTEER_IDL_MODULES}"
          -DIDL_DIR=${CMAKE_CURRENT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_idl.cmake
  DEPENDS ${idl_files} ${CMAKE_CURRENT_SOURCE_DIR}/embed_idl.cmake
  COMMENT "Embedding IDL texts"
  VERBATIM)

add_library(nsteer_msgs STATIC ${gen_sources} ${idl_text_cpp} src/type_registry.cpp src/eigen_adapters.cpp src/names.cpp)
# Generated code is eProsima's, not ours: no -Werror on it, but our own sources keep it.
set_source_files_properties(${gen_sources} PROPERTIES COMPILE_OPTIONS "-w")
set_source_files_properties(src/type_registry.cpp src/eigen_adapters.cpp PROPERTIES COMPILE_OPTIONS "${NSTEER_WARNINGS}")
target_include_directories(nsteer_msgs SYSTEM PUBLIC ${gen_dir})
target_include_directories(nsteer_msgs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(nsteer_msgs PUBLIC fastrtps fastcdr Eigen3::Eigen nsteer::runtime)
add_library(nsteer::msgs ALIAS nsteer_msgs)
