# The consumer program built with find_package(kinetag) from an installed prefix
# (CMAKE_PREFIX_PATH). C only: the package itself names the C++ runtime its shims need.
cmake_minimum_required(VERSION 3.20)
project(kinetag_consumer LANGUAGES C)
set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
find_package(kinetag 0.1 REQUIRED CONFIG)
add_executable(consumer ${KT_CONSUMER_SOURCE})
target_compile_options(consumer PRIVATE -Wall -Wextra -Wpedantic -Werror)
target_link_libraries(consumer PRIVATE kinetag::datasets kinetag::solver)
