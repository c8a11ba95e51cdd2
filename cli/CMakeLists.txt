# The kinetag command: one file per subcommand.
file(GLOB KT_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
add_executable(kinetag ${KT_CLI_SOURCES})
kt_project_target(kinetag)
target_compile_definitions(kinetag PRIVATE _POSIX_C_SOURCE=200809L KT_VERSION="${PROJECT_VERSION}")
target_link_libraries(kinetag PRIVATE kt_retarget kt_datasets kt_capture kt_solver kt_core)
set_target_properties(kinetag PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
install(TARGETS kinetag RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
