semtwin_add_area(image SOURCES gray_image.cpp integral_image.cpp tone_response.cpp linear_radiance.cpp
                               static_frame_average.cpp radiance_mean.cpp
                       USES core LIBS ${OpenCV_LIBS} OpenImageIO::OpenImageIO)
semtwin_add_test(image_test gray_image_test.cpp gray_image_hostile_input_test.cpp
                 integral_image_test.cpp static_frame_average_test.cpp radiance_mean_test.cpp)
