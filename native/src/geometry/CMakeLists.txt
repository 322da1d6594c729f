semtwin_add_area(geometry SOURCES camera.cpp point_checks.cpp pose.cpp homography.cpp grid_error.cpp robust_homography.cpp
                                  match_frames.cpp
                                  sampson_refinement.cpp posit.cpp refine_pose.cpp estimate_pose.cpp
                          USES core)
semtwin_add_test(geometry_test camera_test.cpp point_checks_test.cpp homography_test.cpp grid_error_test.cpp
                 robust_homography_test.cpp match_frames_test.cpp robust_homography_frames_test.cpp
                 robust_homography_real_pairs_test.cpp sampson_refinement_test.cpp
                 posit_test.cpp refine_pose_test.cpp estimate_pose_test.cpp)

# The peer benchmark (docs/geometry.md). ViSP is optional: without it the ViSP columns are left out.
if(SEMTWIN_BUILD_BENCHMARKS)
  semtwin_add_benchmark(geometry_benchmark geometry_benchmark.cpp)
  # find_homography against every OpenCV method on the Oxford pairs with real SURF and SIFT matches.
  semtwin_add_benchmark(homography_real_pairs homography_real_pairs.cpp)
  find_package(VISP QUIET)
  if(VISP_FOUND)
    target_sources(geometry_benchmark PRIVATE visp_peer.cpp)
    target_include_directories(geometry_benchmark SYSTEM PRIVATE ${VISP_INCLUDE_DIRS})
    target_link_libraries(geometry_benchmark PRIVATE ${VISP_LIBRARIES})
    target_compile_definitions(geometry_benchmark PRIVATE SEMTWIN_HAVE_VISP)
  endif()
endif()
