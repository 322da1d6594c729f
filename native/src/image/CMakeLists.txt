target_sources(semtwin_core PRIVATE gray_image.cpp integral_image.cpp tone_response.cpp static_frame_average.cpp radiance_mean.cpp)
semtwin_add_test(image_test gray_image_test.cpp gray_image_hostile_input_test.cpp
                 integral_image_test.cpp static_frame_average_test.cpp radiance_mean_test.cpp)
