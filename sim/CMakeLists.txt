# clothloop_sim: the cloth on the table. Public headers know no Bullet; Bullet stays private.
add_library(clothloop_sim
  src/air_drag.cpp
  src/bending.cpp
  src/bullet_simulator.cpp
  src/cantilever.cpp
  src/drape.cpp
  src/fast_projection.cpp
  src/cloth_links.cpp
  src/cloth_state.cpp
  src/constraints.cpp
  src/contact_layer.cpp
  src/crossing_guard.cpp
  src/continuous_collision.cpp
  src/massspring_simulator.cpp
  src/mesh_checks.cpp
  src/physical_checks.cpp
  src/simulation_checks.cpp
  src/shear.cpp
  src/parallel.cpp
  src/simulator.cpp
  src/spatial_hash.cpp
  src/state_io.cpp
  src/state_report.cpp)
target_include_directories(clothloop_sim
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE src)
find_package(Threads REQUIRED)  # the step threads (src/parallel.h)
target_link_libraries(clothloop_sim PUBLIC clothloop_core PRIVATE PkgConfig::BULLET Threads::Threads)
