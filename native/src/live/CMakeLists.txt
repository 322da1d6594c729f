semtwin_add_area(live SOURCES camera_registration.cpp motion_filter.cpp joint_covariance.cpp frame_source.cpp reference_pull.cpp
                              reference_pull_calibration.cpp
                              live_engine.cpp
                      USES core geometry image kinematics mapping render setup LIBS ${OpenCV_LIBS})
semtwin_add_test(live_test camera_registration_test.cpp motion_filter_test.cpp joint_covariance_test.cpp reference_pull_test.cpp
                           reference_pull_calibration_test.cpp
                           live_engine_test.cpp)
