# The kinetag command: one file per subcommand. The HTML report (cli/report*.c) is a library
# of its own so tests/cli/test_report.c can call it.
file(GLOB KT_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
file(GLOB KT_REPORT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/report*.c)
list(REMOVE_ITEM KT_CLI_SOURCES ${KT_REPORT_SOURCES})
# The pipeline's stages (cli/pipeline*.c) are a library too, for tests/cli and the fuzz harness.
file(GLOB KT_PIPELINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/pipeline*.c)
list(REMOVE_ITEM KT_CLI_SOURCES ${KT_PIPELINE_SOURCES})

# three.js for the report's viewer, installed by scripts/setup.sh (npm ci in cli/report_assets);
# read when a report is written, overridden by the environment variable KINETAG_ASSETS.
set(KT_REPORT_ASSETS_DIR "${CMAKE_CURRENT_SOURCE_DIR}/report_assets/node_modules" CACHE PATH
    "node_modules folder holding three.js for the HTML report")
add_library(kt_report STATIC ${KT_REPORT_SOURCES})
kt_project_target(kt_report)
target_compile_definitions(kt_report PRIVATE _POSIX_C_SOURCE=200809L KT_REPORT_ASSETS_DIR="${KT_REPORT_ASSETS_DIR}")
target_link_libraries(kt_report PUBLIC kt_capture kt_solver kt_core m)

add_library(kt_pipeline STATIC ${KT_PIPELINE_SOURCES})
kt_project_target(kt_pipeline)
target_compile_definitions(kt_pipeline PRIVATE _POSIX_C_SOURCE=200809L)
target_link_libraries(kt_pipeline PUBLIC kt_report kt_retarget kt_datasets kt_capture kt_solver kt_core m)

add_executable(kinetag ${KT_CLI_SOURCES})
kt_project_target(kinetag)
target_compile_definitions(kinetag PRIVATE _POSIX_C_SOURCE=200809L KT_VERSION="${PROJECT_VERSION}")
target_link_libraries(kinetag PRIVATE kt_pipeline kt_report kt_retarget kt_datasets kt_capture kt_solver kt_core)
set_target_properties(kinetag PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
install(TARGETS kinetag RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
