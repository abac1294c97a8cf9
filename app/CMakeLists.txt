# app: spam-run (command line, case loading, output writers). The library part is shared with the
# tests, which build and run cases in process.
add_library(spam_app src/case_loader.cpp src/build_simulation_1d.cpp src/build_simulation_2d.cpp src/build_simulation_3d.cpp
                     src/run_case.cpp src/output.cpp src/mesh_region.cpp src/particle_files.cpp src/mpi.cpp)
target_include_directories(spam_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(spam_app PUBLIC spam_core spam_md spam_boundaries spam_sph spam_materials
                               PRIVATE VTK::CommonCore VTK::CommonDataModel VTK::IOCore VTK::IOXML VTK::IOXMLParser CGAL::CGAL spam_warnings)

# MPI where the top level found it; only src/mpi.cpp includes <mpi.h>.
if(MPI_CXX_FOUND)
  target_link_libraries(spam_app PRIVATE MPI::MPI_CXX)
  set_source_files_properties(src/mpi.cpp PROPERTIES COMPILE_DEFINITIONS SPAM_HAVE_MPI)
else()
  message(STATUS "MPI not found: spam-run runs in one process only")
endif()

add_executable(spam-run src/main.cpp)
target_link_libraries(spam-run PRIVATE spam_app CLI11::CLI11 spam_warnings)

# spam-shape: area, free surface and voids of a 2D particle frame as a CGAL alpha shape.
add_executable(spam-shape src/shape_main.cpp)
target_link_libraries(spam-shape PRIVATE spam_app CGAL::CGAL VTK::CommonCore VTK::CommonDataModel VTK::IOXML
                                         CLI11::CLI11 spam_warnings)
