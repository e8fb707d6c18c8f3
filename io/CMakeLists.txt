add_library(bdem_io STATIC scene.cpp output.cpp)
target_link_libraries(bdem_io PUBLIC bdem_core PRIVATE toml11::toml11 fmt::fmt)
