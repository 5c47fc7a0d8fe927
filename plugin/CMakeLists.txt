# plugin: the public API (scene, generate, writers) and the command-line tool.
# The only CGAL code (cgal/): CGAL's types and compile flags stay inside this library.
add_library(wellspaced_cgal STATIC cgal/delaunay.cpp)
target_include_directories(wellspaced_cgal PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(wellspaced_cgal PRIVATE CGAL::CGAL CGAL::TBB_support wellspaced_csg)

add_library(wellspaced_plugin
  src/scene_parser.cpp
  src/generate.cpp
  src/report.cpp
  src/seed_io.cpp
  src/seed_reader.cpp
  src/mesh.cpp
  src/mesh_io.cpp
  src/poisson.cpp
  src/certificate.cpp
  src/svg_chart.cpp
  src/samples_reader.cpp
  src/spacing_slice.cpp
  src/boundary_pass.cpp)
target_include_directories(wellspaced_plugin PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(wellspaced_plugin
  PUBLIC wellspaced_generator wellspaced_fields wellspaced_csg
  PRIVATE wellspaced_cgal nlohmann_json::nlohmann_json fmt::fmt PNG::PNG)

# The tool, wellspaced-cli, and what users run, wellspaced: a static launcher that starts it with
# malloc on transparent huge pages (see cli/launcher.c). Building `wellspaced` builds both.
add_executable(wellspaced_cli cli/main.cpp cli/command_generate.cpp cli/command_mesh.cpp cli/command_check.cpp
  cli/command_poisson.cpp cli/command_plummer.cpp cli/command_field.cpp)
target_link_libraries(wellspaced_cli PRIVATE wellspaced_plugin CLI11::CLI11 fmt::fmt)
set_target_properties(wellspaced_cli PROPERTIES OUTPUT_NAME wellspaced-cli)
add_executable(wellspaced cli/launcher.c)
target_link_options(wellspaced PRIVATE -static)
add_dependencies(wellspaced wellspaced_cli)
