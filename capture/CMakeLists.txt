# kt_capture: camera geometry, tag detection and pose, multi-view geometry, marker tracks.
# OpenCV only behind capture/*_cv.cc, Ceres only behind capture/*_ceres.cc (bundle
# adjustment), the AprilTag library only in capture/detect.c.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgcodecs imgproc calib3d videoio)

# Debian's apriltag.pc (3.3) has no Cflags, and the headers include each other as
# "common/zarray.h", so the include directory is /usr/include/apriltag itself.
pkg_check_modules(APRILTAG REQUIRED IMPORTED_TARGET apriltag)
find_path(KT_APRILTAG_INCLUDE_DIR apriltag.h HINTS ${APRILTAG_INCLUDE_DIRS} PATH_SUFFIXES apriltag REQUIRED)

file(GLOB KT_CAPTURE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c ${CMAKE_CURRENT_SOURCE_DIR}/*_cv.cc
     ${CMAKE_CURRENT_SOURCE_DIR}/*_ceres.cc)
add_library(kt_capture STATIC ${KT_CAPTURE_SOURCES})
kt_project_target(kt_capture)
# POSIX for threads, file system calls and clocks.
target_compile_definitions(kt_capture PRIVATE _POSIX_C_SOURCE=200809L)
target_include_directories(kt_capture SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS} ${KT_APRILTAG_INCLUDE_DIR})
target_link_libraries(kt_capture PUBLIC kt_solver kt_core m
                      PRIVATE opencv_core opencv_imgcodecs opencv_imgproc opencv_calib3d opencv_videoio PkgConfig::APRILTAG Ceres::ceres Threads::Threads)
kt_install_library(kt_capture capture)
