clothloop_test(planner_tests
  SOURCES planner_test.cpp pull_strength_test.cpp
  LIBS clothloop_planner
  LABELS sanitize)
