# clothloop_render: OSMesa off-screen depth camera, RGB frames, sensor noise, overlays, video.
# OSMesa and OpenGL stay private: the public headers know meshes, cameras and images only.
# Qhull (reentrant C library) computes the hull of the point-cloud depth path's hidden-point
# removal (point_depth.h); it stays private too.
pkg_check_modules(QHULL REQUIRED IMPORTED_TARGET qhull_r)
file(GLOB render_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(clothloop_render ${render_sources})
target_include_directories(clothloop_render
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE src)
target_link_libraries(clothloop_render
  PUBLIC clothloop_core clothloop_image_io opencv_core
  PRIVATE PkgConfig::OSMESA PkgConfig::QHULL PkgConfig::X264 opencv_imgproc spdlog::spdlog)
