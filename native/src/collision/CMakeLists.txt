find_package(fcl 0.6 REQUIRED)  # Debian: libfcl-dev
semtwin_add_area(collision SOURCES gjk.cpp mesh_loader.cpp shape_geometry.cpp collision_world.cpp motion_limit.cpp
                           USES core kinematics setup LIBS fcl nlohmann_json::nlohmann_json)
semtwin_add_test(collision_test gjk_test.cpp mesh_loader_test.cpp mesh_loader_hostile_input_test.cpp
                 shape_geometry_test.cpp collision_world_test.cpp
                 motion_limit_test.cpp)
semtwin_add_benchmark(collision_benchmark collision_benchmark.cpp)
