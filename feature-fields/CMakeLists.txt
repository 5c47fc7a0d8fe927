# feature-fields: the constructive feature geometry (spacing formulas) and Lipschitz bounds, the
# Plummer model, spacing from data (hessian, samples) and the domain's feature size
# (feature_size). OpenVDB headers are confined to vdb_grid.cpp, muparser to hessian_field.cpp.
add_library(wellspaced_fields
  src/spacing_field.cpp
  src/feature_size.cpp
  src/lipschitz.cpp
  src/plummer.cpp
  src/cone_envelope.cpp
  src/hessian_field.cpp
  src/samples_field.cpp
  src/vdb_grid.cpp)
target_include_directories(wellspaced_fields PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(wellspaced_fields PUBLIC wellspaced_csg
  PRIVATE OpenVDB::openvdb muparser::muparser Eigen3::Eigen TBB::tbb)
