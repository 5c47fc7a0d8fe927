# csg: CSG domains and their OpenVDB voxelization. OpenVDB headers are confined to voxelize.cpp.
add_library(wellspaced_csg
  src/csg_tree.cpp
  src/voxelize.cpp
  src/sharp_features.cpp)
target_include_directories(wellspaced_csg PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(wellspaced_csg PRIVATE OpenVDB::openvdb PUBLIC TBB::tbb)
