# generator: the balanced octree, oversampling and the parallel deterministic filter.
add_library(wellspaced_generator
  src/octree.cpp
  src/generate_points.cpp
  src/generate_points_streamed.cpp
  src/point_limit.cpp
  src/sample_sharp_features.cpp
  src/sample_surfaces.cpp)
target_include_directories(wellspaced_generator PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(wellspaced_generator PUBLIC wellspaced_fields wellspaced_csg TBB::tbb)
