#!/bin/bash
# The paper's figure layouts over 10 placement draws (docs/experiments.md, "The candidates on the new default loop"):
#   bash docs/foot/new_loop/draws.sh FOOT [CONTACT]        # into ${OUT:-out/draws}/FOOT_kK, two draws at a time
# then: python bench/foot_default.py draws ${OUT:-out/draws}
foot=$1; contact=${2:-rigid}; cd "$(dirname "$0")/../../.." || exit 1; export MUJOCO_GL=egl
out=${OUT:-out/draws}; name=${foot}; [ "$contact" != rigid ] && name=${foot}_${contact}
run() {
  k=$1; off=$(.venv/bin/python -c "import numpy as np; d=np.random.default_rng($k).uniform(-2e-3,2e-3,2); print(f'{float(d[0])!r},{float(d[1])!r}')")
  .venv/bin/zmpmpc reproduce fig11 fig13 fig15 --no-video --configurations offline,shift,all --foot "$foot" \
     --contact "$contact" --perturb="$off" --out "$out/${name}_k$k" > "$out/${name}_k$k.log" 2>&1
}
mkdir -p "$out"
for k in 1 3 5 7 9; do run $k & run $((k+1)); wait; done
