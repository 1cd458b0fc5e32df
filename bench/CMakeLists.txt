add_executable(bench_models bench_models.cpp)
target_link_libraries(bench_models PRIVATE hapticloc::hapticloc benchmark::benchmark)
add_executable(bench_io bench_io.cpp)
target_link_libraries(bench_io PRIVATE hapticloc::map benchmark::benchmark)
