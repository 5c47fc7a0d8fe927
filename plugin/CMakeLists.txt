# plugin: the public API (scene, generate, writers) and the command-line tool.
add_library(wellspaced_plugin
  src/scene_parser.cpp
  src/generate.cpp
  src/report.cpp
  src/seed_io.cpp)
target_include_directories(wellspaced_plugin PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(wellspaced_plugin
  PUBLIC wellspaced_generator wellspaced_fields wellspaced_csg
  PRIVATE nlohmann_json::nlohmann_json fmt::fmt)

add_executable(wellspaced cli/main.cpp cli/command_generate.cpp)
target_link_libraries(wellspaced PRIVATE wellspaced_plugin CLI11::CLI11 fmt::fmt)
