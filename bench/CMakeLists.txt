add_executable(bench_mesh_io mesh_io_bench.cc)
target_link_libraries(bench_mesh_io PRIVATE twintex benchmark::benchmark)
add_executable(bench_render render_bench.cc)
target_link_libraries(bench_render PRIVATE twintex benchmark::benchmark)
