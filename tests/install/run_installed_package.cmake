# Installs BUILD_DIR into WORK_DIR/prefix and checks the package (see CMakeLists.txt):
#   1. the header layout: include/kinetag/<folder>/*.h, no C++ *.hh, and every
#      kinetag include inside an installed header resolves inside the prefix;
#   2. the CMake package: configure + build consumer_cmake/, run it;
#   3. pkg-config: cc consumer.c $(pkg-config --cflags --libs --static kinetag), run it;
# each run must print "consumer ok: ... bvh_frames=N" with N the BVH's "Frames:" count.
cmake_minimum_required(VERSION 3.20)

function(kt_run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    string(REPLACE ";" " " cmd "${ARGN}")
    message(FATAL_ERROR "failed (${rc}): ${cmd}\n${out}\n${err}")
  endif()
  set(kt_out "${out}" PARENT_SCOPE)
endfunction()

set(prefix ${WORK_DIR}/prefix)
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})
kt_run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})

# 1. Headers.
set(inc ${prefix}/include/kinetag)
foreach(h core/status.h solver/ik.h capture/camera.h datasets/bvh.h retarget/retarget.h)
  if(NOT EXISTS ${inc}/${h})
    message(FATAL_ERROR "not installed: ${inc}/${h}")
  endif()
endforeach()
file(GLOB_RECURSE cxx_headers ${prefix}/include/*.hh ${prefix}/include/*.hpp)
if(cxx_headers)
  message(FATAL_ERROR "C++ headers installed: ${cxx_headers}")
endif()
file(GLOB_RECURSE headers ${inc}/*.h)
list(LENGTH headers header_count)
foreach(h ${headers})
  file(STRINGS ${h} includes REGEX "^[ \t]*#[ \t]*include[ \t]*\"")
  foreach(line ${includes})
    string(REGEX REPLACE ".*\"([^\"]+)\".*" "\\1" name "${line}")
    if(NOT EXISTS ${inc}/${name})
      message(FATAL_ERROR "${h} includes \"${name}\", which is not installed")
    endif()
  endforeach()
endforeach()
foreach(f bin/kinetag share/kinetag/markersets)
  if(NOT EXISTS ${prefix}/${f})
    message(FATAL_ERROR "not installed: ${prefix}/${f}")
  endif()
endforeach()
file(GLOB_RECURSE pc_files ${prefix}/*/kinetag.pc)
file(GLOB_RECURSE config_files ${prefix}/*/kinetagConfig.cmake)
if(NOT pc_files OR NOT config_files)
  message(FATAL_ERROR "kinetag.pc (${pc_files}) or kinetagConfig.cmake (${config_files}) missing")
endif()
list(GET pc_files 0 pc_file)
get_filename_component(pc_dir ${pc_file} DIRECTORY)

file(STRINGS ${BVH} frames_line REGEX "^Frames:")
string(REGEX REPLACE "^Frames:[ \t]*([0-9]+).*" "\\1" frames "${frames_line}")

function(kt_check_consumer exe how)
  kt_run(${exe} ${BVH})
  if(NOT kt_out MATCHES "consumer ok: ik_error=[^ ]+ iterations=[0-9]+ bvh_frames=([0-9]+) bvh_joints=[0-9]+")
    message(FATAL_ERROR "${how}: unexpected output: ${kt_out}")
  endif()
  if(NOT CMAKE_MATCH_1 EQUAL frames)
    message(FATAL_ERROR "${how}: read ${CMAKE_MATCH_1} frames, the file says ${frames}")
  endif()
  string(STRIP "${kt_out}" line)
  message(STATUS "${how}: ${line}")
endfunction()

# 2. find_package(kinetag).
set(cm ${WORK_DIR}/cmake-consumer)
kt_run(${CMAKE_COMMAND} -S ${SOURCE_DIR}/consumer_cmake -B ${cm} -G ${GENERATOR}
       -DCMAKE_C_COMPILER=${C_COMPILER} -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_BUILD_TYPE=Release
       "-DCMAKE_C_FLAGS=${EXTRA_FLAGS}" "-DCMAKE_EXE_LINKER_FLAGS=${EXTRA_FLAGS}"
       -DKT_CONSUMER_SOURCE=${SOURCE_DIR}/consumer.c)
kt_run(${CMAKE_COMMAND} --build ${cm})
kt_check_consumer(${cm}/consumer "find_package")

# 3. pkg-config --static.
set(ENV{PKG_CONFIG_PATH} ${pc_dir})
kt_run(${PKG_CONFIG} --cflags --libs --static kinetag)
string(STRIP "${kt_out}" pc_flags)
separate_arguments(pc_flags UNIX_COMMAND "${pc_flags}")
separate_arguments(extra UNIX_COMMAND "${EXTRA_FLAGS}")
set(pc_exe ${WORK_DIR}/pkgconfig-consumer)
kt_run(${C_COMPILER} -std=c11 -Wall -Wextra -Wpedantic -Werror ${extra} ${SOURCE_DIR}/consumer.c
       -o ${pc_exe} ${pc_flags})
kt_check_consumer(${pc_exe} "pkg-config")

message("installed package passed: ${header_count} headers, ${frames} BVH frames")
