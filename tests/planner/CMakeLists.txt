deformd_add_test(NAME planner_geometry_test SOURCES geometry_test.cc LIBS deformd::planner LABELS unit)
add_subdirectory(mechanics)
