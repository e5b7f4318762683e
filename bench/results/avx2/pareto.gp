set terminal png size 1200,800
set output 'bench/results/avx2/pareto.png'
set title 'clshade shading kernels at 1920x1080: run time against error (pthread-haswell-AMD EPYC)'
set xlabel 'kernel time, median of warm runs (ms, log)'
set ylabel 'RMSE against the double reference (log)'
set logscale xy
set grid
set bmargin 7
set key outside below center horizontal box
plot 'bench/results/avx2/one_light_points.dat' using 1:2 with points pt 7 ps 1.3 lc 1 title '1 light: variants', \
     'bench/results/avx2/one_light_front.dat' using 1:2 with linespoints lw 2 pt 6 ps 2.2 lc 1 title '1 light: Pareto front', \
     'bench/results/avx2/one_light_front.dat' using 1:2:3 with labels offset 1,-1 left font ',8' notitle, \
     'bench/results/avx2/many_lights_points.dat' using 1:2 with points pt 5 ps 1.3 lc 2 title '64 lights, cutoff 0 to 0.1', \
     'bench/results/avx2/many_lights_front.dat' using 1:2 with linespoints lw 2 pt 4 ps 2.2 lc 2 title '64 lights: Pareto front of the cutoffs', \
     'bench/results/avx2/many_lights_front.dat' using 1:2:3 with labels offset 1,1 left font ',8' notitle
