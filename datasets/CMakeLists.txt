# kt_datasets: motion file formats (BVH, ASF/AMC, TRC, C3D), the built-in sample, the
# generated characters and their glTF export, the synthetic tagged-video renderer.
# C++ only in the tinygltf shims gltf_*.cc (DESIGN.md).
find_package(TinyGLTF 2.7 REQUIRED CONFIG)
file(GLOB KT_DATASETS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
file(GLOB KT_DATASETS_GLTF CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/gltf_*.cc)
add_library(kt_datasets STATIC ${KT_DATASETS_SOURCES} ${KT_DATASETS_GLTF})
kt_project_target(kt_datasets)
# POSIX for threads, file system calls and clocks.
target_compile_definitions(kt_datasets PRIVATE _POSIX_C_SOURCE=200809L)
target_link_libraries(kt_datasets PUBLIC kt_capture kt_solver kt_core m PRIVATE TinyGLTF::TinyGLTF)
kt_install_library(kt_datasets datasets)
