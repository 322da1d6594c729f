semtwin_add_area(calibration SOURCES board_views.cpp pose_conversions.cpp intrinsics.cpp hand_eye.cpp tag_views.cpp
                                     response_fit.cpp lens_remap.cpp
                             USES core geometry LIBS ${OpenCV_LIBS})
semtwin_add_test(calibration_test intrinsics_test.cpp hand_eye_test.cpp response_fit_test.cpp lens_remap_test.cpp)
