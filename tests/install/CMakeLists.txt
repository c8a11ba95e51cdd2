# install/installed_package: installs this build into a scratch prefix, then builds
# tests/install/consumer.c against it with find_package(kinetag) and with pkg-config,
# runs both and checks their output (run_installed_package.cmake).
find_program(KT_PKG_CONFIG_EXECUTABLE pkg-config REQUIRED)
set(kt_consumer_flags "")
if(KT_SANITIZE)
  set(kt_consumer_flags "-fsanitize=address,undefined")
endif()
add_test(NAME install/installed_package
         COMMAND ${CMAKE_COMMAND}
                 -DBUILD_DIR=${PROJECT_BINARY_DIR}
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/installed_package
                 -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}
                 -DC_COMPILER=${CMAKE_C_COMPILER}
                 -DGENERATOR=${CMAKE_GENERATOR}
                 -DPKG_CONFIG=${KT_PKG_CONFIG_EXECUTABLE}
                 -DEXTRA_FLAGS=${kt_consumer_flags}
                 -DBVH=${KT_SHARED_DATA}/bvh/01_01.bvh
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/run_installed_package.cmake)
set_tests_properties(install/installed_package PROPERTIES LABELS "unit;install" TIMEOUT 300
                     PASS_REGULAR_EXPRESSION "installed package passed")
