# kt_core: status codes, logging, progress bars, JSON configuration, atomic files, arenas.
file(GLOB KT_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
add_library(kt_core STATIC ${KT_CORE_SOURCES})
kt_project_target(kt_core)
target_compile_definitions(kt_core PRIVATE _POSIX_C_SOURCE=200809L)
target_link_libraries(kt_core PUBLIC PkgConfig::JANSSON Threads::Threads)
kt_install_library(kt_core core)
