# Thin command-line tools; each main.cpp parses options into a config struct and
# calls the libraries.
add_executable(rttree_reduce rttree_reduce/main.cpp)
target_link_libraries(rttree_reduce PRIVATE bsdf::reduce CLI11::CLI11)
