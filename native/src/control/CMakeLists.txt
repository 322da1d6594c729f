target_sources(semtwin_core PRIVATE actuators.cpp simulated_plant.cpp simulated_camera.cpp camera_measurement.cpp
                                    control_log.cpp controller.cpp text_protocol.cpp station.cpp)
semtwin_add_test(control_test simulated_plant_test.cpp controller_test.cpp text_protocol_test.cpp)
