# Segmentation of one demonstration, like the paper's figure: joint positions over time with
# every action-primitive segment shaded by its primitive. Usage:
#   gnuplot -e "demo='demo_000.csv'; segments='segments.csv'; name='demo_000'; tmax=30; out='seg.png'" segmentation.gp
set terminal pngcairo size 1400,700 font "DejaVu Sans,12"
set output out
set termoption noenhanced
set datafile separator ","
set key outside right top
set xlabel "time [s]"
set ylabel "joint position [rad]"
set title sprintf("%s: action-primitive segments (first %g s); digits = swing boom arm bucket, 1 = +, 2 = still, 3 = -", name, tmax)
set xrange [0:tmax]
set grid
set style fill transparent solid 0.18 noborder
# One colour per primitive: hash the digit string into a palette index.
code(s) = (s eq "") ? 0 : int(s)
colour(s) = int(code(s) * 2654435761) % 16777216
plot segments skip 1 using (strcol(1) eq name ? ($2+$3)/2 : 1/0):(0):(($3-$2)/2):(4):(colour(strcol(4))) \
       with boxxyerror lc rgb variable notitle, \
     segments skip 1 using (strcol(1) eq name && $2 < tmax ? $2 : 1/0):(3.4):4 with labels rotate by 90 \
       font ",8" notitle, \
     demo using 1:2 skip 1 with lines lw 2 title "swing", \
     demo using 1:3 skip 1 with lines lw 2 title "boom", \
     demo using 1:4 skip 1 with lines lw 2 title "arm", \
     demo using 1:5 skip 1 with lines lw 2 title "bucket"
