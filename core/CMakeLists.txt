# snake3_core: the vocabulary every module shares, header only, no dependencies:
# Result<T, E> (errors as values, snake3/core/result.hpp).
add_library(snake3_core INTERFACE)
target_include_directories(snake3_core INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(snake3_core INTERFACE cxx_std_20)
