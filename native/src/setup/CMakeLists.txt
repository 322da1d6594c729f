semtwin_add_area(setup SOURCES json_reader.cpp setup.cpp USES core image LIBS nlohmann_json::nlohmann_json)
semtwin_add_test(setup_test setup_test.cpp setup_hostile_input_test.cpp)
