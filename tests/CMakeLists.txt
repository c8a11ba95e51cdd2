# One executable per unit: tests/<module>/test_<unit>.c becomes test_<module>_<unit>,
# registered with ctest. Tests find the shared data through KT_SHARED_DATA.
set(KT_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "Third-party test data")
file(GLOB KT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/test_*.c)
if(KT_FUZZ)
  set(KT_TEST_SOURCES "") # the clang fuzzing build runs the harnesses only
endif()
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
  target_link_libraries(${name} PRIVATE kt_pipeline kt_report kt_retarget kt_datasets kt_capture kt_solver kt_core m)
  add_dependencies(${name} kinetag) # tests/cli run the real binary
  add_test(NAME ${module}/${unit} COMMAND ${name})
  set_tests_properties(${module}/${unit} PROPERTIES LABELS "unit;${module}" TIMEOUT 600)
endforeach()
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tmp)
if(NOT KT_FUZZ)
  add_subdirectory(install) # install/installed_package: the installed CMake and pkg-config packages
endif()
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

# valgrind (label "valgrind", scripts/run-tests.sh runs it on the optimised build): no leak
# that is definitely, indirectly or possibly lost, no invalid read or write, in the fuzz
# replays of every reader (bad input), the units under convert, inspect, solve and demo, and
# the kinetag binary running the demo's pipeline on a small take (valgrind/run). kinetag
# loads OpenCV's videoio, whose libavcodec pulls Highway (libhwy), whose load-time
# initialiser executes RDTSCP, which valgrind 3.19 does not decode on this virtual CPU:
# valgrind/run preloads tests/valgrind/hwy_timer_stub.c in its place (docs/robustness.md).
find_program(KT_VALGRIND_EXECUTABLE valgrind)
set(KT_VALGRIND_ARGS --leak-check=full --errors-for-leak-kinds=definite,indirect,possible --error-exitcode=1 -q)
if(KT_VALGRIND_EXECUTABLE AND NOT KT_SANITIZE AND NOT KT_FUZZ)
  # (datasets_bvh, datasets_asf_amc and retarget_actor_solve take 2-4 min each under
  # valgrind and time themselves; their readers run here through the fuzz replays.)
  foreach(unit core_atomic_file core_config datasets_trc datasets_c3d solver_ik_humanoid)
    add_test(NAME valgrind/${unit} COMMAND ${KT_VALGRIND_EXECUTABLE} ${KT_VALGRIND_ARGS} $<TARGET_FILE:test_${unit}>)
    set_tests_properties(valgrind/${unit} PROPERTIES LABELS "valgrind" TIMEOUT 900)
  endforeach()
  # The whole demo (4 cameras at 1280x960) would take hours under valgrind: its pipeline runs
  # here on 2 cameras at 640x360 for 0.5 s (every stage: synth, track, actor, retarget, report).
  add_library(kt_valgrind_hwy_timer_stub MODULE valgrind/hwy_timer_stub.c)
  kt_project_target(kt_valgrind_hwy_timer_stub)
  add_test(NAME valgrind/run
           COMMAND ${KT_VALGRIND_EXECUTABLE} ${KT_VALGRIND_ARGS}
                   --suppressions=${CMAKE_CURRENT_SOURCE_DIR}/valgrind/tbb_worker.supp $<TARGET_FILE:kinetag> run
                   ${CMAKE_CURRENT_SOURCE_DIR}/valgrind/take.json -o ${CMAKE_CURRENT_BINARY_DIR}/tmp/valgrind-run
                   --force -q)
  set_tests_properties(valgrind/run PROPERTIES LABELS "valgrind" TIMEOUT 1800
                       ENVIRONMENT "LD_PRELOAD=$<TARGET_FILE:kt_valgrind_hwy_timer_stub>")
endif()

# Fuzz harnesses: tests/<module>/fuzz_<unit>.c define LLVMFuzzerTestOneInput. Their header
# comment names the seeds: "KT_FUZZ_SHARED_SEEDS: files under ../shared/data",
# "KT_FUZZ_SEED_DIRS: folders under tests/fuzz_seeds", "KT_FUZZ_MAX_LEN: bytes"; crash inputs
# saved under tests/fuzz_regressions/<unit>/ are replayed too.
#   - every build: the harness + tests/fuzz_replay.c replays the seeds and deterministic
#     mutants of them (ctest <module>/fuzz_<unit>, label unit, so the ASan build runs it);
#   - KT_FUZZ (clang): the harness + libFuzzer runs coverage-guided for KT_FUZZ_SECONDS
#     (ctest fuzz/<module>/<unit>, label fuzz), new inputs kept in the build folder.
set(KT_FUZZ_SECONDS 20 CACHE STRING "Seconds each libFuzzer harness runs in the suite")
# A fixed seed makes the suite's short runs repeat the same search (a CI verdict does not depend
# on luck); 0 lets libFuzzer draw a new seed each run, for hunting (docs/fuzzing.md).
set(KT_FUZZ_SEED 1 CACHE STRING "libFuzzer -seed of the suite's runs (0: a new random seed each run)")
set(KT_FUZZ_REPLAY_MUTANTS 2000 CACHE STRING "Mutants per seed the replay tests run")
file(GLOB KT_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/fuzz_*.c)
foreach(src ${KT_FUZZ_SOURCES})
  get_filename_component(unit ${src} NAME_WE)
  get_filename_component(dir ${src} DIRECTORY)
  get_filename_component(module ${dir} NAME)
  string(REGEX REPLACE "^fuzz_" "" unit ${unit})
  file(STRINGS ${src} shared_line REGEX "KT_FUZZ_SHARED_SEEDS:")
  file(STRINGS ${src} dirs_line REGEX "KT_FUZZ_SEED_DIRS:")
  file(STRINGS ${src} len_line REGEX "KT_FUZZ_MAX_LEN:")
  set(seeds "")
  if(shared_line)
    string(REGEX REPLACE ".*KT_FUZZ_SHARED_SEEDS:[ ]*" "" shared_line "${shared_line}")
    separate_arguments(shared_list UNIX_COMMAND "${shared_line}")
    foreach(f ${shared_list})
      list(APPEND seeds ${KT_SHARED_DATA}/${f})
    endforeach()
  endif()
  if(dirs_line)
    string(REGEX REPLACE ".*KT_FUZZ_SEED_DIRS:[ ]*" "" dirs_line "${dirs_line}")
    separate_arguments(dirs_list UNIX_COMMAND "${dirs_line}")
    foreach(d ${dirs_list})
      list(APPEND seeds ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_seeds/${d})
    endforeach()
  endif()
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_regressions/${unit})
    list(APPEND seeds ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_regressions/${unit})
  endif()
  set(max_len 4096)
  if(len_line)
    string(REGEX REPLACE ".*KT_FUZZ_MAX_LEN:[ ]*([0-9]+).*" "\\1" max_len "${len_line}")
  endif()
  if(NOT seeds)
    message(FATAL_ERROR "${src}: no seeds (KT_FUZZ_SHARED_SEEDS or KT_FUZZ_SEED_DIRS)")
  endif()
  if(KT_FUZZ)
    set(name fuzz_${module}_${unit})
    add_executable(${name} ${src})
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    set(corpus ${CMAKE_CURRENT_BINARY_DIR}/fuzz_corpus/${unit})
    file(MAKE_DIRECTORY ${corpus})
    # libFuzzer takes folders only: single seed files go into a folder of their own in
    # the build tree (the shared data itself is read-only and stays where it is).
    set(seed_dirs "")
    set(seed_files_dir ${CMAKE_CURRENT_BINARY_DIR}/fuzz_seed_files/${unit})
    foreach(seed ${seeds})
      if(IS_DIRECTORY ${seed})
        list(APPEND seed_dirs ${seed})
      else()
        file(COPY ${seed} DESTINATION ${seed_files_dir})
        list(APPEND seed_dirs ${seed_files_dir})
      endif()
    endforeach()
    list(REMOVE_DUPLICATES seed_dirs)
    add_test(NAME fuzz/${module}/${unit}
             COMMAND ${name} -seed=${KT_FUZZ_SEED} -max_total_time=${KT_FUZZ_SECONDS} -max_len=${max_len} -timeout=10
                     -rss_limit_mb=2048 -print_final_stats=1
                     -artifact_prefix=${CMAKE_CURRENT_BINARY_DIR}/fuzz_crash_${unit}- ${corpus} ${seed_dirs})
    set_tests_properties(fuzz/${module}/${unit} PROPERTIES LABELS "fuzz;${module}"
                         TIMEOUT 600)
  else()
    set(name fuzz_replay_${module}_${unit})
    add_executable(${name} ${src} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_replay.c)
    add_test(NAME ${module}/fuzz_${unit}
             COMMAND ${name} -n ${KT_FUZZ_REPLAY_MUTANTS} -l ${max_len} ${seeds})
    set_tests_properties(${module}/fuzz_${unit} PROPERTIES LABELS "unit;${module};fuzz_replay" TIMEOUT 600)
    if(KT_VALGRIND_EXECUTABLE AND NOT KT_SANITIZE)
      # The bad-input paths under valgrind: every seed and 20 mutants of each.
      add_test(NAME valgrind/fuzz_${unit}
               COMMAND ${KT_VALGRIND_EXECUTABLE} ${KT_VALGRIND_ARGS} $<TARGET_FILE:${name}> -n 20 -l ${max_len} ${seeds})
      set_tests_properties(valgrind/fuzz_${unit} PROPERTIES LABELS "valgrind" TIMEOUT 900)
    endif()
  endif()
  kt_project_target(${name})
  target_compile_definitions(${name} PRIVATE _POSIX_C_SOURCE=200809L KT_SHARED_DATA="${KT_SHARED_DATA}")
  target_link_libraries(${name} PRIVATE kt_pipeline kt_report kt_retarget kt_datasets kt_capture kt_solver kt_core m)
endforeach()
