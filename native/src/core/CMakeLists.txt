# Header-only: errors and the parallel loop. Eigen is every area's.
semtwin_add_area(core LIBS Eigen3::Eigen Threads::Threads)
