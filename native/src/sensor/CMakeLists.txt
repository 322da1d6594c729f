semtwin_add_area(sensor SOURCES ir_camera_model.cpp USES core LIBS ${OpenCV_LIBS})
semtwin_add_test(sensor_test ir_camera_model_test.cpp)
