# placement_test: fast checks of the rigid-motion bound and the cell index (also under ASan).
deformd_add_test(NAME planner_roadmap_placement_test SOURCES placement_test.cc
                 LIBS deformd::planner LABELS unit)
# roadmap_planner_test plans the U-hole of Fig. 6 many times (about 2 min in Release): integration.
deformd_add_test(NAME planner_roadmap_test SOURCES roadmap_planner_test.cc
                 LIBS deformd::planner LABELS integration TIMEOUT 900)
# lifelong_search_test: the incremental search against Dijkstra on random graphs (well under 1 s).
deformd_add_test(NAME planner_roadmap_lifelong_search_test SOURCES lifelong_search_test.cc
                 LIBS deformd::planner LABELS unit)
# roadmap_budget_test: a failed request neither spoils the roadmap nor grows it past its bounds.
deformd_add_test(NAME planner_roadmap_budget_test SOURCES roadmap_budget_test.cc
                 LIBS deformd::planner LABELS integration TIMEOUT 600)
# roadmap_repair_test: what map-change repair leaves settled matches a fresh check in the new map,
# for random boxes added and removed (a few seconds in Release).
deformd_add_test(NAME planner_roadmap_repair_test SOURCES roadmap_repair_test.cc
                 LIBS deformd::planner LABELS integration TIMEOUT 600)
# workspace_roadmap_test: grown with no map, a never-seen map applied as a change, files refused.
deformd_add_test(NAME planner_roadmap_workspace_test SOURCES workspace_roadmap_test.cc
                 LIBS deformd::planner LABELS integration TIMEOUT 600)
# path_quality_test: first-path and best-by-the-deadline queries on the U-hole, their stated bounds.
deformd_add_test(NAME planner_roadmap_path_quality_test SOURCES path_quality_test.cc
                 LIBS deformd::planner LABELS integration TIMEOUT 600)
