# Throughput benchmarks (benchmarks/README.md). Not part of the test suite.
#   bdem_make_packing  dense random polydisperse packings (tile, replicate)
#   bdem_throughput    the step loop of `bdem run`, timed phase by phase
#   bdem_collision     two-disk collision: restitution and duration errors against dt_factor
#   bdem_stream        memory bandwidth of one core (STREAM-style triad)
add_executable(bdem_make_packing make_packing.cpp)
target_link_libraries(bdem_make_packing PRIVATE bdem_core fmt::fmt)

add_executable(bdem_throughput throughput.cpp)
target_link_libraries(bdem_throughput PRIVATE bdem_io bdem_core fmt::fmt)

# Two-disk collision: restitution and contact-duration errors against dt_factor, with the cost.
add_executable(bdem_collision collision.cpp)
target_link_libraries(bdem_collision PRIVATE bdem_io bdem_core fmt::fmt)

# Memory bandwidth of one core (STREAM-style triad): the bound the step loop is set against.
add_executable(bdem_stream stream.cpp)
target_link_libraries(bdem_stream PRIVATE fmt::fmt)
