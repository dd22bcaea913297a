deformd_add_test(NAME planner_geometry_test SOURCES geometry_test.cc LIBS deformd::planner LABELS unit)
# The checks: as this build compiles them, and DEFORMD_ASSERT as a debug build does.
deformd_add_test(NAME planner_check_test SOURCES check_test.cc check_debug_test.cc
                 LIBS deformd::planner LABELS unit)
add_subdirectory(library)
add_subdirectory(mechanics)
add_subdirectory(roadmap)
add_subdirectory(validation)
# The file framing is private to planner/ (planner/src): its test reads it from there.
deformd_add_test(NAME planner_file_framing_test SOURCES file_framing_test.cc
                 LIBS deformd::planner LABELS unit)
target_include_directories(planner_file_framing_test PRIVATE ${PROJECT_SOURCE_DIR}/planner/src)
