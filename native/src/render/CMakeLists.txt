semtwin_add_area(render SOURCES ray_scene.cpp ir_renderer.cpp USES core geometry image kinematics setup)
semtwin_add_test(render_test ray_scene_test.cpp ir_renderer_test.cpp)
