# The extension semtwin._native, written straight into the add-on's package folder so that both
# Debian's python3 and Blender import it from the source tree, with nobody copying files.
file(GLOB binding_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
pybind11_add_module(_native ${binding_sources})
target_link_libraries(_native PRIVATE semtwin_core)
# pybind11 links the module with plain -flto, which GCC's link-time optimisation runs on one core
# (24 s here, often alone at the end of a build); -flto=auto splits it over the cores make gives.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_link_options(_native PRIVATE -flto=auto)
endif()
set_target_properties(_native PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_SOURCE_DIR}/blender_addon/semtwin)
