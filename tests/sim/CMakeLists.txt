file(GLOB sim_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
clothloop_test(sim_tests
  SOURCES ${sim_tests}
  LIBS clothloop_sim PkgConfig::BULLET
  LABELS sanitize)
target_include_directories(sim_tests PRIVATE ${PROJECT_SOURCE_DIR}/sim/src)  # internals under test

# Seeded crumples checked for self-intersection: minutes of simulation, not in the sanitizer
# subset (tests/sim/crumple).
clothloop_test(sim_crumple_tests
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/crumple/crumple_integrity_test.cpp
  LIBS clothloop_sim)
# The ten-drop crumple: about five minutes, label long (not in scripts/test.sh or CI).
clothloop_test(sim_crumple_long_tests
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/crumple/crumple_long_test.cpp
  LIBS clothloop_sim
  LABELS long)

# Whole cloths draped over a small table: a minute of simulation, not in the sanitizer subset
# (tests/sim/drape).
clothloop_test(sim_drape_tests
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/drape/drape_test.cpp
  LIBS clothloop_sim)
# the crumple tests read the crossing guard's statistics (sim/src internals)
target_include_directories(sim_crumple_tests PRIVATE ${PROJECT_SOURCE_DIR}/sim/src)
