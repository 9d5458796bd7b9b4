# The adapted quantities of rbm-es-adaptive over generations (data: examples/rbm_es_adaptive_trace.cpp):
#   ./build/examples/example_rbm_es_adaptive_trace results/trace 1
#   gnuplot -e "dir='results/trace'" docs/rbm-es-adaptive-trace.gp    # writes dir/rbm-es-adaptive-trace.png
if (!exists("dir")) dir = "results/trace"
set terminal pngcairo size 1200,800 noenhanced
set output dir."/rbm-es-adaptive-trace.png"
set multiplot layout 2,2
set logscale y
set format y "%.0e"
set xlabel "generation"
set key top right
do for [p in "ellipsoid-20 fit-B1"] {
  f = dir."/".p.".dat"
  set title p.": step sizes sigma*d (min, max) and best fitness"
  plot f using 1:4 with lines title "sigma * min d", f using 1:5 with lines title "sigma * max d", \
       f using 1:3 with lines title "best fitness"
}
unset logscale y
set format y "%g"
set yrange [0:1]
do for [p in "ellipsoid-20 fit-B1"] {
  f = dir."/".p.".dat"
  set title p.": hidden activity (mean 2 min(p, 1-p) over parents, units)"
  plot f using 1:6 with lines title "hidden activity"
}
unset multiplot
