# Benchmarks: print figures and ratios against a peer measured in the same run.
# Executables go to ${PROJECT_BINARY_DIR}/bench; ctest runs short smoke versions (label
# "bench") that pass only when the program exits 0 and its last line has the stated form.
find_package(orocos_kdl REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)

set(KT_BENCH_DIR ${PROJECT_BINARY_DIR}/bench)

add_library(kt_bench_common STATIC bench_stats.c)
kt_project_target(kt_bench_common)
target_compile_definitions(kt_bench_common PUBLIC _POSIX_C_SOURCE=200809L)

# The KDL shim. orocos_kdl's config gives only variables (orocos_kdl_INCLUDE_DIRS,
# orocos_kdl_LIBRARIES), so its headers are made SYSTEM here by hand.
add_library(kt_bench_kdl STATIC kdl_peer.cc)
kt_project_target(kt_bench_kdl)
target_include_directories(kt_bench_kdl SYSTEM PRIVATE ${orocos_kdl_INCLUDE_DIRS})
target_link_libraries(kt_bench_kdl PUBLIC kt_core PRIVATE ${orocos_kdl_LIBRARIES} Eigen3::Eigen)

function(kt_bench name)
  add_executable(${name} ${ARGN})
  kt_project_target(${name})
  target_link_libraries(${name} PRIVATE kt_bench_common kt_solver kt_core m)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${KT_BENCH_DIR})
endfunction()

kt_bench(bench_ik ik.c trajectory.c)
kt_bench(bench_ik_chain ik_chain.c)
target_link_libraries(bench_ik_chain PRIVATE kt_bench_kdl)
kt_bench(bench_retarget retarget.c)
target_link_libraries(bench_retarget PRIVATE kt_retarget kt_datasets kt_capture)
target_compile_definitions(bench_retarget PRIVATE KT_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
kt_bench(bench_track track.c)
target_link_libraries(bench_track PRIVATE kt_datasets kt_capture)

# PASS_REGULAR_EXPRESSION alone would ignore the exit code, so a script runs the
# benchmark, checks both, and prints a marker the regular expression looks for.
function(kt_bench_smoke test exe last_line)
  add_test(NAME ${test}
           COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:${exe}> "-DARGS=${ARGN}" "-DLAST_LINE=${last_line}"
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/run_smoke.cmake)
  set_tests_properties(${test} PROPERTIES LABELS "bench" TIMEOUT 600
                       PASS_REGULAR_EXPRESSION "bench smoke passed: ${last_line}")
endfunction()

kt_bench(bench_load load.c load_batch.c)
target_link_libraries(bench_load PRIVATE kt_datasets kt_capture)

if(KT_BUILD_TESTS)
  # 20 s of 1280x720 video tracked, 8 parallel converts, a batch of 8 takes of 0.2 s at -j 8
  # and -j 1 (docs/robustness.md: the hour-long run).
  kt_bench_smoke(bench/load_smoke bench_load
                 "load: [0-9]+ frames tracked at [0-9.]+ fps, peak memory [0-9.]+ MiB, 8 of 8 jobs completed, 8 of 8 batch takes completed at -j 8 in [0-9.]+ s, [0-9.]+x faster than -j 1, batch memory [0-9.]+ MiB \\(tree PSS\\), largest process [0-9.]+ MiB"
                 --seconds 20 --every 5 --jobs 8 --batch 8 --take-seconds 0.2 --kinetag $<TARGET_FILE:kinetag>
                 --data ${KT_SHARED_DATA} --dir ${PROJECT_BINARY_DIR}/bench/load_tmp)
  kt_bench_smoke(bench/ik_smoke bench_ik "ik speedup vs ceres: [0-9]+(\\.[0-9]+)?x" --frames 200)
  kt_bench_smoke(bench/ik_chain_smoke bench_ik_chain
                 "ik_chain: kinetag [0-9]+(\\.[0-9]+)?% [0-9]+(\\.[0-9]+)? ms, kdl [0-9]+(\\.[0-9]+)?% [0-9]+(\\.[0-9]+)? ms"
                 --goals 200)
  kt_bench_smoke(bench/retarget_smoke bench_retarget
                 "retarget: actor [0-9]+ fps, retarget [0-9]+ fps, constraints cost [0-9]+(\\.[0-9]+)?x the transfer"
                 --frames 120)
  kt_bench_smoke(bench/track_smoke bench_track
                 "track speedup vs full-frame apriltag: [0-9]+(\\.[0-9]+)?x at [0-9]+(\\.[0-9]+)?% recall" --seconds 0.5)
endif()
