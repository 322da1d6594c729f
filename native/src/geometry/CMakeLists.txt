target_sources(semtwin_core PRIVATE camera.cpp point_checks.cpp pose.cpp homography.cpp robust_homography.cpp
                                    posit.cpp refine_pose.cpp estimate_pose.cpp)
semtwin_add_test(geometry_test camera_test.cpp point_checks_test.cpp homography_test.cpp robust_homography_test.cpp
                 posit_test.cpp refine_pose_test.cpp estimate_pose_test.cpp)
