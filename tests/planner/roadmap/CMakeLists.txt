deformd_add_test(NAME planner_roadmap_test SOURCES roadmap_planner_test.cc
                 LIBS deformd::planner LABELS unit)
