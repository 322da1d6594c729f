target_sources(semtwin_core PRIVATE motion_filter.cpp joint_covariance.cpp frame_source.cpp live_engine.cpp)
semtwin_add_test(live_test motion_filter_test.cpp joint_covariance_test.cpp live_engine_test.cpp)
