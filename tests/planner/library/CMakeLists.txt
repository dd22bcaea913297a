deformd_add_test(NAME planner_library_checksum_test SOURCES checksum_test.cc
                 LIBS deformd::planner LABELS unit)
deformd_add_test(NAME planner_library_constraint_sequence_test SOURCES constraint_sequence_test.cc
                 LIBS deformd::planner LABELS unit)
deformd_add_test(NAME planner_library_library_file_test SOURCES library_file_test.cc
                 LIBS deformd::planner LABELS unit)
deformd_add_test(NAME planner_library_deformation_index_test SOURCES deformation_index_test.cc
                 LIBS deformd::planner LABELS unit)
