# csg: CSG domains and their OpenVDB voxelization. OpenVDB headers are confined to
# voxelize_openvdb.cpp, a module loaded on first use (see openvdb_module.h): most processes never
# need OpenVDB, and loading it costs about 40 ms (see openvdb_module.cpp).
add_library(wellspaced_csg
  src/csg_tree.cpp
  src/voxelize.cpp
  src/openvdb_module.cpp
  src/sharp_features.cpp)
target_include_directories(wellspaced_csg PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# sqrt without errno (never read): one instruction instead of a test and a call on a negative
# argument, the same values (the halved graded scene's grid phase 0.101 -> 0.096 s).
set_source_files_properties(src/csg_tree.cpp PROPERTIES COMPILE_OPTIONS -fno-math-errno)
target_link_libraries(wellspaced_csg PUBLIC TBB::tbb PRIVATE ${CMAKE_DL_LIBS})

# Beside libwellspaced_csg, where openVdbModuleSymbol looks for it. Its references to the csg
# library are bound when it is loaded, into a process that has that library already.
add_library(wellspaced_csg_openvdb MODULE src/voxelize_openvdb.cpp)
target_include_directories(wellspaced_csg_openvdb PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(wellspaced_csg_openvdb PRIVATE OpenVDB::openvdb TBB::tbb)
# No fused multiply-adds: the distance grid's vector lanes (AVX-512, which has them) must round
# as its scalar reads (baseline x86-64, which has none) do, to the bit.
target_compile_options(wellspaced_csg_openvdb PRIVATE -ffp-contract=off)
set_target_properties(wellspaced_csg_openvdb PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
add_dependencies(wellspaced_csg wellspaced_csg_openvdb)
