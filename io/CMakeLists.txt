add_library(bdem_io STATIC scene.cpp output.cpp h5.cpp checkpoint.cpp snapshot.cpp)
target_link_libraries(bdem_io PUBLIC bdem_core bdem_parallel HDF5::HDF5 PRIVATE toml11::toml11 fmt::fmt)
