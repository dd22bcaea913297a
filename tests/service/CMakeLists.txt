# service unit tests
deformd_add_test(NAME service_object_file_test SOURCES object_file_test.cc
                 LIBS deformd::service LABELS unit)
