snake3_add_gtest(test_cli SOURCES test_cli.cpp LIBS snake3_app LABELS unit)
