#!/bin/bash
# placement draws of the paper's figure layouts on the new default loop: $1 = foot, $2 = contact
foot=$1; contact=${2:-rigid}; cd /work/main; export MUJOCO_GL=egl
name=${foot}; [ "$contact" != rigid ] && name=${foot}_${contact}
run() {
  k=$1; off=$(.venv/bin/python -c "import numpy as np; d=np.random.default_rng($k).uniform(-2e-3,2e-3,2); print(f'{float(d[0])!r},{float(d[1])!r}')")
  nice -n 5 .venv/bin/zmpmpc reproduce fig11 fig13 fig15 --no-video --configurations offline,shift,all --foot $foot --contact $contact \
     --perturb=$off --out /work/sweep/draws/${name}_k$k > /work/sweep/draws/${name}_k$k.log 2>&1
}
mkdir -p /work/sweep/draws
for k in 1 3 5 7 9; do run $k & run $((k+1)); wait; done
echo "draws $name done" >> /work/sweep/times2.txt
