cmake_minimum_required(VERSION 3.20)
project(kinetag VERSION 0.1.0 DESCRIPTION "AprilTag motion capture and retargeting" LANGUAGES C CXX)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(KT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(KT_BUILD_TESTS "Build the test suite" ON)
option(KT_BUILD_BENCH "Build the benchmarks (needs Orocos KDL for bench/ik_chain)" ON)
option(KT_FUZZ "Build the libFuzzer harnesses (clang) instead of the tests; implies ASan+UBSan" OFF)

if(KT_SANITIZE)
  # -O1 keeps the sanitized suite fast enough to run in full on every CI run.
  add_compile_options(-O1 -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  # The C++ shims instantiate Ceres' autodiff Jets on Eigen vectors. Sanitized as the C code is,
  # every Jet temporary gets stack redzones and every element access Eigen's range assertion
  # (no NDEBUG in this Debug build), and the Ceres solves ran 12x slower than released code
  # (actor calibration of the OpenSim walk: 60 s against 5 s). In C++ only: -O2, no Eigen
  # assertions and no stack redzones (heap, global and UB checks stay): 13 s. The C code,
  # where the project's own buffers live, keeps every check and its assert()s.
  add_compile_definitions($<$<COMPILE_LANGUAGE:CXX>:EIGEN_NO_DEBUG>)
  add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-O2> $<$<COMPILE_LANGUAGE:CXX>:--param=asan-stack=0>)
  add_link_options(-fsanitize=address,undefined)
endif()

if(KT_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID STREQUAL "Clang" OR NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "KT_FUZZ needs clang: configure with CC=clang CXX=clang++")
  endif()
  # Coverage instrumentation on every library; the harnesses link libFuzzer's main.
  add_compile_options(-O1 -g -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

include(GNUInstallDirs)
# Installed layout: headers keep their folder ("core/status.h") under include/kinetag, so
# <prefix>/include/kinetag is the one include directory, as PROJECT_SOURCE_DIR is in the tree.
set(KT_INSTALL_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR}/kinetag)
set(KT_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/kinetag)
set(KT_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/kinetag)

find_package(PkgConfig REQUIRED)
pkg_check_modules(JANSSON REQUIRED IMPORTED_TARGET jansson)
find_package(Ceres 2.1 REQUIRED)
find_package(Threads REQUIRED)

# Warnings as errors on project code only; dependency headers come in as SYSTEM
# includes through their imported targets.
function(kt_project_target target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Werror)
  target_include_directories(${target} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                             $<INSTALL_INTERFACE:${KT_INSTALL_INCLUDEDIR}>)
endfunction()

# Installs library <target> as kinetag::<folder> with the folder's C headers (*.h only; the
# C++ *.hh shim internals stay private). Libraries with C++ shims name the C++ runtime for
# consumers that link with the C compiler (CMake's C++ linker does it in the build tree).
function(kt_install_library target folder)
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${folder})
  add_library(kinetag::${folder} ALIAS ${target})
  file(GLOB cxx_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
  if(cxx_sources)
    target_link_libraries(${target} INTERFACE $<INSTALL_INTERFACE:stdc++>)
  endif()
  install(TARGETS ${target} EXPORT kinetagTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  file(GLOB headers CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.h)
  install(FILES ${headers} DESTINATION ${KT_INSTALL_INCLUDEDIR}/${folder})
endfunction()

add_subdirectory(core)
add_subdirectory(solver)
add_subdirectory(capture)
add_subdirectory(datasets)
add_subdirectory(retarget)
add_subdirectory(cli) # the fuzzing build needs its libraries too (tests/cli/fuzz_project.c)

include(cmake/install.cmake)

if(KT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(KT_BUILD_BENCH AND NOT KT_FUZZ)
  add_subdirectory(bench)
endif()
