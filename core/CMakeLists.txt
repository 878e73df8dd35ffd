# clothloop_core: plain data shared by every module (mesh, camera, scene, errors, files).
# clothloop_image_io: depth and colour images on disk (libpng and libtiff).

# The default scene is compiled in so `clothloop run` needs no file.
set(default_scene ${PROJECT_SOURCE_DIR}/scenes/default.yaml)
set(generated ${CMAKE_CURRENT_BINARY_DIR}/generated)
add_custom_command(
  OUTPUT ${generated}/default_scene_yaml.h
  COMMAND ${CMAKE_COMMAND} -DINPUT=${default_scene} -DOUTPUT=${generated}/default_scene_yaml.h
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_text.cmake
  DEPENDS ${default_scene} ${PROJECT_SOURCE_DIR}/cmake/embed_text.cmake
  COMMENT "Embedding scenes/default.yaml")

add_library(clothloop_core
  src/camera.cpp
  src/cloth_mesh.cpp
  src/fabric.cpp
  src/files.cpp
  src/scene.cpp
  src/scene_overrides.cpp
  src/strict_yaml.cpp
  src/table.cpp
  ${generated}/default_scene_yaml.h)
target_include_directories(clothloop_core
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${generated})
target_link_libraries(clothloop_core PUBLIC Eigen3::Eigen PRIVATE yaml-cpp)

add_library(clothloop_image_io src/depth_image.cpp src/image_codecs.cpp)
target_include_directories(clothloop_image_io
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(clothloop_image_io PUBLIC clothloop_core opencv_core PRIVATE PkgConfig::PNG PkgConfig::TIFF)
