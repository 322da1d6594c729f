target_sources(semtwin_core PRIVATE marker_model.cpp reference_map.cpp frame_mapper.cpp render_loop.cpp patch_alignment.cpp guided_matching.cpp)
semtwin_add_test(mapping_test marker_model_test.cpp frame_mapper_test.cpp render_loop_test.cpp patch_alignment_test.cpp guided_matching_test.cpp test_drawing.cpp)
