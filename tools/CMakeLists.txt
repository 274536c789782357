# tools/: offline programs built on the libraries (never linked into the firmware).
add_subdirectory(physics)
