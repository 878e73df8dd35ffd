# Cost against the cloth's size (docs/performance.md "Scaling", issue 13).
# Data: docs/images/step_scaling.dat (nodes a side, nodes, ms per step, s per iteration) from
#   build/bench/sim_bench --benchmark_filter=BM_StepDroppedNxN --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
# and the flatten runs of that section.
# Usage: gnuplot scripts/step_scaling.gp   (writes docs/images/step_scaling.png)
set terminal pngcairo size 720,480
set output 'docs/images/step_scaling.png'
set logscale xy
set xlabel 'nodes (N × N)'
set ylabel 'ms per step; s per iteration'
set key top left
set grid
f(x) = a * x
a = 1.52 / 1600
plot 'docs/images/step_scaling.dat' using 2:3 with linespoints pt 7 title 'Bullet step, dropped cloth (ms, median of 3)', \
     '' using 2:4 with linespoints pt 5 title 'flattening iteration (s wall, median)', \
     f(x) with lines dt 2 title 'linear in nodes (through the 40 × 40 step)'
