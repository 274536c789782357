# tests/core: the shared vocabulary (Result<T, E>), in both of its storage forms.
snake3_add_gtest(test_result SOURCES test_result.cpp LIBS snake3_core LABELS unit)
