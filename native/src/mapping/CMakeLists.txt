semtwin_add_area(mapping SOURCES marker_model.cpp reference_map.cpp frame_mapper.cpp frame_prediction.cpp
                                 correspondences.cpp marker_pose.cpp corner_refinement.cpp jump_gate.cpp
                                 frame_confidence.cpp render_loop.cpp patch_alignment.cpp guided_matching.cpp
                                 photometric_alignment.cpp photometric_normal_equations.cpp surface_components.cpp
                                 median_finder.cpp noise_bands.cpp photometric_smoothing.cpp marker_surface_sampling.cpp
                                 photometric_frame.cpp photometric_model.cpp photometric_step.cpp
                                 photometric_acceptance.cpp
                         USES core features geometry image kinematics setup LIBS ${OpenCV_LIBS})
semtwin_add_test(mapping_test marker_model_test.cpp frame_mapper_test.cpp frame_prediction_test.cpp correspondences_test.cpp marker_pose_test.cpp corner_refinement_test.cpp jump_gate_test.cpp frame_confidence_test.cpp render_loop_test.cpp patch_alignment_test.cpp guided_matching_test.cpp photometric_alignment_test.cpp noise_bands_test.cpp test_drawing.cpp
                 photometric_test_scene.cpp bicubic_sampling_test.cpp photometric_projection_test.cpp
                 photometric_smoothing_test.cpp marker_surface_sampling_test.cpp photometric_frame_test.cpp
                 photometric_model_test.cpp photometric_step_test.cpp photometric_acceptance_test.cpp)
semtwin_add_benchmark(mapping_benchmark mapping_benchmark.cpp test_drawing.cpp)
