# One GoogleTest executable per module; tests read like specifications of the module.
# clothloop_test(NAME SOURCES ... LIBS ... [LABELS ...]): builds tests/<module>/*.cpp into one
# executable. Label `sanitize`: the subset the sanitizer build runs in CI (docs/ci.md).
# Tests that run the program get its path as CLOTHLOOP_EXE, the repository as SOURCE_DIR and
# the test data (tests/data: real depth images, see tests/data/real/README.md) as TEST_DATA_DIR.
function(clothloop_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  if(NOT T_SOURCES)
    return()  # a module whose tests are not written yet
  endif()
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
  target_compile_definitions(${name} PRIVATE
    CLOTHLOOP_EXE="$<TARGET_FILE:clothloop>"
    SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")
  # gtest_discover_tests gives every test the skip pattern "[  SKIPPED ]" (CMake 3.25), and a
  # SKIP_REGULAR_EXPRESSION given here is added to it, not put in its place. gtest prints that
  # pattern for every test of a fixture whose SetUpTestSuite failed, so ctest would count such a
  # failure as a skip: fixtures do no ASSERT in SetUpTestSuite, they keep the failure and ASSERT
  # in SetUp (tests/app/episode_test.cpp). A test that skips says why with GTEST_SKIP() <<
  # "CLOTHLOOP_TEST_SKIPPED: why", which scripts/test.sh looks for.
  set(properties TIMEOUT 600)
  if(T_LABELS)
    list(APPEND properties LABELS "${T_LABELS}")
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ${properties})
endfunction()

foreach(module core sim render perception planner app install)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
