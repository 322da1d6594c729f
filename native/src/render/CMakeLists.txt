target_sources(semtwin_core PRIVATE ray_scene.cpp ir_renderer.cpp)
semtwin_add_test(render_test ray_scene_test.cpp ir_renderer_test.cpp)
