# The validator against crafted bad paths in perception's voxel worlds (well under 1 s).
deformd_add_test(NAME planner_path_validator_test SOURCES path_validator_test.cc
                 LIBS deformd::planner deformd::perception LABELS unit)
