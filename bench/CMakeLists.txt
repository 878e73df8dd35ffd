# Google Benchmark targets; docs/performance.md quotes their medians and the commands.
foreach(module sim render perception)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}_bench.cpp)
    add_executable(${module}_bench ${module}_bench.cpp)
    target_link_libraries(${module}_bench PRIVATE clothloop_${module} benchmark::benchmark)
    target_compile_definitions(${module}_bench PRIVATE CLOTHLOOP_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")
  endif()
endforeach()

# The material measurements of docs/simulation.md (drape coefficient, curtain drop): a plain
# program, not a Google Benchmark.
add_executable(material_study material_study.cpp)
target_link_libraries(material_study PRIVATE clothloop_sim)

# The settle study (issue 13, docs/performance.md "Settling"): not a benchmark, a measurement.
add_executable(settle_study settle_study.cpp)
target_link_libraries(settle_study PRIVATE clothloop_app)

# The contact study (issues 11 and 13, docs/contact.md "Nodes that keep moving at rest"): reads
# the Bullet backend's stages through the contact layer, so it sees sim/src.
add_executable(contact_study contact_study.cpp)
target_link_libraries(contact_study PRIVATE clothloop_sim)
target_include_directories(contact_study PRIVATE ${PROJECT_SOURCE_DIR}/sim/src)
