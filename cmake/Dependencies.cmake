# Every dependency is a Debian 12 package (see .ci/install-deps).
find_package(TBB REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(fmt REQUIRED)
# OpenVDB's find module lives beside its package files on Debian.
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
find_package(OpenVDB REQUIRED)
# muparser: the hessian spacing node's expressions; libpng: `field --slice` pictures.
find_package(muparser CONFIG REQUIRED)
find_package(PNG REQUIRED)
# CGAL (header-only) for the Delaunay triangulations; CGAL::TBB_support makes them parallel.
find_package(CGAL REQUIRED)
include(CGAL_TBB_support)
if(WELLSPACED_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
