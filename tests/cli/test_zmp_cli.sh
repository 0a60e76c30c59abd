#!/usr/bin/env bash
# test_zmp_cli.sh ZMP OUTDIR - the analysis CLI refuses every bad argument
# with exit 2, nothing on stdout and a message naming the option; its
# output files appear whole or not at all.
set -u
ZMP=$1
OUT=$2
V=vehicles/gmc2500-1989.ini
mkdir -p "$OUT"
fail=0

# args | the option the message must name
bad=(
  "sweep --vehicle $V --maneuver 1 --amplitude 0:1e308:1e-300 --frequency 0.5|--amplitude"
  "sweep --vehicle $V --maneuver 1 --amplitude -1e308:1e308:1 --frequency 0.5|--amplitude"
  "sweep --vehicle $V --maneuver 1 --amplitude 0:1:0 --frequency 0.5|--amplitude"
  "sweep --vehicle $V --maneuver 1 --amplitude 0:1:-1 --frequency 0.5|--amplitude"
  "sweep --vehicle $V --maneuver 1 --amplitude 1:0:0.1 --frequency 0.5|--amplitude"
  "sweep --vehicle $V --maneuver 1 --amplitude nan:1:0.1 --frequency 0.5|--amplitude"
  "sweep --vehicle $V --maneuver 1 --amplitude 0:inf:1 --frequency 0.5|--amplitude"
  "sweep --vehicle $V --maneuver 1 --amplitude 1 --frequency 0.1:1e300:1e-300|--frequency"
  "sweep --vehicle $V --maneuver 1 --amplitude 1 --frequency 0:1:0.5|--frequency"
  "sweep --vehicle $V --maneuver 1 --amplitude 1 --frequency 0.5 --speed 1:1e309:1|--speed"
  "sweep --vehicle $V --maneuver 1 --amplitude 1 --frequency 0.5 --speed -5|--speed"
  "sweep --vehicle $V --maneuver 1 --amplitude -24:-2:0.01 --frequency 0.15:1.2:0.001|cells"
  "sweep --vehicle $V --maneuver 1 --amplitude 1 --frequency 0.5 --jobs 0|--jobs"
  "sweep --vehicle $V --maneuver 1 --amplitude 1 --frequency 0.5 --jobs 100000|--jobs"
  "sweep --vehicle $V --maneuver 1 --amplitude 1 --frequency 0.5 --max-preview 1e308|--max-preview"
  "sweep --vehicle $V --maneuver 1 --amplitude 1 --frequency 0.5 --dt 0|--dt"
  "sweep --vehicle $V --maneuver 1 --amplitude 1 --frequency 0.5 --duration -1|--duration"
  "sim --vehicle $V --maneuver 1 --every 0|--every"
  "sim --vehicle $V --maneuver 1 --every -3|--every"
  "sim --vehicle $V --maneuver 1 --preview nan|--preview"
  "sim --vehicle $V --maneuver 1 --brake-force 5000|--brake-force"
  "sim --vehicle $V --maneuver 1 --strategy brake --brake-tau 0|--brake-tau"
  "sim --vehicle $V --maneuver 1 --strategy brake --brake-duration nan|--brake-duration"
  "sweep --vehicle $V --maneuver 1 --amplitude 1 --frequency 0.5 --strategy brake+stear|--strategy"
  "sim --vehicle $V --maneuver 1 --rho-brake 0.123|--rho-brake"
  "sim --vehicle $V --maneuver 1 --strategy mpc --rho-brake 0.123|--rho-brake"
  "sim --vehicle $V --maneuver 1 --strategy brake+steer --rho-brake -1|--rho-brake"
  "sim --vehicle $V --maneuver 1 --strategy brake+steer --rho-brake 0|--rho-brake"
  "sim --vehicle $V --maneuver 1 --strategy brake+steer --rho-brake 1e6|--rho-brake"
  "sim --vehicle $V --maneuver 1 --strategy brake+steer --brake-tau 0|--brake-tau"
  "sim --vehicle $V --maneuver 1 --strategy brake+steer --preview 5|horizon"
  "sim --vehicle $V --maneuver 1 --strategy brake --mpc-driver held|--mpc-driver"
  "sim --vehicle $V --input $OUT/series.csv --strategy brake+steer --format min-preview|--format"
  "sim --vehicle $V --input $OUT/series.csv --mpc-driver held|--mpc-driver"
  "sweep --vehicle $V --maneuver 1 --amplitude 1 --frequency 0.5 --strategy brake --rho-brake 0.123|--rho-brake"
  "sweep --vehicle $V --maneuver 1 --amplitude 1 --frequency 0.5 --strategy brake+steer --brake-force -1|--brake-force"
  "sim --vehicle $V --maneuver 1 --strategy mpc --mpc-max-rate 0|--mpc-max-rate"
  "sweep --vehicle $V --maneuver 1 --amplitude 1 --frequency 0.5 --strategy brake+steer --mpc-max-angle 100|--mpc-max-angle"
  "sweep --vehicle $V --maneuver 1 --amplitude 1 --frequency 0.5 --brake-tau 0.2|--brake-tau"
  "peaks --vehicle $V --maneuver 1 --max-preview -1|--max-preview"
  "peaks --vehicle $V --maneuver 1 --brake-tau 0.2|--brake-tau"
  "peaks --vehicle $V --maneuver 1 --strategy brake+steer --rho-brake -1|--rho-brake"
  "peaks --vehicle $V --maneuver 1 --strategy counter|--strategy"
  "peaks --vehicle $V --maneuver 1 --strategy mpc --mpc-driver sometimes|--mpc-driver"
  "sweep --vehicle $V --maneuver 1 --amplitude 1 --frequency 0.5 --mpc-driver held|--mpc-driver"
  "table --vehicle $V --speeds 5:1e308:1e-300|--speeds"
  "table --vehicle $V --horizons 0:1:0|--horizons"
  "bode --vehicle $V --points 0|--points"
  "bode --vehicle $V --from inf|--from"
  "table --vehicle $V --emit c --prefix 1abc -o $OUT/p1|--prefix"
  "table --vehicle $V --emit c --prefix _abc -o $OUT/p2|--prefix"
  "table --vehicle $V --emit c --prefix a*/b -o $OUT/p3|--prefix"
  "table --vehicle $V --emit c --prefix ok -o $OUT/bad\"name|-o"
)
printf 't_s,steer_rad,speed_mps,bank_rad\n0,0,26.8,0.1\n0.01,0,26.8,0.1\n' > "$OUT/series.csv"
for case in "${bad[@]}"; do
  args=${case%|*}
  want=${case##*|}
  rc=0
  # shellcheck disable=SC2086
  timeout 60 "$ZMP" $args >"$OUT/stdout" 2>"$OUT/stderr" || rc=$?
  if [ $rc -ne 2 ] || [ -s "$OUT/stdout" ] || ! head -n1 "$OUT/stderr" | grep -qF -- "$want" ||
     grep -q 'runtime error' "$OUT/stderr"; then
    echo "FAIL: zmp $args: exit $rc (want 2), stderr:"; cat "$OUT/stderr"; fail=1
  fi
done
# No file of a refused --emit c is left behind, not even an empty one.
if ls "$OUT"/p[123]* "$OUT"/bad* >/dev/null 2>&1; then
  echo "FAIL: refused --emit c left files:"; ls "$OUT"; fail=1
fi
# A write that fails leaves nothing either, and does not say "wrote".
rc=0
"$ZMP" table --vehicle $V --speeds 10:12:1 --horizons 0:0.1:0.05 --emit c -o /proc/nope/t \
    >/dev/null 2>"$OUT/stderr" || rc=$?
if [ $rc -ne 1 ] || grep -q wrote "$OUT/stderr" || ! grep -q '/proc/nope/t' "$OUT/stderr"; then
  echo "FAIL: --emit c into /proc/nope: exit $rc"; cat "$OUT/stderr"; fail=1
fi
# Good ranges still work at their edges: 4096 values, STOP reached despite rounding.
if ! "$ZMP" table --vehicle $V --speeds 10:10.4095:0.0001 --horizons 0 -o "$OUT/t.csv" 2>"$OUT/stderr" ||
   [ "$(wc -l < "$OUT/t.csv")" -ne 4097 ]; then
  echo "FAIL: 4096 speeds"; cat "$OUT/stderr"; fail=1
fi
n=$("$ZMP" sweep --vehicle $V --maneuver 1 --amplitude -8.5 --frequency 0.15:1.2:0.35 2>/dev/null | wc -l)
if [ "$n" -ne 5 ]; then echo "FAIL: 0.15:1.2:0.35 gave $((n - 1)) cells, want 4"; fail=1; fi
# brake+steer: the MPC's summary and the brake's, in sim and in sweep (one
# cell just past lift, at the MPC's period).
if ! "$ZMP" sim --vehicle $V --maneuver 1 --amplitude -4 --frequency 0.9 --dt 0.01 \
       --strategy brake+steer --preview 0.2 --format summary >"$OUT/bs.txt" 2>"$OUT/stderr" ||
   ! grep -q 'MPC: [0-9]* QPs' "$OUT/bs.txt" || ! grep -q 'braking [0-9.]* s' "$OUT/bs.txt" ||
   ! grep -q 'no wheel lift' "$OUT/bs.txt"; then
  echo "FAIL: sim --strategy brake+steer"; cat "$OUT/bs.txt" "$OUT/stderr"; fail=1
fi
if ! "$ZMP" sim --vehicle $V --maneuver 1 --amplitude -4 --frequency 0.9 --dt 0.01 \
       --strategy brake+steer --preview 0.2 --every 100 2>/dev/null >"$OUT/bs.csv" ||
   [ "$(head -n1 "$OUT/bs.csv")" != "t_s,steer_rad,yzmp_now,yzmp_preview,state,speed_mps,brake_force_n,brake_side" ]; then
  echo "FAIL: sim --strategy brake+steer CSV"; head -n3 "$OUT/bs.csv"; fail=1
fi
if ! "$ZMP" sweep --vehicle $V --maneuver 1 --amplitude -4 --frequency 0.9 --dt 0.01 \
       --strategy brake+steer --rho-brake 0.5 >"$OUT/bs_sweep.csv" 2>"$OUT/stderr" ||
   [ "$(head -n1 "$OUT/bs_sweep.csv")" != "maneuver,speed_mps,bank_deg,amplitude_deg,frequency_hz,min_preview_s,status,peak_uncorrected,peak_at_min_preview,speed_lost_mps,brake_peak_n,t_brake_s" ] ||
   ! sed -n 2p "$OUT/bs_sweep.csv" | grep -q '^1:brake+steer,26.8,8,-4,0.9,0\.[0-9]*,found,'; then
  echo "FAIL: sweep --strategy brake+steer"; cat "$OUT/bs_sweep.csv" "$OUT/stderr"; fail=1
fi
# peaks of the other strategies: one full run per horizon (mpc, brake+steer)
# or per preview (brake)
"$ZMP" peaks --vehicle $V --maneuver 1 --amplitude -4 --frequency 0.9 --dt 0.01 \
    --strategy brake+steer --max-preview 0.1 >"$OUT/bs_peaks.csv" 2>"$OUT/stderr"
if [ "$(head -n1 "$OUT/bs_peaks.csv")" != "horizon_s,peak_now" ] ||
   [ "$(wc -l < "$OUT/bs_peaks.csv")" -ne 6 ] || [ "$(sed -n 2p "$OUT/bs_peaks.csv" | cut -d, -f1)" != 0.02 ]; then
  echo "FAIL: peaks --strategy brake+steer"; cat "$OUT/bs_peaks.csv" "$OUT/stderr"; fail=1
fi
"$ZMP" peaks --vehicle $V --maneuver 1 --amplitude -4 --frequency 0.9 --dt 0.01 \
    --strategy brake --max-preview 0.05 >"$OUT/b_peaks.csv" 2>"$OUT/stderr"
if [ "$(head -n1 "$OUT/b_peaks.csv")" != "preview_s,peak_now" ] || [ "$(wc -l < "$OUT/b_peaks.csv")" -ne 7 ]; then
  echo "FAIL: peaks --strategy brake"; cat "$OUT/b_peaks.csv" "$OUT/stderr"; fail=1
fi
[ $fail -eq 0 ] && echo "zmp CLI: ${#bad[@]} bad invocations refused"
exit $fail
