# kt_solver: math, skeletons, forward kinematics, Jacobians, IK; Ceres only in ceres_*.cc.
file(GLOB KT_SOLVER_C CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
file(GLOB KT_SOLVER_CC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/ceres_*.cc)
add_library(kt_solver STATIC ${KT_SOLVER_C} ${KT_SOLVER_CC})
kt_project_target(kt_solver)
target_link_libraries(kt_solver PUBLIC kt_core m PRIVATE Ceres::ceres)
kt_install_library(kt_solver solver)
