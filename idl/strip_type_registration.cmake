# fastddsgen -typeobject makes every message constructor call register<module>Types(), which
# re-adds every type object of the module to Fast DDS's TypeObjectFactory (dozens of map
# lookups under a mutex) — measured as ~40 % of a virtual-time closed-loop run and paid by every
# message a component builds or decodes. nsteer registers them once instead
# (nsteer::msgs::register_type_objects(), called by the DdsExecutor), so this script removes the
# per-constructor calls from the generated <module>.cxx files.
#   cmake -DGEN_DIR=<dir> "-DMODULES=a;b" -P strip_type_registration.cmake
foreach(m ${MODULES})
  set(file ${GEN_DIR}/${m}.cxx)
  file(READ ${file} text)
  string(REPLACE "    // Just to register all known types\n    register${m}Types();\n" "" stripped "${text}")
  string(FIND "${stripped}" "register${m}Types();" left)
  if(NOT left EQUAL -1)
    message(FATAL_ERROR "${file}: a register${m}Types() call is left in a shape this script does not know "
                        "(fastddsgen changed?)")
  endif()
  if(NOT stripped STREQUAL text)
    file(WRITE ${file} "${stripped}")
  endif()
endforeach()
