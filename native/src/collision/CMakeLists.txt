find_package(fcl 0.6 REQUIRED)  # Debian: libfcl-dev
target_sources(semtwin_core PRIVATE gjk.cpp mesh_loader.cpp shape_geometry.cpp collision_world.cpp motion_limit.cpp)
target_link_libraries(semtwin_core PUBLIC fcl)
semtwin_add_test(collision_test gjk_test.cpp mesh_loader_test.cpp mesh_loader_hostile_input_test.cpp
                 shape_geometry_test.cpp collision_world_test.cpp
                 motion_limit_test.cpp)
semtwin_add_benchmark(collision_benchmark collision_benchmark.cpp)
