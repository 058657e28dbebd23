# One test binary per folder (engine, geometry, app); files are globbed so that adding a test is adding
# a file. Catch2 v2's main is compiled once.
find_package(Catch2 REQUIRED)
include(Catch)
add_library(tiledem_catch_main STATIC catch_main.cpp)
target_link_libraries(tiledem_catch_main PUBLIC Catch2::Catch2)

# OpenMP threads wait passively at barriers in the tests: libgomp's default spins first, and on a busy
# machine a spinning thread takes the core its descheduled partner needs (measured: the engine test
# "poured frictional bed", 2 threads, at a load of ~5: 34-58 s spinning, 6.5-11.5 s passive; 9 s alone).
# Benchmarks and runs keep the default.
set(TILEDEM_TEST_ENV "OMP_WAIT_POLICY=passive")

foreach(dir engine geometry app)
  file(GLOB T_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cpp)
  if(T_SRC)
    add_executable(test_${dir} ${T_SRC})
    if(dir STREQUAL "geometry")
      # assimp directly too: one test calls it to check that its assertions throw (test_mesh_io.cpp)
      find_package(assimp REQUIRED)
      target_link_libraries(test_${dir} PRIVATE tiledem_catch_main tiledem_geometry tiledem_meshcheck tiledem_sdf
                            assimp::assimp)
    elseif(dir STREQUAL "engine")
      target_link_libraries(test_${dir} PRIVATE tiledem_catch_main tiledem_engine tiledem_meshcheck tiledem_sdf)
    else()
      target_link_libraries(test_${dir} PRIVATE tiledem_catch_main tiledem_app)
    endif()
    target_compile_definitions(test_${dir} PRIVATE TILEDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                               TILEDEM_BINARY_DIR="${PROJECT_BINARY_DIR}")
    catch_discover_tests(test_${dir} TEST_PREFIX "${dir}: " PROPERTIES TIMEOUT 600
                         ENVIRONMENT "${TILEDEM_TEST_ENV}")
  endif()
endforeach()

# Script tests (python readers of our outputs, whole-run checks): tests/scripts/*.sh, each one test.
file(GLOB T_SCRIPTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/scripts/*.sh)
foreach(s IN LISTS T_SCRIPTS)
  get_filename_component(n ${s} NAME_WE)
  add_test(NAME "script: ${n}" COMMAND bash ${s} $<TARGET_FILE:tiledem> ${PROJECT_SOURCE_DIR})
  # 1500 s: the loop scripts run 40-60 simulations, about 4.5 times slower under ASan (tools/test-sanitize.sh)
  set_tests_properties("script: ${n}" PROPERTIES TIMEOUT 1500 ENVIRONMENT "${TILEDEM_TEST_ENV}")
endforeach()
