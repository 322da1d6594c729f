semtwin_add_area(control SOURCES actuators.cpp simulated_plant.cpp simulated_camera.cpp camera_measurement.cpp
                                 control_log.cpp controller.cpp step_camera_estimate.cpp depth_bias_direction.cpp across_sight_noise.cpp line_channel.cpp text_protocol.cpp protocol_replies.cpp
                                 station.cpp
                         USES core collision image kinematics live mapping render sensor setup LIBS ${OpenCV_LIBS})
semtwin_add_test(control_test simulated_plant_test.cpp controller_test.cpp text_protocol_test.cpp
                              protocol_replies_test.cpp step_camera_estimate_test.cpp depth_bias_direction_test.cpp across_sight_noise_test.cpp
                              camera_measurement_test.cpp control_log_test.cpp)
