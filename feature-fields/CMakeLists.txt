# feature-fields: the constructive feature geometry (spacing formulas) and Lipschitz bounds, the
# Plummer model, spacing from data (hessian, samples) and the domain's feature size
# (feature_size). OpenVDB headers are confined to vdb_grid_openvdb.cpp, a module loaded on first
# use (see wellspaced/csg/openvdb_module.h), muparser to hessian_field.cpp.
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
  PRIVATE muparser::muparser Eigen3::Eigen TBB::tbb)

# Beside libwellspaced_fields, where openVdbModuleSymbol looks for it; its references to the
# libraries are bound when it is loaded, into a process that has them already.
add_library(wellspaced_fields_openvdb MODULE src/vdb_grid_openvdb.cpp)
target_include_directories(wellspaced_fields_openvdb PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include
  $<TARGET_PROPERTY:wellspaced_csg,INTERFACE_INCLUDE_DIRECTORIES>)
target_link_libraries(wellspaced_fields_openvdb PRIVATE OpenVDB::openvdb)
set_target_properties(wellspaced_fields_openvdb PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
add_dependencies(wellspaced_fields wellspaced_fields_openvdb)
