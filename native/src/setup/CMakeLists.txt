target_sources(semtwin_core PRIVATE json_reader.cpp setup.cpp)
semtwin_add_test(setup_test setup_test.cpp setup_hostile_input_test.cpp)
