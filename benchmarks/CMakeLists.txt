# Throughput benchmarks (benchmarks/README.md). Not part of the test suite.
#   bdem_make_packing  dense random polydisperse packings (tile, replicate)
#   bdem_throughput    the step loop of `bdem run`, timed phase by phase
add_executable(bdem_make_packing make_packing.cpp)
target_link_libraries(bdem_make_packing PRIVATE bdem_core fmt::fmt)

add_executable(bdem_throughput throughput.cpp)
target_link_libraries(bdem_throughput PRIVATE bdem_io bdem_core fmt::fmt)
