# tools/: host programs built on the libraries, never in the board's build.
#   physics/ - snake3-physics, the MuJoCo comparisons (its own executable).
#   tune/    - `snake3 tune` (snake3_tune), linked into the host's snake3 only.
add_subdirectory(physics)
add_subdirectory(tune)
