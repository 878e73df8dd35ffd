clothloop_test(planner_tests
  SOURCES planner_test.cpp
  LIBS clothloop_planner
  LABELS sanitize)
# Both perception analyses of five rendered ridges (about 5 s): not in the sanitizer subset.
clothloop_test(pull_strength_tests
  SOURCES pull_strength_test.cpp
  LIBS clothloop_planner)
# Pull sizing by the wrinkle's slack (issue 15): both analyses of four rendered ridges (seconds).
clothloop_test(pull_sizing_tests
  SOURCES pull_sizing_test.cpp
  LIBS clothloop_planner)
