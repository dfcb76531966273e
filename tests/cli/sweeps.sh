# Shared by the CLI test scripts (sourced): write_sweep K prints an ascii PCD sweep.
# sweep K: 16 lasers from +2 to -13 deg, a point every 0.5 deg of azimuth, all at 15 m, plus an
# object of 4 x 4 points at 6 m, 1 deg further left each sweep, and a dummy point at range 0.
write_sweep() {
  awk -v k="$1" 'BEGIN {
    pi = atan2(0, -1); n = 0
    for (l = 0; l < 16; l++) for (a = -179.75; a < 180; a += 0.5) { el[n] = 2 - l; az[n] = a; r[n] = 15; n++ }
    for (i = 0; i < 4; i++) for (j = 0; j < 4; j++) { el[n] = -2 - i; az[n] = -10 + k + 0.5 * j; r[n] = 6; n++ }
    printf "VERSION 0.7\nFIELDS x y z intensity\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\n"
    printf "WIDTH %d\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS %d\nDATA ascii\n", n + 1, n + 1
    for (p = 0; p < n; p++) {
      e = el[p] * pi / 180; z = az[p] * pi / 180
      printf "%.6f %.6f %.6f %.3f\n", r[p] * cos(e) * cos(z), r[p] * cos(e) * sin(z), r[p] * sin(e), 0.5
    }
    print "0 0 0 0"
  }'
}
