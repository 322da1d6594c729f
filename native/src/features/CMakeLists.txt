semtwin_add_area(features SOURCES fast_hessian.cpp orientation.cpp descriptor.cpp surf.cpp matcher.cpp evaluation.cpp
                          USES core image LIBS ${OpenCV_LIBS})
# Nothing here reads floating-point exception flags; without this GCC will not turn the selects in
# orientation's atan2 into vector blends (an operation that might trap may not be speculated), and
# the loop stays scalar. Results are unchanged: no reassociation, no change of rounding.
set_source_files_properties(orientation.cpp PROPERTIES COMPILE_OPTIONS -fno-trapping-math)
semtwin_add_test(features_test fast_hessian_test.cpp orientation_test.cpp descriptor_test.cpp matcher_test.cpp
                              evaluation_test.cpp)
semtwin_add_test(surf_oxford_test surf_oxford_test.cpp surf_invariance_test.cpp)
semtwin_add_benchmark(surf_benchmark surf_benchmark.cpp)
