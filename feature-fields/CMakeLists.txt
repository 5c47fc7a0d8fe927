# feature-fields: the constructive feature geometry (spacing formulas) and Lipschitz bounds.
add_library(wellspaced_fields
  src/spacing_field.cpp
  src/lipschitz.cpp)
target_include_directories(wellspaced_fields PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(wellspaced_fields PUBLIC wellspaced_csg)
