include(GoogleTest)

# One executable per area keeps rebuilds small; each links the library it tests, never sources.
function(wellspaced_test name library)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE ${library} GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE WELLSPACED_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

wellspaced_test(test_fields wellspaced_fields test_fields.cpp)
wellspaced_test(test_csg wellspaced_csg test_csg.cpp test_voxelize.cpp test_sharp_features.cpp)
wellspaced_test(test_generator wellspaced_generator test_generator.cpp)
wellspaced_test(test_scene wellspaced_plugin test_scene.cpp)
wellspaced_test(test_cli nlohmann_json::nlohmann_json test_cli.cpp)
target_compile_definitions(test_cli PRIVATE WELLSPACED_CLI="$<TARGET_FILE:wellspaced>")
add_dependencies(test_cli wellspaced)
wellspaced_test(test_examples wellspaced_plugin test_examples.cpp)
