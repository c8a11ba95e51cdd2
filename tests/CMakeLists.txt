# One executable per unit: tests/<module>/test_<unit>.c becomes test_<module>_<unit>,
# registered with ctest. Tests find the shared data through KT_SHARED_DATA.
set(KT_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "Third-party test data")
file(GLOB KT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/test_*.c)
foreach(src ${KT_TEST_SOURCES})
  get_filename_component(unit ${src} NAME_WE)
  get_filename_component(dir ${src} DIRECTORY)
  get_filename_component(module ${dir} NAME)
  string(REGEX REPLACE "^test_" "" unit ${unit})
  set(name test_${module}_${unit})
  add_executable(${name} ${src})
  kt_project_target(${name})
  target_compile_definitions(${name} PRIVATE _POSIX_C_SOURCE=200809L
                             KT_SHARED_DATA="${KT_SHARED_DATA}" KT_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp"
                             KT_KINETAG_BIN="$<TARGET_FILE:kinetag>"
                             KT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(${name} PRIVATE kt_retarget kt_datasets kt_capture kt_solver kt_core m)
  add_dependencies(${name} kinetag) # tests/cli run the real binary
  add_test(NAME ${module}/${unit} COMMAND ${name})
  set_tests_properties(${module}/${unit} PROPERTIES LABELS "unit;${module}" TIMEOUT 600)
endforeach()
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tmp)
# Tests that write glTF (test_datasets_character and others) run the Khronos glTF-Validator (npm gltf-validator,
# installed into tests/gltf_validator by scripts/setup.sh) with node on the files it
# writes; it fails, not skips, when either is missing.
find_program(KT_NODE_EXECUTABLE node)
if(NOT KT_NODE_EXECUTABLE)
  set(KT_NODE_EXECUTABLE "node-not-found")
endif()
foreach(src ${KT_TEST_SOURCES})
  get_filename_component(unit ${src} NAME_WE)
  get_filename_component(dir ${src} DIRECTORY)
  get_filename_component(module ${dir} NAME)
  string(REGEX REPLACE "^test_" "" unit ${unit})
  target_compile_definitions(test_${module}_${unit} PRIVATE KT_NODE="${KT_NODE_EXECUTABLE}"
                             KT_GLTF_VALIDATOR_DIR="${PROJECT_SOURCE_DIR}/tests/gltf_validator")
endforeach()
