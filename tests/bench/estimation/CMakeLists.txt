nsteer_add_bench(bench_estimation SOURCES bench_estimation.cpp DEPS nsteer::estimation)
