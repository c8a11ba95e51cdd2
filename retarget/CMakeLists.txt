# kt_retarget: actor calibration and solve, bone maps, transfer, contacts, effector keys,
# export. C++ only behind retarget/*_ceres.cc (the actor calibration problem).
file(GLOB KT_RETARGET_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c ${CMAKE_CURRENT_SOURCE_DIR}/*_ceres.cc)
if(KT_RETARGET_SOURCES)
  add_library(kt_retarget STATIC ${KT_RETARGET_SOURCES})
  kt_project_target(kt_retarget)
  target_compile_definitions(kt_retarget PRIVATE _POSIX_C_SOURCE=200809L)
  target_link_libraries(kt_retarget PUBLIC kt_datasets kt_capture kt_solver kt_core m PRIVATE Ceres::ceres)
else()
  add_library(kt_retarget INTERFACE)
  target_link_libraries(kt_retarget INTERFACE kt_datasets)
endif()
kt_install_library(kt_retarget retarget)
