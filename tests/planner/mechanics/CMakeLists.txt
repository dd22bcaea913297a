# planner/mechanics: models against finite differences and closed forms, the equilibrium solver.
deformd_add_test(NAME planner_mechanics_object_spec_test SOURCES object_spec_test.cc
                 LIBS deformd::planner LABELS unit)
deformd_add_test(NAME planner_mechanics_bezier_plate_test SOURCES bezier_plate_test.cc
                 LIBS deformd::planner LABELS unit)
deformd_add_test(NAME planner_mechanics_equilibrium_solver_test SOURCES equilibrium_solver_test.cc
                 LIBS deformd::planner LABELS unit)
deformd_add_test(NAME planner_mechanics_spline_plate_test SOURCES spline_plate_test.cc
                 LIBS deformd::planner LABELS unit)
deformd_add_test(NAME planner_mechanics_spring_pipe_test SOURCES spring_pipe_test.cc
                 LIBS deformd::planner LABELS unit)
deformd_add_test(NAME planner_mechanics_elastic_rod_test SOURCES elastic_rod_test.cc
                 LIBS deformd::planner LABELS unit)
# The solver's envelope Cholesky, a planner-internal part (planner/src/mechanics).
deformd_add_test(NAME planner_mechanics_banded_cholesky_test SOURCES banded_cholesky_test.cc
                 LIBS deformd::planner LABELS unit)
target_include_directories(planner_mechanics_banded_cholesky_test PRIVATE
                           ${PROJECT_SOURCE_DIR}/planner/src)
