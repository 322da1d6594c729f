target_sources(semtwin_core PRIVATE actuators.cpp simulated_plant.cpp simulated_camera.cpp camera_measurement.cpp
                                    control_log.cpp controller.cpp line_channel.cpp text_protocol.cpp protocol_replies.cpp
                                    station.cpp)
semtwin_add_test(control_test simulated_plant_test.cpp controller_test.cpp text_protocol_test.cpp
                              protocol_replies_test.cpp)
