#!/bin/sh
# Runs each cmocka test binary given; prints a total line "N passed, N failed".
pass=0; fail=0
for t in "$@"; do
  out=$("$t" 2>&1); rc=$?
  echo "$out" | grep -E '^\[  (PASSED|FAILED)|^\[==========\]|^\[  ERROR' | sed "s|^|$(basename "$t"): |"
  p=$(echo "$out" | sed -n 's/^\[  PASSED  \] \([0-9]*\) test.*/\1/p' | tail -1)
  f=$(echo "$out" | sed -n 's/^\[  FAILED  \] \([0-9]*\) test.*/\1/p' | tail -1)
  pass=$((pass + ${p:-0})); fail=$((fail + ${f:-0}))
  if [ $rc -ne 0 ]; then
    [ -n "$f" ] || fail=$((fail + 1))
    echo "$out" | tail -40
  fi
done
echo "unit: $pass passed, $fail failed"
[ $fail -eq 0 ]
