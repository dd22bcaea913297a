deformd_add_test(NAME planner_roadmap_test SOURCES roadmap_planner_test.cc
                 LIBS deformd::planner LABELS unit)
add_executable(roadmap_explore /tmp/rmscratch/explore.cc)
target_link_libraries(roadmap_explore PRIVATE deformd::planner)
